//! Approach and aim: where the hand enters the pile (densest spot or capture-footprint
//! planner, seeded jitter) and the descent until the palm presses the pile.

use rand::Rng as _;
use rapier3d::prelude::*;

use super::super::config::{AimMode, Domain};
use super::super::hand::HandConfig;
use super::{ApproachReport, FootprintAim, GraspWorld, Phase, gauss};
use crate::error::{Error, Result};
use crate::grasp::PreGrasp;

impl GraspWorld {
    /// Hand frame pose facing down (+z_h = world -z) at `xy`, palm height `z`, yaw `yaw`.
    pub(super) fn down_pose(x: f32, y: f32, z: f32, yaw: f32) -> Pose {
        let rot = Rotation::from_rotation_z(yaw) * Rotation::from_rotation_x(std::f32::consts::PI);
        Pose::from_parts(Vector::new(x, y, z), rot)
    }

    pub(super) fn park_pose(&self, xy: [f32; 2]) -> Pose {
        let z = self.source.height + 0.35;
        Self::down_pose(xy[0], xy[1], z, 0.0)
    }

    /// Approaches above `target_xy` (pile centre plus seeded jitter when `None`) with a seeded
    /// random yaw, sets the pre-grasp, and descends until the palm presses the pile top, a
    /// finger nears the floor, or the palm reaches `motion.min_palm_height`.
    pub fn approach(
        &mut self,
        pregrasp: &PreGrasp,
        target_xy: Option<[f32; 2]>,
    ) -> Result<ApproachReport> {
        let (aim, aim_radius, j) = {
            let m = &self.cfg.motion;
            (m.aim, m.aim_radius, m.target_jitter)
        };
        self.trial.last_plan = None;
        let xy = match target_xy {
            Some(xy) => {
                if !(xy[0].is_finite() && xy[1].is_finite()) {
                    return Err(Error::config("target_xy", "must be finite"));
                }
                xy
            }
            None => {
                let (c, yaw) = match aim {
                    AimMode::Footprint | AimMode::Oracle => {
                        let [x, y, yaw] = self.plan_footprint_aim().target;
                        ([x, y], Some(yaw))
                    }
                    AimMode::Depth => {
                        self.require(Phase::Parked, "approach")?;
                        self.capture_depth();
                        let [x, y, yaw] = self.plan_depth_aim().target;
                        ([x, y], Some(yaw))
                    }
                    AimMode::Densest if aim_radius > 0.0 => (self.densest_point(aim_radius), None),
                    AimMode::Densest => (self.source.centre, None),
                };
                self.trial.last_plan = Some(c);
                let xy = [
                    c[0] + j * (2.0 * self.trial.rng.random::<f32>() - 1.0),
                    c[1] + j * (2.0 * self.trial.rng.random::<f32>() - 1.0),
                ];
                if let Some(yaw) = yaw {
                    return self.approach_pose(pregrasp, xy, yaw);
                }
                xy
            }
        };
        let yaw_jitter = self.cfg.motion.yaw_jitter_deg.to_radians();
        let yaw = yaw_jitter * (2.0 * self.trial.rng.random::<f32>() - 1.0);
        self.approach_pose(pregrasp, xy, yaw)
    }

    /// The object position (x, y) in the source bin with the most other objects within
    /// `radius` (ties: lowest index), or the bin centre when the bin is empty. O(N^2), no
    /// allocation. Stands in for the paper's camera choosing where to insert the hand.
    pub fn densest_point(&self, radius: f32) -> [f32; 2] {
        let r2 = radius * radius;
        let margin = self.cfg.motion.wall_margin;
        let mut best = (0usize, self.source.centre);
        let mut found = false;
        for (i, (bi, _)) in self.objects.iter().enumerate() {
            let p = self.pw.bodies[*bi].translation();
            if !self.source.contains_xy(p.x, p.y, -margin) || p.z > self.source.height {
                continue;
            }
            let mut n = 0;
            for (j, (bj, _)) in self.objects.iter().enumerate() {
                if i == j {
                    continue;
                }
                let q = self.pw.bodies[*bj].translation();
                let (dx, dy) = (q.x - p.x, q.y - p.y);
                if dx * dx + dy * dy <= r2 && q.z <= self.source.height {
                    n += 1;
                }
            }
            if !found || n > best.0 {
                best = (n, [p.x, p.y]);
                found = true;
            }
        }
        best.1
    }

    /// The approach that puts the most settled objects inside the hand's capture footprint
    /// (`motion.footprint`), planned on the objects' exact positions (the `oracle` aim): every
    /// object resting in the source bin (inside the wall margin) is tried as the palm centre
    /// with `yaw_steps` yaws; the first best wins. Points near a remembered failed approach are
    /// skipped while another qualifies. Falls back to the densest spot with yaw 0 (count 0)
    /// when no object qualifies. O(N^2 * yaw_steps), no allocation.
    pub fn plan_footprint_aim(&self) -> FootprintAim {
        let at = |i: usize| {
            let t = self.pw.bodies[self.objects[i].0].translation();
            [t.x, t.y, t.z]
        };
        let n = self.objects.len();
        let best = self
            .best_footprint(n, at, true)
            .or_else(|| self.best_footprint(n, at, false));
        match best {
            Some((n, target)) => FootprintAim {
                target,
                count: n as f32 / 9.0,
            },
            None => {
                let c = self.densest_point(self.cfg.motion.aim_radius.max(1e-3));
                FootprintAim {
                    target: [c[0], c[1], 0.0],
                    count: 0.0,
                }
            }
        }
    }

    /// The footprint planner on the objects the last depth image shows (the `depth` aim; call
    /// [`Self::capture_depth`] first): as [`Self::plan_footprint_aim`] on the seen centres.
    /// Falls back to the seen object nearest the bin centre, then to the bin centre (count 0).
    pub fn plan_depth_aim(&self) -> FootprintAim {
        let seen = self.depth.seen();
        let at = |i: usize| seen[i];
        let best = self
            .best_footprint(seen.len(), at, true)
            .or_else(|| self.best_footprint(seen.len(), at, false));
        if let Some((n, target)) = best {
            return FootprintAim {
                target,
                count: n as f32 / 9.0,
            };
        }
        let c = self.source.centre;
        let d2 = |p: &[f32; 3]| (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2);
        let near = seen.iter().min_by(|a, b| d2(a).total_cmp(&d2(b)));
        let target = near.map_or([c[0], c[1], 0.0], |p| [p[0], p[1], 0.0]);
        FootprintAim { target, count: 0.0 }
    }

    /// The footprint search over `n` object centres `at(i)`: (9 x the robust count, [x, y,
    /// yaw]) of the best pose, none when no centre qualifies. With `avoid_failures`, centres
    /// near a remembered failed approach do not qualify.
    fn best_footprint(
        &self,
        n: usize,
        at: impl Fn(usize) -> [f32; 3],
        avoid_failures: bool,
    ) -> Option<(u32, [f32; 3])> {
        if !avoid_failures && self.trial.failed_len == 0 {
            // Nothing was excluded: the first search already said no centre qualifies.
            return None;
        }
        let m = &self.cfg.motion;
        let fp = &m.footprint;
        let rim = self.source.height;
        let margin = m.wall_margin;
        let r2 = fp.centre_radius * fp.centre_radius;
        let d = fp.placement_error;
        let mut best: Option<(u32, [f32; 3])> = None;
        for i in 0..n {
            let c = at(i);
            if !self.source.contains_xy(c[0], c[1], -margin) || c[2] > rim {
                continue;
            }
            if avoid_failures && self.near_failure([c[0], c[1]]) {
                continue;
            }
            for k in 0..fp.yaw_steps {
                let yaw = std::f32::consts::TAU * k as f32 / fp.yaw_steps as f32;
                let (sn, cs) = yaw.sin_cos();
                let mut count = 0u32;
                for j in 0..n {
                    let p = at(j);
                    if p[2] > rim {
                        continue;
                    }
                    let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
                    // Hand frame of `down_pose(.., yaw)`: world xy = Rz(yaw) (x_h, -y_h).
                    let (xh, yh) = (cs * dx + sn * dy, sn * dx - cs * dy);
                    // Robust to the placement error: the palm centre shifted by each of
                    // the 3 x 3 offsets in +-`placement_error` (hand frame).
                    for ox in [-d, 0.0, d] {
                        for oy in [-d, 0.0, d] {
                            let (x, y) = (xh - ox, yh - oy);
                            let in_centre = x * x + y * y <= r2;
                            let in_row = (fp.row_x[0]..=fp.row_x[1]).contains(&x)
                                && (fp.row_y[0]..=fp.row_y[1]).contains(&y);
                            count += u32::from(in_centre || in_row);
                        }
                    }
                }
                if best.is_none_or(|(b, _)| count > b) {
                    best = Some((count, [c[0], c[1], yaw]));
                }
            }
        }
        best
    }

    /// [`Self::approach`] with an explicit point and yaw (rad).
    pub fn approach_pose(
        &mut self,
        pregrasp: &PreGrasp,
        xy: [f32; 2],
        yaw: f32,
    ) -> Result<ApproachReport> {
        if self.trial.phase != Phase::Parked {
            return Err(Error::InvalidPhase(format!(
                "approach needs a parked hand, phase is {:?}",
                self.trial.phase
            )));
        }
        let pg = HandConfig::from_pregrasp(pregrasp);
        if !pg.to_array().iter().all(|v| v.is_finite()) {
            return Err(Error::config("pregrasp", "must be finite"));
        }
        let pg = pg.clamped(&self.limits);
        let mut xy = xy;
        if self.cfg.domain == Domain::Real {
            let s = self.cfg.real.approach_noise;
            xy[0] += s * gauss(&mut self.trial.rng);
            xy[1] += s * gauss(&mut self.trial.rng);
        }
        // Keep the palm centre well inside the bin so fingers do not rake the walls.
        let margin = self.cfg.motion.wall_margin;
        for (a, v) in xy.iter_mut().enumerate() {
            let lo = self.source.centre[a] - (self.source.half[a] - margin).max(0.0);
            let hi = self.source.centre[a] + (self.source.half[a] - margin).max(0.0);
            *v = v.clamp(lo, hi);
        }
        self.trial.pregrasp = pg;
        self.trial.q = pg;
        self.trial.broke = [false; 3];
        self.trial.sensors.pregrasp = pg.to_array();
        // Start with the lowest hand point just above the pile top.
        self.trial.hand_pose = Self::down_pose(xy[0], xy[1], 0.0, yaw);
        let low = self.lowest_hand_z(&pg);
        let z0 = self.trial.pile_top + 0.01 - low;
        self.trial.hand_pose = Self::down_pose(xy[0], xy[1], z0, yaw);
        self.teleport_hand();
        let m = &self.cfg.motion;
        let (min_palm, floor, press_force) = (m.min_palm_height, m.floor_clearance, m.press_force);
        let dz = m.descend_speed * self.dt;
        let mut steps = 0;
        let mut pressed = false;
        let max_steps = ((z0 / dz).ceil() as u32 + 10).min(2000);
        while steps < max_steps {
            let mut next = self.trial.hand_pose;
            next.translation.z -= dz;
            // The lowest point moves with the palm.
            let low = self.lowest_hand_z(&pg) - dz;
            if next.translation.z < min_palm || low < floor {
                break;
            }
            self.step_to(pg, next);
            steps += 1;
            if self.trial.forces.palm > press_force {
                pressed = true;
                break;
            }
            let fmax = self
                .trial
                .forces
                .proximal
                .iter()
                .chain(&self.trial.forces.distal)
                .copied()
                .fold(0.0, f32::max);
            if fmax > 3.0 * self.cfg.hand.breakaway_force {
                break;
            }
        }
        self.trial.phase = Phase::InPile;
        self.update_sensors();
        Ok(ApproachReport {
            palm_height: self.trial.hand_pose.translation.z,
            pressed,
            steps,
            target: [xy[0], xy[1], yaw],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_world;
    use crate::error::Error;
    use crate::grasp::PreGrasp;
    use crate::world::Phase;

    #[test]
    fn the_palm_is_kept_inside_the_wall_margin() {
        let mut w = test_world(3);
        let (source, _) = w.bins();
        let far = [source.centre[0] + 10.0, source.centre[1] - 10.0];
        let pg = PreGrasp::from_degrees(0.0, 30.0, 30.0);
        let r = w.approach_pose(&pg, far, 0.5).unwrap();
        let margin = w.config().motion.wall_margin;
        for a in 0..2 {
            let d = (r.target[a] - source.centre[a]).abs();
            assert!(d <= source.half[a] - margin + 1e-6, "axis {a}: {d}");
        }
        assert_eq!(r.target[2], 0.5);
        assert_eq!(w.phase(), Phase::InPile);
        assert!(r.palm_height < w.bins().0.height + 0.35);
    }

    #[test]
    fn approach_checks_its_inputs_and_phase() {
        let mut w = test_world(2);
        let pg = PreGrasp::from_degrees(0.0, 30.0, 30.0);
        let e = w.approach(&pg, Some([f32::NAN, 0.0])).unwrap_err();
        assert!(matches!(e, Error::InvalidConfig { .. }), "{e}");
        let bad = PreGrasp {
            f3: f64::INFINITY,
            ..pg
        };
        assert!(w.approach(&bad, None).is_err());
        w.approach(&pg, None).unwrap();
        assert!(matches!(w.approach(&pg, None), Err(Error::InvalidPhase(_))));
    }

    #[test]
    fn aim_points_lie_in_the_source_bin() {
        let w = test_world(6);
        let (source, _) = w.bins();
        let d = w.densest_point(0.05);
        assert!(source.contains_xy(d[0], d[1], 0.0), "{d:?}");
        let aim = w.plan_footprint_aim();
        assert!(source.contains_xy(aim.target[0], aim.target[1], 0.0));
        assert!(
            aim.count >= 1.0,
            "the aim covers the object it is centred on"
        );
    }
}
