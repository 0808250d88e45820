//! MDP-MOGT: the multi-object grasp-and-transfer Markov decision process (paper section III),
//! general sparse tabular MDPs, solvers, exact policy statistics and baseline policies.

pub mod seed;
