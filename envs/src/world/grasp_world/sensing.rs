//! Sensing: the tactile pads, strain gauges and joint encoders (with the Real domain's noise
//! and dead taxels), contact diagnostics and the state hash.

use rapier3d::prelude::*;

use super::super::config::Domain;
use super::super::hand::{LinkId, NUM_FINGERS};
use super::super::sensors::{NUM_TAXELS, TAXELS_PER_PAD, palm_cell_index};
use super::{GraspWorld, gauss};

impl GraspWorld {
    #[allow(clippy::needless_range_loop)] // k indexes three parallel per-finger arrays
    pub(super) fn update_sensors(&mut self) {
        let spec = &self.cfg.hand;
        let mut taxels = [0.0f32; NUM_TAXELS];
        let mut strain = [0.0f32; 3];
        let hb = self.hand;
        let inv_dt = 1.0 / self.dt;
        let [px, py, pt] = spec.palm_half;
        let (w, t) = (spec.finger_width * 0.5, spec.finger_thickness * 0.5);
        // Palm: collider frame centred in the box; the contact face is local z = +pt.
        for pair in self.pw.narrow_phase.contact_pairs_with(hb.palm.1) {
            let first = pair.collider1 == hb.palm.1;
            for m in pair.solver_manifolds() {
                for p in &m.points {
                    let lp = if first { p.local_p1 } else { p.local_p2 };
                    if lp.z < pt - 0.004 {
                        continue;
                    }
                    let r = (((lp.x + px) / (2.0 * px)) * 4.0).floor().clamp(0.0, 3.0) as usize;
                    let c = (((lp.y + py) / (2.0 * py)) * 7.0).floor().clamp(0.0, 6.0) as usize;
                    if let Some(i) = palm_cell_index(r, c) {
                        taxels[i] += p.data.impulse * inv_dt;
                    }
                }
            }
        }
        for k in 0..NUM_FINGERS {
            let (body, col) = hb.distal[k];
            let pose = *self.pw.bodies[body].position();
            let axis = pose.rotation * Vector::X;
            let base = TAXELS_PER_PAD * (k + 1);
            let len = spec.a3 * 0.5;
            let mut torque = 0.0;
            for pair in self.pw.narrow_phase.contact_pairs_with(col) {
                let first = pair.collider1 == col;
                let cpos = match self.pw.colliders.get(col) {
                    Some(c) => *c.position(),
                    None => continue,
                };
                for m in pair.solver_manifolds() {
                    let n = m.data.normal;
                    for p in &m.points {
                        let lp = if first { p.local_p1 } else { p.local_p2 };
                        let fmag = p.data.impulse * inv_dt;
                        // Force on this link: the normal points from collider1 to collider2.
                        let f = if first { -n * fmag } else { n * fmag };
                        let wp = cpos.transform_point(lp);
                        torque += (wp - pose.translation).cross(f).dot(axis);
                        if lp.y < t - 0.004 {
                            continue;
                        }
                        let r = (((lp.x + w) / (2.0 * w)) * 3.0).floor().clamp(0.0, 2.0) as usize;
                        let c =
                            (((lp.z + len) / (2.0 * len)) * 8.0).floor().clamp(0.0, 7.0) as usize;
                        taxels[base + r * 8 + c] += fmag;
                    }
                }
            }
            strain[k] = torque;
        }
        let maxf = spec.taxel_max_force;
        let maxt = spec.strain_max_torque;
        let real = self.cfg.domain == Domain::Real;
        let (taxel_noise, encoder_noise) = (self.cfg.real.taxel_noise, self.cfg.real.encoder_noise);
        for (i, v) in taxels.iter_mut().enumerate() {
            if real {
                *v += taxel_noise * gauss(&mut self.trial.rng);
                if self.dead[i] {
                    *v = 0.0;
                }
            }
            *v = v.clamp(0.0, maxf);
        }
        for s in strain.iter_mut() {
            *s = s.clamp(-maxt, maxt);
        }
        let mut joints = self.trial.qm.to_array();
        if real {
            for j in joints.iter_mut() {
                *j += encoder_noise * gauss(&mut self.trial.rng);
            }
        }
        self.trial.sensors.taxels = taxels;
        self.trial.sensors.strain = strain;
        self.trial.sensors.joints = joints;
        self.trial.sensors.pregrasp = self.trial.pregrasp.to_array();
    }

    /// Every active contact on the palm and finger links: (link, object index, normal force N,
    /// world point, penetration depth m). Allocates (diagnostics, not for hot loops).
    pub fn hand_contacts(&self) -> Vec<(LinkId, usize, f32, [f32; 3], f32)> {
        let hb = &self.hand;
        let mut links = vec![(LinkId::Palm, hb.palm.1)];
        for k in 0..NUM_FINGERS {
            links.push((LinkId::Proximal(k), hb.proximal[k].1));
            links.push((LinkId::Distal(k), hb.distal[k].1));
        }
        let mut out = Vec::new();
        for (id, col) in links {
            for pair in self.pw.narrow_phase.contact_pairs_with(col) {
                let first = pair.collider1 == col;
                let other = if first {
                    pair.collider2
                } else {
                    pair.collider1
                };
                let obj = self
                    .pw
                    .colliders
                    .get(other)
                    .map_or(usize::MAX, |c| (c.user_data >> 8) as usize);
                let Some(cpos) = self.pw.colliders.get(col).map(|c| *c.position()) else {
                    continue;
                };
                for m in pair.solver_manifolds() {
                    for p in &m.points {
                        let lp = if first { p.local_p1 } else { p.local_p2 };
                        let wp = cpos.transform_point(lp);
                        out.push((
                            id,
                            obj,
                            p.data.impulse / self.dt,
                            [wp.x, wp.y, wp.z],
                            -p.dist,
                        ));
                    }
                }
            }
        }
        out
    }

    /// A cheap hash of every object's pose bits (for determinism checks).
    pub fn state_hash(&self) -> u64 {
        let mut h = 0xcbf2_9ce4_8422_2325u64;
        let mut mix = |v: f32| {
            h ^= v.to_bits() as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
        };
        for (b, _) in &self.objects {
            let p = self.pw.bodies[*b].position();
            for v in [
                p.translation.x,
                p.translation.y,
                p.translation.z,
                p.rotation.x,
                p.rotation.y,
                p.rotation.z,
                p.rotation.w,
            ] {
                mix(v);
            }
        }
        for v in self
            .trial
            .q
            .to_array()
            .into_iter()
            .chain(self.trial.qm.to_array())
        {
            mix(v);
        }
        h
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_world;
    use crate::grasp::PreGrasp;

    #[test]
    fn a_parked_sim_hand_senses_nothing_but_its_joints() {
        let w = test_world(2);
        let s = w.sensors();
        assert_eq!(s.peak_taxel(), 0.0);
        assert!(s.strain.iter().all(|v| *v == 0.0));
        assert_eq!(s.joints, w.hand_config().to_array());
        assert!(w.hand_contacts().is_empty());
    }

    #[test]
    fn pressing_the_pile_is_felt_and_hashed() {
        let mut w = test_world(6);
        let h0 = w.state_hash();
        let r = w
            .approach(&PreGrasp::from_degrees(0.0, 40.0, 40.0), None)
            .unwrap();
        w.close_to_stop(30).unwrap();
        assert_ne!(w.state_hash(), h0);
        let contacts = w.hand_contacts();
        if r.pressed {
            assert!(!contacts.is_empty());
        }
        assert!(contacts.iter().all(|c| c.2.is_finite() && c.2 >= 0.0));
    }
}
