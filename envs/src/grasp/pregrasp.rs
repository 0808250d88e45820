//! The pre-grasp set: a regular grid of spread x F1=F2 base angle x F3 base angle.
//!
//! The paper samples 9,000 pre-grasps with 20 deg spread steps and 3 deg finger-base steps; the
//! reading that fits its count is 10 spreads (0..=180 step 20) x 20 F1=F2 angles (30..=87 step 3)
//! x 45 F3 angles (0..=132 step 3). Ids are positions in the grid's enumeration order
//! (spread-major, then F1=F2, then F3), so they are stable for a given grid; [`PreGrasp::key`]
//! depends only on the angles, so a pre-grasp present in two grids gets the same random streams.

use crate::world::HandConfig;
use serde::{Deserialize, Serialize};

use super::{DISTAL_RATIO, Result, invalid};
use crate::world::HandSpec;

/// An inclusive range of angles in degrees: `start, start + step, ..., <= stop`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AngleRange {
    /// First angle, degrees.
    pub start_deg: f64,
    /// Last angle (inclusive, if hit by the step), degrees.
    pub stop_deg: f64,
    /// Step, degrees (> 0).
    pub step_deg: f64,
}

impl AngleRange {
    /// A range from `start` to `stop` (inclusive) in steps of `step`, degrees.
    #[must_use]
    pub const fn new(start_deg: f64, stop_deg: f64, step_deg: f64) -> Self {
        Self {
            start_deg,
            stop_deg,
            step_deg,
        }
    }

    /// The angles of the range in degrees.
    ///
    /// # Errors
    /// A non-finite value, a step <= 0 or `stop < start`.
    pub fn values(&self, field: &str) -> Result<Vec<f64>> {
        if !(self.start_deg.is_finite() && self.stop_deg.is_finite() && self.step_deg.is_finite()) {
            return Err(invalid(field, "angles must be finite"));
        }
        if self.step_deg <= 0.0 {
            return Err(invalid(
                field,
                format!("step_deg must be > 0, got {}", self.step_deg),
            ));
        }
        if self.stop_deg < self.start_deg {
            return Err(invalid(field, "stop_deg must be >= start_deg"));
        }
        let n = ((self.stop_deg - self.start_deg) / self.step_deg + 1e-9).floor() as usize + 1;
        if n > 100_000 {
            return Err(invalid(field, format!("{n} values is too many")));
        }
        Ok((0..n)
            .map(|i| self.start_deg + i as f64 * self.step_deg)
            .collect())
    }
}

/// The grid the pre-grasp set is built from (all angles in degrees).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PreGraspGrid {
    /// Spread angles, degrees. Default (paper): 0..=180 step 20 (10 values).
    pub spread: AngleRange,
    /// Base (proximal) angle of F1 = F2, degrees. Default (paper): 30..=87 step 3 (20 values).
    pub f12: AngleRange,
    /// Base (proximal) angle of F3, degrees. Default (paper): 0..=132 step 3 (45 values).
    pub f3: AngleRange,
}

impl Default for PreGraspGrid {
    fn default() -> Self {
        Self::paper()
    }
}

impl PreGraspGrid {
    /// The paper's 9,000-pre-grasp grid.
    #[must_use]
    pub const fn paper() -> Self {
        Self {
            spread: AngleRange::new(0.0, 180.0, 20.0),
            f12: AngleRange::new(30.0, 87.0, 3.0),
            f3: AngleRange::new(0.0, 132.0, 3.0),
        }
    }

    /// A 480-pre-grasp subset of the paper grid for quick runs: spreads 0, 60, 120, 180;
    /// F1=F2 30..=84 step 6 (10); F3 0..=132 step 12 (12). Every point is also a paper-grid point.
    #[must_use]
    pub const fn small() -> Self {
        Self {
            spread: AngleRange::new(0.0, 180.0, 60.0),
            f12: AngleRange::new(30.0, 84.0, 6.0),
            f3: AngleRange::new(0.0, 132.0, 12.0),
        }
    }

    /// Builds the set for the default hand ([`Self::build_for`] with `HandSpec::default()`).
    ///
    /// # Errors
    /// A malformed range, or angles outside the hand's limits (spread 0-180, proximal 0-140).
    pub fn build(&self) -> Result<PreGraspSet> {
        self.build_for(&HandSpec::default())
    }

    /// Builds the set, checking every angle against `hand`'s joint limits.
    ///
    /// # Errors
    /// A malformed range, or angles outside the hand's limits.
    pub fn build_for(&self, hand: &HandSpec) -> Result<PreGraspSet> {
        let spreads = self.spread.values("grid.spread")?;
        let f12s = self.f12.values("grid.f12")?;
        let f3s = self.f3.values("grid.f3")?;
        check_limits("grid.spread", &spreads, hand.spread_max_deg)?;
        check_limits("grid.f12", &f12s, hand.proximal_max_deg)?;
        check_limits("grid.f3", &f3s, hand.proximal_max_deg)?;
        let total = spreads.len() * f12s.len() * f3s.len();
        if total > u32::MAX as usize / 2 {
            return Err(invalid("grid", "too many pre-grasps"));
        }
        let mut items = Vec::with_capacity(total);
        for &s in &spreads {
            for &a in &f12s {
                for &b in &f3s {
                    let id = items.len() as u32;
                    items.push(PreGrasp {
                        id,
                        spread: s.to_radians(),
                        f12: a.to_radians(),
                        f3: b.to_radians(),
                    });
                }
            }
        }
        Ok(PreGraspSet {
            grid: *self,
            spreads_deg: spreads,
            items,
        })
    }
}

fn check_limits(field: &str, v: &[f64], max_deg: f32) -> Result<()> {
    let (lo, hi) = (0.0, f64::from(max_deg));
    for &x in v {
        if x < lo - 1e-9 || x > hi + 1e-9 {
            return Err(invalid(
                field,
                format!("{x} deg outside the joint limits {lo}..={hi}"),
            ));
        }
    }
    Ok(())
}

/// One pre-grasp: the spread and the finger base angles, radians, with its id in its set.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PreGrasp {
    /// Position in the set's enumeration order (stable for a given grid).
    pub id: u32,
    /// Spread, radians.
    pub spread: f64,
    /// Proximal angle of F1 and F2, radians.
    pub f12: f64,
    /// Proximal angle of F3, radians.
    pub f3: f64,
}

impl PreGrasp {
    /// A pre-grasp (id 0) from angles in degrees.
    #[must_use]
    pub fn from_degrees(spread_deg: f64, f12_deg: f64, f3_deg: f64) -> Self {
        Self {
            id: 0,
            spread: spread_deg.to_radians(),
            f12: f12_deg.to_radians(),
            f3: f3_deg.to_radians(),
        }
    }

    /// The hand configuration: distal joints at 1/3 of their proximal (the Barrett coupling).
    #[must_use]
    pub fn joints(&self) -> HandConfig<f64> {
        HandConfig::from_array([
            self.spread,
            self.f12,
            self.f12,
            self.f3,
            self.f12 * DISTAL_RATIO,
            self.f12 * DISTAL_RATIO,
            self.f3 * DISTAL_RATIO,
        ])
    }

    /// `(spread, f12, f3)` in degrees.
    #[must_use]
    pub fn degrees(&self) -> (f64, f64, f64) {
        (
            self.spread.to_degrees(),
            self.f12.to_degrees(),
            self.f3.to_degrees(),
        )
    }

    /// A key that depends only on the angles (rounded to millidegrees), used to derive the
    /// pre-grasp's random streams so they do not depend on the grid it came from.
    #[must_use]
    pub fn key(&self) -> u64 {
        let (s, a, b) = self.degrees();
        let md = |x: f64| ((x * 1000.0).round() as i64).clamp(0, 0x1F_FFFF) as u64;
        (md(s) << 42) | (md(a) << 21) | md(b)
    }
}

/// The pre-grasp set built from a [`PreGraspGrid`].
#[derive(Debug, Clone, PartialEq)]
pub struct PreGraspSet {
    grid: PreGraspGrid,
    spreads_deg: Vec<f64>,
    items: Vec<PreGrasp>,
}

impl PreGraspSet {
    /// The grid the set was built from.
    #[must_use]
    pub fn grid(&self) -> &PreGraspGrid {
        &self.grid
    }

    /// All pre-grasps in id order.
    #[must_use]
    pub fn items(&self) -> &[PreGrasp] {
        &self.items
    }

    /// Number of pre-grasps.
    #[must_use]
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// Whether the set is empty (never, for a built grid).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// The pre-grasp with this id.
    ///
    /// # Errors
    /// [`crate::Error::UnknownPreGrasp`].
    pub fn get(&self, id: u32) -> Result<&PreGrasp> {
        self.items
            .get(id as usize)
            .ok_or(crate::Error::UnknownPreGrasp(id))
    }

    /// The spread values of the grid, degrees.
    #[must_use]
    pub fn spreads_deg(&self) -> &[f64] {
        &self.spreads_deg
    }

    /// Index of the spread value of a pre-grasp in [`Self::spreads_deg`].
    #[must_use]
    pub fn spread_index(&self, p: &PreGrasp) -> usize {
        let s = p.spread.to_degrees();
        self.spreads_deg
            .iter()
            .enumerate()
            .min_by(|a, b| (a.1 - s).abs().total_cmp(&(b.1 - s).abs()))
            .map_or(0, |(i, _)| i)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_grid_has_9000_pregrasps_with_sequential_ids() {
        let set = PreGraspGrid::paper().build().unwrap();
        assert_eq!(set.len(), 9000);
        assert_eq!(set.spreads_deg().len(), 10);
        for (i, p) in set.items().iter().enumerate() {
            assert_eq!(p.id as usize, i);
        }
        let last = set.items()[8999].degrees();
        assert!((last.0 - 180.0).abs() < 1e-9 && (last.1 - 87.0).abs() < 1e-9);
        assert!((last.2 - 132.0).abs() < 1e-9);
    }

    #[test]
    fn small_grid_is_a_subset_of_the_paper_grid() {
        let paper = PreGraspGrid::paper().build().unwrap();
        let keys: std::collections::HashSet<u64> =
            paper.items().iter().map(PreGrasp::key).collect();
        let small = PreGraspGrid::small().build().unwrap();
        assert_eq!(small.len(), 480);
        assert!(small.items().iter().all(|p| keys.contains(&p.key())));
    }

    #[test]
    fn keys_are_unique_and_independent_of_grid() {
        let set = PreGraspGrid::paper().build().unwrap();
        let keys: std::collections::HashSet<u64> = set.items().iter().map(PreGrasp::key).collect();
        assert_eq!(keys.len(), set.len());
        assert_eq!(
            PreGrasp::from_degrees(40.0, 33.0, 9.0).key(),
            set.items()[2 * 900 + 45 + 3].key()
        );
    }

    #[test]
    fn bad_ranges_are_rejected_with_the_field_name() {
        let mut g = PreGraspGrid::paper();
        g.f3.step_deg = 0.0;
        let e = g.build().unwrap_err().to_string();
        assert!(e.contains("grid.f3"), "{e}");
        let mut g = PreGraspGrid::paper();
        g.f12.stop_deg = 150.0;
        assert!(g.build().unwrap_err().to_string().contains("grid.f12"));
    }

    #[test]
    fn joints_follow_the_distal_coupling() {
        let q = PreGrasp::from_degrees(20.0, 60.0, 90.0).joints();
        assert!((q[4].to_degrees() - 20.0).abs() < 1e-9);
        assert!((q[6].to_degrees() - 30.0).abs() < 1e-9);
    }
}
