//! MOGT environments: the rapier pile and Barrett-like hand, sensors, grasp routines, and the
//! `Env` / `Space` / `VecEnv` API with the physics-backed and model-backed environments.
