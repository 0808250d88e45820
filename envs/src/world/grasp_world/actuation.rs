//! Hand actuation: placing the kinematic links (or setting the motor joints) for a joint
//! configuration, one physics step towards it, and the link forces and clearances the drive
//! rules read.

use rapier3d::prelude::*;

use super::super::hand::{HandConfig, HandPoses, NUM_FINGERS, finger_poses, forward_kinematics};
use super::{GraspWorld, LinkForces};

impl GraspWorld {
    fn link_world_poses(&self, q: &HandConfig, hand_pose: &Pose) -> (Pose, HandPoses) {
        let p = forward_kinematics(&self.cfg.hand, q);
        (*hand_pose, p)
    }

    /// Sets every hand body exactly to its pose (no induced velocity).
    pub(super) fn teleport_hand(&mut self) {
        let (h, p) = self.link_world_poses(&self.trial.q, &self.trial.hand_pose);
        let hb = self.hand;
        let mut set = |b: RigidBodyHandle, pose: Pose| {
            let body = &mut self.pw.bodies[b];
            body.set_position(pose, true);
            body.set_next_kinematic_position(pose);
        };
        set(hb.palm.0, h);
        for k in 0..2 {
            set(hb.knuckle[k], h * p.knuckle[k]);
        }
        for k in 0..NUM_FINGERS {
            set(hb.proximal[k].0, h * p.proximal[k]);
            set(hb.distal[k].0, h * p.distal[k]);
        }
        if hb.motors.is_some() {
            for k in 0..NUM_FINGERS {
                for b in [hb.proximal[k].0, hb.distal[k].0] {
                    let body = &mut self.pw.bodies[b];
                    body.set_linvel(Vector::ZERO, true);
                    body.set_angvel(Vector::ZERO, true);
                }
            }
            let q = self.trial.q;
            self.set_motor_targets(&q);
        }
        self.trial.qm = self.trial.q;
    }

    /// Motor set-points of the finger joints (`drive = motor`; no-op otherwise).
    pub(super) fn set_motor_targets(&mut self, q: &HandConfig) {
        let Some(motors) = self.hand.motors else {
            return;
        };
        let (stiff, damp) = (self.cfg.hand.motor_stiffness, self.cfg.hand.motor_damping);
        for (k, pair) in motors.iter().enumerate() {
            for (j, target) in pair.iter().zip([q.proximal[k], q.distal[k]]) {
                if let Some(joint) = self.pw.impulse_joints.get_mut(*j, true) {
                    joint
                        .data
                        .set_motor_position(JointAxis::AngX, -target, stiff, damp);
                }
            }
        }
    }

    /// Joint angles of the motor-driven links (the encoders); `q` for kinematic links.
    pub(super) fn measured_joints(&self) -> HandConfig {
        let Some(motors) = self.hand.motors else {
            return self.trial.q;
        };
        let mut m = self.trial.q;
        for (k, pair) in motors.iter().enumerate() {
            let mut a = [0.0f32; 2];
            for (v, j) in a.iter_mut().zip(pair) {
                if let Some(joint) = self.pw.impulse_joints.get(*j) {
                    let r1 = *self.pw.bodies[joint.body1()].rotation();
                    let r2 = *self.pw.bodies[joint.body2()].rotation();
                    let rel = (r1 * joint.data.local_frame1.rotation).inverse()
                        * (r2 * joint.data.local_frame2.rotation);
                    let s = if rel.w < 0.0 { -1.0 } else { 1.0 };
                    *v = -2.0 * (s * rel.x).clamp(-1.0, 1.0).asin();
                }
            }
            m.proximal[k] = a[0];
            m.distal[k] = a[1];
        }
        m
    }

    /// Keeps motor set-points within `motor_lead` of the measured joints, so a blocked link
    /// stalls its drive (`drive = motor`; identity otherwise).
    pub(super) fn lead_clamped(&self, mut q: HandConfig) -> HandConfig {
        if self.hand.motors.is_none() {
            return q;
        }
        let lead = self.cfg.hand.motor_lead;
        for k in 0..NUM_FINGERS {
            let (p, d) = (self.trial.qm.proximal[k], self.trial.qm.distal[k]);
            q.proximal[k] = q.proximal[k].clamp(p - lead, p + lead);
            q.distal[k] = q.distal[k].clamp(d - lead, d + lead);
        }
        q
    }

    /// One physics step moving the hand to (`q`, `hand_pose`) by the end of the step.
    pub(super) fn step_to(&mut self, q: HandConfig, hand_pose: Pose) {
        self.trial.q = q;
        self.trial.hand_pose = hand_pose;
        let (h, p) = self.link_world_poses(&q, &hand_pose);
        let hb = self.hand;
        let bodies = &mut self.pw.bodies;
        bodies[hb.palm.0].set_next_kinematic_position(h);
        for k in 0..2 {
            bodies[hb.knuckle[k]].set_next_kinematic_position(h * p.knuckle[k]);
        }
        if hb.motors.is_some() {
            self.set_motor_targets(&q);
        } else {
            for k in 0..NUM_FINGERS {
                bodies[hb.proximal[k].0].set_next_kinematic_position(h * p.proximal[k]);
                bodies[hb.distal[k].0].set_next_kinematic_position(h * p.distal[k]);
            }
        }
        self.pw.step();
        self.trial.steps += 1;
        self.trial.qm = self.measured_joints();
        self.trial.forces = self.measure_forces();
    }

    pub(super) fn collider_force(&self, c: ColliderHandle) -> f32 {
        let mut impulse = 0.0;
        for pair in self.pw.narrow_phase.contact_pairs_with(c) {
            for m in pair.solver_manifolds() {
                for pt in &m.points {
                    impulse += pt.data.impulse;
                }
            }
        }
        impulse / self.dt
    }

    pub(super) fn measure_forces(&self) -> LinkForces {
        let hb = &self.hand;
        LinkForces {
            palm: self.collider_force(hb.palm.1),
            proximal: [0, 1, 2].map(|k| self.collider_force(hb.proximal[k].1)),
            distal: [0, 1, 2].map(|k| self.collider_force(hb.distal[k].1)),
        }
    }

    /// Lowest world z of finger `k`'s links (box corners at the link ends) for `q`.
    pub(super) fn finger_lowest_z(&self, q: &HandConfig, k: usize) -> f32 {
        let spec = &self.cfg.hand;
        let (prox, dist) = finger_poses(spec, q, k);
        let t = spec.finger_thickness;
        let mut low = f32::INFINITY;
        for (pose, len) in [(prox, spec.a2), (dist, spec.a3)] {
            for (y, z) in [(0.0, 0.0), (0.0, len), (-t, len), (-t, 0.0)] {
                let w = self
                    .trial
                    .hand_pose
                    .transform_point(pose.transform_point(Vector::new(0.0, y, z)));
                low = low.min(w.z);
            }
        }
        low
    }

    pub(super) fn lowest_hand_z(&self, q: &HandConfig) -> f32 {
        (0..NUM_FINGERS)
            .map(|k| self.finger_lowest_z(q, k))
            .fold(self.trial.hand_pose.translation.z, f32::min)
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_world;
    use crate::world::HandConfig;

    #[test]
    fn open_fingers_hang_below_the_palm_and_closing_raises_them() {
        let w = test_world(1);
        let palm = w.hand_pose().translation.z;
        let open = w.lowest_hand_z(&HandConfig::default());
        assert!(
            open < palm - 0.1,
            "fingers point down: {open} vs palm {palm}"
        );
        let closed = HandConfig {
            proximal: [1.5; 3],
            ..HandConfig::default()
        };
        assert!(w.lowest_hand_z(&closed) > open);
    }

    #[test]
    fn a_parked_hand_feels_no_force_and_kinematic_targets_are_not_lead_clamped() {
        let w = test_world(1);
        let f = w.measure_forces();
        assert_eq!(f.palm, 0.0);
        assert!(f.proximal.iter().chain(&f.distal).all(|v| *v == 0.0));
        let q = HandConfig {
            proximal: [1.0, 0.5, 0.2],
            ..HandConfig::default()
        };
        assert_eq!(w.lead_clamped(q), q);
    }
}
