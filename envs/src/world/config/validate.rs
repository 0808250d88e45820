//! Validation of a [`SceneConfig`]: every field range-checked, the error naming the first bad
//! field by its dotted path.

use super::SceneConfig;
use crate::error::{Error, Result};

fn positive(field: &str, v: f32) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::config(
            field,
            format!("must be > 0 and finite, got {v}"),
        ))
    }
}

fn non_negative(field: &str, v: f32) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(Error::config(
            field,
            format!("must be >= 0 and finite, got {v}"),
        ))
    }
}

impl SceneConfig {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        let p = &self.physics;
        positive("physics.rate_hz", p.rate_hz)?;
        positive("physics.length_unit", p.length_unit)?;
        non_negative("physics.gravity", p.gravity)?;
        if p.solver_iterations == 0 {
            return Err(Error::config("physics.solver_iterations", "must be >= 1"));
        }
        if p.steps_per_tick == 0 {
            return Err(Error::config("physics.steps_per_tick", "must be >= 1"));
        }
        let b = &self.bins;
        for (i, v) in b.inner.iter().enumerate() {
            positive(&format!("bins.inner[{i}]"), *v)?;
        }
        positive("bins.wall", b.wall)?;
        non_negative("bins.friction", b.friction)?;
        let min_gap = b.inner[0] + 2.0 * b.wall;
        if b.destination_offset[0]
            .abs()
            .max(b.destination_offset[1].abs())
            < min_gap
        {
            return Err(Error::config(
                "bins.destination_offset",
                format!("bins overlap: offset must be at least {min_gap} m along x or y"),
            ));
        }
        let o = &self.pile;
        if o.count == 0 || o.count > 400 {
            return Err(Error::config("pile.count", "must be in 1..=400"));
        }
        if o.shapes.is_empty() {
            return Err(Error::config("pile.shapes", "must name at least one shape"));
        }
        positive("pile.size", o.size)?;
        positive("pile.cylinder_half_height", o.cylinder_half_height)?;
        positive("pile.mass", o.mass)?;
        non_negative("pile.friction", o.friction)?;
        non_negative("pile.restitution", o.restitution)?;
        non_negative("pile.angular_damping", o.angular_damping)?;
        non_negative("pile.linear_damping", o.linear_damping)?;
        if o.cache_size == 0 {
            return Err(Error::config("pile.cache_size", "must be >= 1"));
        }
        if o.size * 4.0 > b.inner[0].min(b.inner[1]) {
            return Err(Error::config("pile.size", "objects too large for the bin"));
        }
        let h = &self.hand;
        for (i, v) in h.palm_half.iter().enumerate() {
            positive(&format!("hand.palm_half[{i}]"), *v)?;
        }
        for (name, v) in [
            ("hand.a1", h.a1),
            ("hand.a2", h.a2),
            ("hand.a3", h.a3),
            ("hand.finger_width", h.finger_width),
            ("hand.finger_thickness", h.finger_thickness),
            ("hand.proximal_max_deg", h.proximal_max_deg),
            ("hand.distal_max_deg", h.distal_max_deg),
            ("hand.spread_max_deg", h.spread_max_deg),
            ("hand.proximal_speed", h.proximal_speed),
            ("hand.distal_speed", h.distal_speed),
            ("hand.spread_speed", h.spread_speed),
            ("hand.breakaway_force", h.breakaway_force),
            ("hand.distal_stop_force", h.distal_stop_force),
            ("hand.taxel_max_force", h.taxel_max_force),
            ("hand.strain_max_torque", h.strain_max_torque),
            ("hand.link_mass", h.link_mass),
            ("hand.motor_stiffness", h.motor_stiffness),
            ("hand.motor_max_torque", h.motor_max_torque),
            ("hand.motor_lead", h.motor_lead),
        ] {
            positive(name, v)?;
        }
        non_negative("hand.pivot_offset", h.pivot_offset)?;
        non_negative("hand.f3_offset", h.f3_offset)?;
        non_negative("hand.friction", h.friction)?;
        non_negative("hand.motor_damping", h.motor_damping)?;
        if !h.distal_offset_deg.is_finite() {
            return Err(Error::config("hand.distal_offset_deg", "must be finite"));
        }
        if h.proximal_max_deg > 180.0 || h.distal_max_deg > 180.0 || h.spread_max_deg > 360.0 {
            return Err(Error::config("hand", "joint limits out of range"));
        }
        let m = &self.motion;
        positive("motion.descend_speed", m.descend_speed)?;
        positive("motion.press_force", m.press_force)?;
        non_negative("motion.min_palm_height", m.min_palm_height)?;
        non_negative("motion.floor_clearance", m.floor_clearance)?;
        positive("motion.lift_height", m.lift_height)?;
        positive("motion.lift_speed", m.lift_speed)?;
        non_negative("motion.hold_time", m.hold_time)?;
        non_negative("motion.release_time", m.release_time)?;
        non_negative("motion.target_jitter", m.target_jitter)?;
        non_negative("motion.aim_radius", m.aim_radius)?;
        non_negative("motion.wall_margin", m.wall_margin)?;
        non_negative("motion.yaw_jitter_deg", m.yaw_jitter_deg)?;
        let fp = &m.footprint;
        non_negative("motion.footprint.centre_radius", fp.centre_radius)?;
        for (name, r) in [
            ("motion.footprint.row_x", fp.row_x),
            ("motion.footprint.row_y", fp.row_y),
        ] {
            if !(r[0].is_finite() && r[1].is_finite() && r[0] <= r[1]) {
                return Err(Error::config(name, "must be finite with min <= max"));
            }
        }
        non_negative("motion.footprint.placement_error", fp.placement_error)?;
        if fp.yaw_steps == 0 || fp.yaw_steps > 3600 {
            return Err(Error::config(
                "motion.footprint.yaw_steps",
                "must be in 1..=3600",
            ));
        }
        positive("motion.held_speed", m.held_speed)?;
        positive("motion.depth_cell", m.depth_cell)?;
        non_negative("motion.retry.exclusion_radius", m.retry.exclusion_radius)?;
        non_negative("motion.retry.shake_speed", m.retry.shake_speed)?;
        if m.retry.memory > crate::world::grasp_world::MAX_RETRY_MEMORY {
            return Err(Error::config("motion.retry.memory", "must be <= 8"));
        }
        if m.stall_ticks == 0 {
            return Err(Error::config("motion.stall_ticks", "must be >= 1"));
        }
        let r = &self.real;
        for (name, v) in [
            ("real.friction_jitter", r.friction_jitter),
            ("real.mass_jitter", r.mass_jitter),
            ("real.taxel_noise", r.taxel_noise),
            ("real.encoder_noise", r.encoder_noise),
            ("real.actuation_noise", r.actuation_noise),
            ("real.approach_noise", r.approach_noise),
            ("real.depth_noise", r.depth_noise),
        ] {
            non_negative(name, v)?;
        }
        if r.friction_jitter >= 1.0 || r.mass_jitter >= 1.0 {
            return Err(Error::config("real", "friction/mass jitter must be < 1"));
        }
        if !(0.0..=1.0).contains(&r.dead_taxel_prob) {
            return Err(Error::config("real.dead_taxel_prob", "must be in [0, 1]"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_config_is_valid_and_round_trips() {
        let c = SceneConfig::default();
        c.validate().expect("default valid");
        let s = serde_json::to_string(&c).expect("ser");
        let back: SceneConfig = serde_json::from_str(&s).expect("de");
        assert_eq!(c, back);
    }

    #[test]
    fn bad_field_is_named() {
        let mut c = SceneConfig::default();
        c.pile.count = 0;
        let e = c.validate().expect_err("must fail").to_string();
        assert!(e.contains("pile.count"), "{e}");
        let bad = serde_json::from_str::<SceneConfig>(r#"{"pile":{"cont":3}}"#);
        assert!(bad.is_err());
        let mut c = SceneConfig::default();
        c.physics.solver_iterations = 0;
        let e = c.validate().expect_err("must fail").to_string();
        assert!(e.contains("physics.solver_iterations"), "{e}");
    }

    #[test]
    fn solver_iterations_reach_rapier_and_change_the_trajectory() {
        let mut two = SceneConfig::default();
        two.pile.count = 8;
        let mut four = two.clone();
        two.physics.solver_iterations = 2;
        four.physics.solver_iterations = 4;
        let settle = |c: SceneConfig| {
            let mut w = crate::world::GraspWorld::new(c, 5).expect("world");
            w.reset(0).expect("reset");
            w.state_hash()
        };
        assert_ne!(settle(two), settle(four));
    }
}
