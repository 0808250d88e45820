//! Paired differences between Table III cells. Every cell of a domain runs episode `i` on the
//! same seeded pile, so the per-episode difference of two cells cancels the pile's luck: its
//! interval is what says whether "at or below" is a difference or noise, which the two cells'
//! own intervals (side by side, overlapping) cannot.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use mogt_envs::envs::algorithm1::EpisodeRecord;
use mogt_mdp::Estimate;
use serde::{Deserialize, Serialize};

use super::ROUTINES;
use super::evaluate::estimate;

/// A Table III cell: approach, routine and domain.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct CellKey {
    /// `mdp`, `naive` or `single_measured`.
    pub approach: String,
    /// `sfr` or `models`.
    pub routine: String,
    /// `sim` or `real`.
    pub domain: String,
}

impl CellKey {
    /// The key of `approach` / `routine` / `domain`.
    #[must_use]
    pub fn new(approach: &str, routine: &str, domain: &str) -> Self {
        Self {
            approach: approach.into(),
            routine: routine.into(),
            domain: domain.into(),
        }
    }
}

impl std::fmt::Display for CellKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {} {}", self.approach, self.routine, self.domain)
    }
}

/// `a - b` per episode on the same piles: lifts and transfers, mean with its 95 % interval.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairedDifference {
    /// The cell compared.
    pub a: CellKey,
    /// The cell it is compared with.
    pub b: CellKey,
    /// Episodes paired (the same indices, so the same seeded piles, in both).
    pub episodes: u32,
    /// Lifts of `a` minus lifts of `b`, per episode.
    pub lifts: Estimate,
    /// Transfers of `a` minus transfers of `b`, per episode.
    pub transfers: Estimate,
}

impl PairedDifference {
    /// The difference of `a`'s and `b`'s records, or `None` when they are not the same
    /// episodes (different counts or indices: no pairing to speak of).
    #[must_use]
    pub fn of(a: (&CellKey, &[EpisodeRecord]), b: (&CellKey, &[EpisodeRecord])) -> Option<Self> {
        let (ra, rb) = (a.1, b.1);
        if ra.is_empty()
            || ra.len() != rb.len()
            || ra.iter().zip(rb).any(|(x, y)| x.index != y.index)
        {
            return None;
        }
        let diff = |f: fn(&EpisodeRecord) -> u32| {
            estimate(
                ra.iter()
                    .zip(rb)
                    .map(|(x, y)| f64::from(f(x)) - f64::from(f(y))),
            )
        };
        Some(Self {
            a: a.0.clone(),
            b: b.0.clone(),
            episodes: u32::try_from(ra.len()).unwrap_or(u32::MAX),
            lifts: diff(|r| r.lifts),
            transfers: diff(|r| r.transfers),
        })
    }

    /// `"lifts -0.22 [-0.40, -0.04], transfers -0.04 [-0.08, 0.00]"`.
    #[must_use]
    pub fn summary(&self) -> String {
        let e = |x: &Estimate| format!("{:+.2} [{:+.2}, {:+.2}]", x.mean, x.ci_low, x.ci_high);
        format!("lifts {}, transfers {}", e(&self.lifts), e(&self.transfers))
    }
}

/// The comparisons Table III is read for, per domain: MDP-MOGT against naive under each
/// routine, and each approach's estimator routine against its SFR routine.
#[must_use]
pub fn comparisons(
    domains: &[String],
    records: &BTreeMap<CellKey, Vec<EpisodeRecord>>,
) -> Vec<PairedDifference> {
    let mut out = Vec::new();
    let mut push = |a: CellKey, b: CellKey| {
        if let (Some(ra), Some(rb)) = (records.get(&a), records.get(&b))
            && let Some(p) = PairedDifference::of((&a, ra), (&b, rb))
        {
            out.push(p);
        }
    };
    for d in domains {
        for routine in ROUTINES {
            push(
                CellKey::new("mdp", routine, d),
                CellKey::new("naive", routine, d),
            );
        }
        for approach in ["mdp", "naive"] {
            push(
                CellKey::new(approach, "models", d),
                CellKey::new(approach, "sfr", d),
            );
        }
    }
    out
}

/// The paired difference of `a` and `b` in `all`, if measured.
#[must_use]
pub fn find<'a>(
    all: &'a [PairedDifference],
    a: &CellKey,
    b: &CellKey,
) -> Option<&'a PairedDifference> {
    all.iter().find(|p| &p.a == a && &p.b == b)
}

/// The report's section: one row per comparison.
pub fn markdown(s: &mut String, all: &[PairedDifference]) {
    if all.is_empty() {
        return;
    }
    let _ = writeln!(
        s,
        "\n### Table III, paired: A - B per episode on the same piles (negative: A needs fewer)\n"
    );
    let _ = writeln!(
        s,
        "Episode i of every cell of a domain runs on the same seeded pile, so these intervals \
         leave the piles' luck out; an interval that holds 0 is a difference this run cannot \
         tell from noise.\n"
    );
    let _ = writeln!(
        s,
        "| A | B | episodes | lifts A - B [95 % CI] | transfers A - B [95 % CI] |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
    let e = |x: &Estimate| format!("{:+.2} [{:+.2}, {:+.2}]", x.mean, x.ci_low, x.ci_high);
    for p in all {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} |",
            p.a,
            p.b,
            p.episodes,
            e(&p.lifts),
            e(&p.transfers)
        );
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use mogt_envs::envs::algorithm1::EndReason;

    fn rec(index: u32, lifts: u32, transfers: u32) -> EpisodeRecord {
        EpisodeRecord {
            index,
            lifts,
            transfers,
            transferred: 10,
            success: true,
            reason: EndReason::Target,
            dropped: 0,
            max_repeated_failures: 0,
            max_failed_in_a_row: 0,
            shakes: 0,
            robot_time_s: 1.0,
        }
    }

    #[test]
    fn the_paired_interval_removes_the_piles_spread() {
        // Piles differ a lot (lifts 4..12) but A always needs exactly one lift fewer: the
        // paired difference is -1 with no spread, though the cells' own intervals overlap.
        let b: Vec<_> = (0..20).map(|i| rec(i, 4 + i % 9, 3 + i % 5)).collect();
        let a: Vec<_> = b
            .iter()
            .map(|r| rec(r.index, r.lifts - 1, r.transfers))
            .collect();
        let (ka, kb) = (
            CellKey::new("mdp", "sfr", "sim"),
            CellKey::new("naive", "sfr", "sim"),
        );
        let p = PairedDifference::of((&ka, &a), (&kb, &b)).unwrap();
        assert_eq!(p.episodes, 20);
        assert!((p.lifts.mean + 1.0).abs() < 1e-12);
        assert!((p.lifts.ci_high - p.lifts.ci_low).abs() < 1e-9);
        assert!(p.transfers.mean.abs() < 1e-12);
        let own_a = estimate(a.iter().map(|r| f64::from(r.lifts)));
        let own_b = estimate(b.iter().map(|r| f64::from(r.lifts)));
        assert!(
            own_a.ci_high > own_b.ci_low,
            "the unpaired intervals overlap"
        );
    }

    #[test]
    fn cells_of_different_episodes_are_not_paired() {
        let k = CellKey::new("mdp", "sfr", "sim");
        let a = vec![rec(0, 5, 4), rec(1, 5, 4)];
        assert!(PairedDifference::of((&k, &a), (&k, &a[..1])).is_none());
        let shifted = vec![rec(1, 5, 4), rec(2, 5, 4)];
        assert!(PairedDifference::of((&k, &a), (&k, &shifted)).is_none());
        assert!(PairedDifference::of((&k, &[]), (&k, &[])).is_none());
    }

    #[test]
    fn comparisons_cover_mdp_against_naive_and_models_against_sfr() {
        let mut records = BTreeMap::new();
        for a in ["mdp", "naive"] {
            for r in ROUTINES {
                records.insert(CellKey::new(a, r, "sim"), vec![rec(0, 5, 4), rec(1, 6, 5)]);
            }
        }
        let all = comparisons(&["sim".into()], &records);
        assert_eq!(all.len(), 4);
        let m = CellKey::new("mdp", "models", "sim");
        assert!(find(&all, &m, &CellKey::new("mdp", "sfr", "sim")).is_some());
        assert!(find(&all, &m, &CellKey::new("naive", "models", "sim")).is_some());
        assert!(find(&all, &CellKey::new("mdp", "sfr", "sim"), &m).is_none());
        let mut md = String::new();
        markdown(&mut md, &all);
        assert_eq!(
            md.matches("\n| mdp ").count() + md.matches("\n| naive ").count(),
            4
        );
    }
}
