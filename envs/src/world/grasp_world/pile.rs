//! Pile building and caching: the base scene snapshot, seeded drops settled once per pile
//! index, and `reset` restoring a cached pile exactly.

use rand::Rng as _;
use rapier3d::prelude::*;

use super::super::config::Domain;
use super::super::hand::HandConfig;
use super::{GraspWorld, LinkForces, Phase};
use crate::error::{Error, Result};
use crate::world::scene;
use mogt_mdp::seed::{rng_from_seed, substream};

/// A copy of every rapier set: restoring it with `clone_from` reuses the world's allocations.
#[derive(Clone)]
pub(super) struct Snapshot {
    bodies: RigidBodySet,
    colliders: ColliderSet,
    islands: IslandManager,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    /// Highest point of the settled pile (object centres plus the largest bounding radius), m.
    pub(super) top: f32,
}

impl Snapshot {
    /// Copies every set of `pw`.
    pub(super) fn of(pw: &PhysicsWorld, top: f32) -> Self {
        Self {
            bodies: pw.bodies.clone(),
            colliders: pw.colliders.clone(),
            islands: pw.islands.clone(),
            broad_phase: pw.broad_phase.clone(),
            narrow_phase: pw.narrow_phase.clone(),
            impulse_joints: pw.impulse_joints.clone(),
            multibody_joints: pw.multibody_joints.clone(),
            top,
        }
    }

    /// Overwrites every set of `pw` with this snapshot.
    pub(super) fn restore_into(&self, pw: &mut PhysicsWorld) {
        pw.bodies.clone_from(&self.bodies);
        pw.colliders.clone_from(&self.colliders);
        pw.islands.clone_from(&self.islands);
        pw.broad_phase.clone_from(&self.broad_phase);
        pw.narrow_phase.clone_from(&self.narrow_phase);
        pw.impulse_joints.clone_from(&self.impulse_joints);
        pw.multibody_joints.clone_from(&self.multibody_joints);
    }
}

impl GraspWorld {
    fn build_pile(&mut self, index: usize) -> Snapshot {
        self.redrop(index, 0);
        let max = self.cfg.pile.max_settle_steps;
        for i in 0..max {
            self.pw.step();
            if i > 30 && i % 10 == 0 {
                let all_asleep = self
                    .objects
                    .iter()
                    .all(|(b, _)| self.pw.bodies[*b].is_sleeping());
                if all_asleep {
                    break;
                }
            }
        }
        let top = self
            .objects
            .iter()
            .map(|(b, _)| self.pw.bodies[*b].translation().z)
            .fold(0.0, f32::max);
        let r = (0..self.objects.len())
            .map(|i| scene::bounding_radius(&self.cfg.pile, scene::shape_of(&self.cfg.pile, i)))
            .fold(0.0, f32::max);
        Snapshot::of(&self.pw, top + r)
    }

    /// Re-drops pile `index` from its seeded poses and runs `steps` physics steps of the bare
    /// pile settling (hand parked, no sensors). Leaves the world parked on that unsettled pile;
    /// for benchmarks of the bare pile's step cost and for pictures of the drop.
    pub fn redrop(&mut self, index: usize, steps: u32) {
        self.base.restore_into(&mut self.pw);
        let mut rng = rng_from_seed(substream(substream(self.seed, 0), index as u64));
        let poses = scene::drop_poses(&self.cfg.pile, &self.source, &mut rng);
        for ((b, _), pose) in self.objects.iter().zip(poses) {
            let body = &mut self.pw.bodies[*b];
            body.set_position(pose, true);
            body.set_linvel(Vector::ZERO, true);
            body.set_angvel(Vector::ZERO, true);
        }
        for _ in 0..steps {
            self.pw.step();
            self.trial.steps += 1;
        }
        self.trial.phase = Phase::Parked;
    }

    /// Runs `steps` bare physics steps with the hand held where it is (no breakaway rule, no
    /// sensor update, no phase change); for benchmarks and for letting a scene settle.
    pub fn step_idle(&mut self, steps: u32) {
        for _ in 0..steps {
            self.pw.step();
            self.trial.steps += 1;
        }
    }

    /// Makes sure pile `index` (0..cache_size) is settled and cached. Building a pile that is
    /// not cached yet discards the current scene: call [`Self::reset`] afterwards.
    pub fn prepare_pile(&mut self, index: usize) -> Result<()> {
        if index >= self.cache.len() {
            return Err(Error::config(
                "pile index",
                format!("{index} >= cache_size"),
            ));
        }
        if self.cache[index].is_none() {
            let s = self.build_pile(index);
            self.cache[index] = Some(s);
        }
        Ok(())
    }

    /// Starts a trial: restores settled pile `pile_seed % cache_size` exactly (cloning the
    /// cached sets; dropped and settled on first use), parks the hand open above the source bin
    /// and seeds the trial's random stream (approach jitter, "real" perturbations) from
    /// `pile_seed`. No allocation once the pile is cached.
    pub fn reset(&mut self, pile_seed: u64) -> Result<()> {
        let index = (pile_seed % self.cache.len() as u64) as usize;
        self.prepare_pile(index)?;
        if let Some(s) = &self.cache[index] {
            s.restore_into(&mut self.pw);
            self.trial.pile_top = s.top;
        }
        self.trial.rng = rng_from_seed(substream(substream(self.seed, 1), pile_seed));
        self.trial.q = HandConfig::default();
        self.trial.pregrasp = HandConfig::default();
        self.trial.broke = [false; 3];
        self.trial.phase = Phase::Parked;
        self.trial.last_plan = None;
        self.trial.failed_len = 0;
        self.trial.fail_streak = 0;
        self.trial.hand_pose = self.park_pose(self.source.centre);
        self.teleport_hand();
        if self.cfg.domain == Domain::Real {
            self.perturb_objects();
        }
        self.trial.forces = LinkForces::default();
        self.update_sensors();
        Ok(())
    }

    pub(super) fn perturb_objects(&mut self) {
        let (friction_jitter, mass_jitter) =
            (self.cfg.real.friction_jitter, self.cfg.real.mass_jitter);
        let (f0, m0) = (self.cfg.pile.friction, self.cfg.pile.mass);
        for i in 0..self.objects.len() {
            let fj = 1.0 + friction_jitter * (2.0 * self.trial.rng.random::<f32>() - 1.0);
            let mj = 1.0 + mass_jitter * (2.0 * self.trial.rng.random::<f32>() - 1.0);
            let c = &mut self.pw.colliders[self.objects[i].1];
            c.set_friction(f0 * fj);
            c.set_mass(m0 * mj);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_world;
    use crate::error::Error;
    use crate::grasp::PreGrasp;
    use crate::world::Phase;

    #[test]
    fn reset_restores_the_cached_pile_bit_for_bit() {
        let mut w = test_world(4);
        w.reset(7).unwrap();
        let h0 = w.state_hash();
        w.approach(&PreGrasp::from_degrees(0.0, 40.0, 40.0), None)
            .unwrap();
        w.close_to_stop(10).unwrap();
        assert_ne!(w.state_hash(), h0, "the trial moved something");
        w.reset(7).unwrap();
        assert_eq!(w.state_hash(), h0);
        assert_eq!(w.phase(), Phase::Parked);
        // Seeds with the same index modulo the cache pick the same pile.
        w.reset(9).unwrap();
        assert_eq!(w.state_hash(), h0);
    }

    #[test]
    fn a_pile_index_past_the_cache_is_a_config_error() {
        let mut w = test_world(2);
        let e = w.prepare_pile(2).unwrap_err();
        assert!(matches!(e, Error::InvalidConfig { .. }), "{e}");
        assert!(e.to_string().contains("pile index"), "{e}");
    }

    #[test]
    fn redrop_leaves_the_objects_falling_in_the_source_bin() {
        let mut w = test_world(3);
        let s0 = w.total_steps();
        w.redrop(0, 5);
        assert_eq!(w.total_steps(), s0 + 5);
        let (source, _) = w.bins();
        for p in w.object_positions() {
            assert!(source.contains_xy(p[0], p[1], 0.0), "{p:?}");
            assert!(p[2] > 0.0);
        }
    }
}
