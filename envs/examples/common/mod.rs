//! Environment-variable overrides shared by the physics experiment examples.

use mogt_envs::world::{HandDrive, SceneConfig};

/// `DRIVE=motor` and the motor parameters `M_MASS`, `M_STIFF`, `M_DAMP`, `M_TORQUE`, `M_LEAD`.
pub fn apply_drive_overrides(cfg: &mut SceneConfig) -> anyhow::Result<()> {
    if std::env::var("DRIVE").as_deref() == Ok("motor") {
        cfg.hand.drive = HandDrive::Motor;
    }
    for (name, field) in [
        ("M_MASS", &mut cfg.hand.link_mass),
        ("M_STIFF", &mut cfg.hand.motor_stiffness),
        ("M_DAMP", &mut cfg.hand.motor_damping),
        ("M_TORQUE", &mut cfg.hand.motor_max_torque),
        ("M_LEAD", &mut cfg.hand.motor_lead),
    ] {
        if let Ok(v) = std::env::var(name) {
            *field = v.parse()?;
        }
    }
    Ok(())
}
