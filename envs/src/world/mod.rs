//! The physics world: two bins, a seeded settled pile, a kinematic Barrett BH8-282 hand with
//! TorqueSwitch breakaway, tactile/strain/joint sensing, Sim and perturbed Real domains, and a
//! software ray-cast renderer. See `docs/physics.md` for the API contract and measured figures.

pub mod config;
pub mod grasp_world;
pub mod hand;
pub mod render;
pub mod scene;
pub mod sensors;

pub use config::{
    AimMode, BinSpec, Domain, FootprintSpec, HandDrive, HandSpec, MotionSpec, PhysicsParams,
    PileSpec, RealPerturbation, SceneConfig, ShapeKind,
};
pub use grasp_world::{
    ApproachReport, CloseReport, FootprintAim, GraspWorld, LiftReport, ObjectCounts, Phase,
    ReleaseReport, TickReport, WorldFork,
};
pub use hand::{
    HandConfig, HandPoses, JointLimits, LinkId, NUM_FINGERS, NUM_JOINTS, finger_poses,
    forward_kinematics, grasp_surface_points,
};
pub use sensors::{FEATURE_LEN, FINGER_GRID, NUM_TAXELS, PALM_GRID, SensorFrame};
