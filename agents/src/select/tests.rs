//! Unit tests of pre-grasp and end-grasp selection.

use super::*;
use crate::sweep::{FnRunner, RunOptions, Shard, SweepConfig, TrialFn, run_sweep};
use mogt_envs::grasp::{AngleRange, PreGraspGrid, StopReason, TrialSeeds};
use mogt_mdp::seed::splitmix64;

/// Stand-in physics: the expected count peaks at spread 60, F1=F2 40, F3 20 (about 3), and
/// the end-grasp closes further when more is held.
fn peaked_trial(p: &PreGrasp, s: TrialSeeds) -> SfrTrial {
    let (sd, a, b) = p.degrees();
    let d2 =
        ((sd - 60.0) / 60.0).powi(2) + ((a - 40.0) / 12.0).powi(2) + ((b - 20.0) / 20.0).powi(2);
    let mean = 3.2 * (-d2).exp();
    let u = (splitmix64(s.routine) >> 11) as f64 / (1u64 << 53) as f64;
    let held = (mean + u - 0.5).round().max(0.0) as usize;
    let mut end = p.joints();
    end[1] += (30.0 + 10.0 * held as f64).to_radians();
    SfrTrial {
        held,
        spilled: 0,
        steps: 5,
        ticks: 5,
        stop: StopReason::Stalled,
        end_grasp: end,
        physics_steps: 0,
    }
}

fn peaked() -> FnRunner<impl TrialFn> {
    FnRunner::new(|p, s, _| Ok(peaked_trial(p, s)))
}

/// Holds 1 always from a pre-grasp with F3 above 50 deg, else 1 on half the trial seeds.
fn sure_or_coin() -> FnRunner<impl TrialFn> {
    FnRunner::new(|p, s, _| {
        let held = usize::from(p.degrees().2 > 50.0 || splitmix64(s.routine) & 1 == 1);
        Ok(SfrTrial {
            held,
            ..peaked_trial(p, s)
        })
    })
}

/// A 3 x 7 x 7 sweep of `runner`, 6 trials per pre-grasp, without traces.
fn small_sweep<R: TrialRunner>(runner: &R) -> (tempfile::TempDir, SweepData) {
    let tmp = tempfile::tempdir().unwrap();
    let config = SweepConfig {
        grid: PreGraspGrid {
            spread: AngleRange::new(0.0, 120.0, 60.0),
            f12: AngleRange::new(30.0, 60.0, 5.0),
            f3: AngleRange::new(0.0, 60.0, 10.0),
        },
        trials: 6,
        traces: false,
        ..SweepConfig::default()
    };
    run_sweep(
        tmp.path(),
        &config,
        Shard::WHOLE,
        runner,
        &RunOptions::default(),
    )
    .unwrap();
    let data = SweepData::load(tmp.path()).unwrap();
    (tmp, data)
}

#[test]
fn more_trials_continue_the_same_stream() {
    let p = PreGrasp::from_degrees(60.0, 40.0, 20.0);
    let mut a = evaluate(&peaked(), &p, 10, 7).unwrap();
    a.extend(evaluate_from(&peaked(), &p, 10, 6, 7).unwrap());
    assert_eq!(a, evaluate(&peaked(), &p, 16, 7).unwrap());
    assert_ne!(a, evaluate(&peaked(), &p, 16, 8).unwrap());
}

#[test]
fn a_tie_for_the_best_is_broken_by_more_trials() {
    let coin = PreGrasp::from_degrees(0.0, 40.0, 10.0);
    let sure = PreGrasp::from_degrees(0.0, 40.0, 60.0);
    let third = PreGrasp::from_degrees(0.0, 40.0, 30.0);
    // Both best candidates start at P(1) = 0.5 (a tie), the third lower; `sure` is second,
    // so "first wins" would pick the wrong one.
    let half = |p: &PreGrasp| {
        let mut v = evaluate(&sure_or_coin(), p, 20, 3).unwrap();
        for (i, t) in v.iter_mut().enumerate() {
            t.held = i % 2;
        }
        v
    };
    let evals = vec![
        (coin, half(&coin)),
        (sure, half(&sure)),
        (third, Vec::new()),
    ];
    let score = |o: &GraspOutcome| prob(o, 1);
    let mut candidates: Vec<Candidate> = evals
        .iter()
        .enumerate()
        .map(|(i, (p, v))| {
            let o = outcome_of(v);
            Candidate {
                pre_grasp: deg(p),
                cluster_size: 1,
                score: if i == 2 { 0.1 } else { score(&o) },
                outcome: o,
                tie_break: None,
                synergy: None,
                from: None,
            }
        })
        .collect();
    assert_eq!(candidates[0].score, candidates[1].score);
    let chosen = break_ties(&sure_or_coin(), 20, 3, &mut candidates, &evals, &score).unwrap();
    assert_eq!(chosen, 1);
    let tb = candidates[1].tie_break.as_ref().unwrap();
    assert_eq!(tb.trials, 40, "one extra round was enough");
    assert!(score(tb) > score(candidates[0].tie_break.as_ref().unwrap()));
    assert!(
        candidates[2].tie_break.is_none(),
        "only tied candidates get more trials"
    );
    // No tie: no extra trials.
    candidates[0].score = 0.2;
    for c in &mut candidates {
        c.tie_break = None;
    }
    assert_eq!(
        break_ties(&sure_or_coin(), 20, 3, &mut candidates, &evals, &score).unwrap(),
        1
    );
    assert!(candidates.iter().all(|c| c.tie_break.is_none()));
}

#[test]
fn selection_finds_the_peak_and_writes_a_solvable_model() {
    let (_tmp, data) = small_sweep(&peaked());
    let cfg = SelectConfig {
        eval_trials: 40,
        ..SelectConfig::default()
    };
    let (types, report) = select(&data, &peaked(), &cfg).unwrap();
    assert_eq!(report.bepg.spread_deg, 60.0);
    let b = types.get("bepg").unwrap();
    assert!(
        (b.pre_grasp.f12_deg - 40.0).abs() < 8.0 && (b.pre_grasp.f3_deg - 20.0).abs() < 15.0,
        "{b:?}"
    );
    assert!(b.sfr_outcome.mean > 2.0);
    for (k, c) in report.cppg.iter().enumerate() {
        let best = c.candidates[c.chosen].score;
        assert!(c.candidates.iter().all(|x| x.score <= best));
        assert_eq!(types.grasps[k].sfr_outcome, c.candidates[c.chosen].outcome);
    }
    // The end-grasp of BEPG sits in the cluster that holds most: F1 closed by >= 50 deg.
    assert!(b.end_grasp_deg[1] - b.pre_grasp.f12_deg > 45.0, "{b:?}");
    assert!(types.get("mcpg").unwrap().volume_m3 > 0.0);
    let model = model_json(&types, 10);
    let m = mogt_mdp::MogtMdp::from_json_str(&model.to_string()).unwrap();
    assert_eq!(m.actions().len(), 4);
    let maps = agp_maps(&data).unwrap();
    assert_eq!(maps.len(), 3);
    assert_eq!(maps[1].values.len(), 7);
}

#[test]
fn bad_config_is_rejected() {
    let c = SelectConfig {
        filter_quantile: 1.0,
        ..SelectConfig::default()
    };
    assert!(
        c.validate()
            .unwrap_err()
            .to_string()
            .contains("filter_quantile")
    );
    assert!(
        SelectConfig {
            targets: vec![0],
            ..SelectConfig::default()
        }
        .validate()
        .is_err()
    );
}

/// SFR as [`peaked`]; its synergy holds 4 where SFR's expected count is below 1.5 and 1 near
/// SFR's peak, so the two routines rank the pre-grasps the other way round.
struct SynergyElsewhere;

impl TrialRunner for SynergyElsewhere {
    type Worker = ();
    fn worker(&self) -> Result<()> {
        Ok(())
    }
    fn run(
        &self,
        _: &mut (),
        p: &PreGrasp,
        s: TrialSeeds,
        _: &mut dyn FnMut(&mogt_envs::world::SensorFrame),
    ) -> Result<SfrTrial> {
        Ok(peaked_trial(p, s))
    }
    fn trace_scale(&self) -> crate::sweep::TraceScale {
        crate::sweep::TraceScale {
            taxel_full_scale: 10.0,
            strain_full_scale: 1.0,
        }
    }
    fn run_synergy(
        &self,
        _: &mut (),
        p: &PreGrasp,
        _: &mogt_envs::grasp::Synergy,
        pile: u64,
    ) -> Result<Option<SfrTrial>> {
        let (sd, a, b) = p.degrees();
        let d2 = ((sd - 60.0) / 60.0).powi(2)
            + ((a - 40.0) / 12.0).powi(2)
            + ((b - 20.0) / 20.0).powi(2);
        let held = if 3.2 * (-d2).exp() < 1.5 { 4 } else { 1 };
        let seeds = TrialSeeds::derive(pile, p.key(), 0);
        Ok(Some(SfrTrial {
            held,
            ..peaked_trial(p, seeds)
        }))
    }
}

#[test]
fn bepg_by_the_synergy_pools_every_candidate_and_out_holds_the_selected_types() {
    let (_tmp, data) = small_sweep(&SynergyElsewhere);
    let sfr = SelectConfig {
        eval_trials: 20,
        ..SelectConfig::default()
    };
    let by_synergy = SelectConfig {
        bepg_by: BepgBy::Synergy,
        ..sfr.clone()
    };
    let (t_sfr, r_sfr) = select(&data, &SynergyElsewhere, &sfr).unwrap();
    let (t_syn, r_syn) = select(&data, &SynergyElsewhere, &by_synergy).unwrap();
    // By SFR nothing runs the candidates' synergies and nothing is pooled.
    assert!(
        r_sfr
            .bepg
            .candidates
            .iter()
            .all(|c| c.synergy.is_none() && c.from.is_none())
    );
    // By the synergy every BEPG candidate has one, the CPPGs' candidates are among them, and
    // the winner is a best synergy; the CPPGs are chosen as before.
    let b = &r_syn.bepg;
    assert!(b.candidates.iter().all(|c| c.synergy.is_some()));
    let pooled = b.candidates.iter().filter(|c| c.from.is_some()).count();
    let cppg_candidates: usize = r_syn.cppg.iter().map(|c| c.candidates.len()).sum();
    assert_eq!(pooled, cppg_candidates);
    let mean = |c: &Candidate| c.synergy.as_ref().unwrap().mean;
    let best = b.candidates.iter().map(mean).fold(f64::MIN, f64::max);
    assert_eq!(mean(&b.candidates[b.chosen]), best);
    let bepg = t_syn.get("bepg").unwrap();
    assert!(b.candidates[b.chosen].from.is_some(), "{bepg:?}");
    assert!((bepg.synergy_outcome.mean - 4.0).abs() < 1e-12);
    for g in &t_syn.grasps {
        assert!(g.synergy_outcome.mean <= bepg.synergy_outcome.mean);
    }
    // By SFR, BEPG sits at SFR's peak, where this synergy holds 1.
    assert!(t_sfr.get("bepg").unwrap().sfr_outcome.mean > 2.0);
    assert!((t_sfr.get("bepg").unwrap().synergy_outcome.mean - 1.0).abs() < 1e-12);
    assert_eq!(r_sfr.cppg, r_syn.cppg);
}
