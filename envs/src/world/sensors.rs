//! Tactile, strain and joint sensing, and the paper's 113-D feature vector.
//!
//! Layout (fixed; estimators depend on it):
//! - 96 taxels = palm 24, then F1, F2, F3 distal pads 24 each. Each taxel is the summed normal
//!   contact force on its patch, N, clamped to [0, `HandSpec::taxel_max_force`].
//! - Palm taxels: a 4 x 7 grid over the palm face (row r along hand x, column c along hand y,
//!   both from the negative edge); the 4 corner cells are padding, so 24 real taxels, stored
//!   row-major skipping the corners. [`SensorFrame::palm_grid`] gives the 4 x 7 matrix with
//!   zeros in the corners.
//! - Finger taxels: a 3 x 8 grid over the distal link's inner face (row across the width from
//!   the link's -x edge, column along the link from the distal joint to the tip), row-major.
//! - 3 strain gauges: torque about each distal joint axis from the contact forces on that
//!   distal link, N*m, clamped to +-`HandSpec::strain_max_torque` (positive = pushed open).
//! - 7 encoders: [spread, proximal F1..F3, distal F1..F3], rad.
//!
//! `features()` = [pre-grasp 7 | current joints 7 | taxels 96 | strain 3] = 113 values, where
//! the pre-grasp block is the coupled [`super::HandConfig::from_pregrasp`] of the trial.

/// Number of taxels.
pub const NUM_TAXELS: usize = 96;
/// Taxels per pad (palm or one finger).
pub const TAXELS_PER_PAD: usize = 24;
/// Palm grid shape (rows, columns), including the 4 padded corners.
pub const PALM_GRID: (usize, usize) = (4, 7);
/// Finger pad grid shape (rows, columns).
pub const FINGER_GRID: (usize, usize) = (3, 8);
/// Length of [`SensorFrame::features`].
pub const FEATURE_LEN: usize = 113;
/// Offsets of the blocks in the feature vector: pre-grasp, current, taxels, strain.
pub const FEATURE_BLOCKS: [(&str, usize, usize); 4] = [
    ("pregrasp", 0, 7),
    ("joints", 7, 7),
    ("taxels", 14, 96),
    ("strain", 110, 3),
];

/// True for the 4 padded (absent) corner cells of the palm grid.
pub fn palm_cell_is_padding(row: usize, col: usize) -> bool {
    (row == 0 || row == PALM_GRID.0 - 1) && (col == 0 || col == PALM_GRID.1 - 1)
}

/// Index (0..24) of palm cell (row, col) in the taxel vector, `None` for padding.
pub fn palm_cell_index(row: usize, col: usize) -> Option<usize> {
    if row >= PALM_GRID.0 || col >= PALM_GRID.1 || palm_cell_is_padding(row, col) {
        return None;
    }
    let mut idx = 0;
    for r in 0..PALM_GRID.0 {
        for c in 0..PALM_GRID.1 {
            if r == row && c == col {
                return Some(idx);
            }
            if !palm_cell_is_padding(r, c) {
                idx += 1;
            }
        }
    }
    None
}

/// One sensor read-out of the hand (fixed size, no heap).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorFrame {
    /// The trial's pre-grasp as a coupled 7-joint configuration, rad.
    pub pregrasp: [f32; 7],
    /// Joint encoders [spread, proximal F1..F3, distal F1..F3], rad.
    pub joints: [f32; 7],
    /// Taxel forces, N: palm 0..24, F1 24..48, F2 48..72, F3 72..96.
    pub taxels: [f32; NUM_TAXELS],
    /// Distal-joint torques F1..F3, N*m.
    pub strain: [f32; 3],
}

impl Default for SensorFrame {
    fn default() -> Self {
        Self {
            pregrasp: [0.0; 7],
            joints: [0.0; 7],
            taxels: [0.0; NUM_TAXELS],
            strain: [0.0; 3],
        }
    }
}

impl SensorFrame {
    /// The paper's 113-D input vector [pre-grasp 7 | joints 7 | taxels 96 | strain 3].
    pub fn features(&self) -> [f32; FEATURE_LEN] {
        let mut f = [0.0; FEATURE_LEN];
        self.write_features(&mut f);
        f
    }

    /// Writes [`Self::features`] into `out` (no allocation).
    pub fn write_features(&self, out: &mut [f32; FEATURE_LEN]) {
        out[0..7].copy_from_slice(&self.pregrasp);
        out[7..14].copy_from_slice(&self.joints);
        out[14..110].copy_from_slice(&self.taxels);
        out[110..113].copy_from_slice(&self.strain);
    }

    /// The palm taxels as the paper's 4 x 7 matrix (corners are padding, 0).
    pub fn palm_grid(&self) -> [[f32; 7]; 4] {
        let mut g = [[0.0; 7]; 4];
        for (r, row) in g.iter_mut().enumerate() {
            for (c, cell) in row.iter_mut().enumerate() {
                if let Some(i) = palm_cell_index(r, c) {
                    *cell = self.taxels[i];
                }
            }
        }
        g
    }

    /// Finger `k`'s (0..3) distal pad as the paper's 3 x 8 matrix; `None` for k >= 3.
    pub fn finger_grid(&self, k: usize) -> Option<[[f32; 8]; 3]> {
        if k >= 3 {
            return None;
        }
        let base = TAXELS_PER_PAD * (k + 1);
        let mut g = [[0.0; 8]; 3];
        for (r, row) in g.iter_mut().enumerate() {
            for (c, cell) in row.iter_mut().enumerate() {
                *cell = self.taxels[base + r * 8 + c];
            }
        }
        Some(g)
    }

    /// Largest taxel force, N.
    pub fn peak_taxel(&self) -> f32 {
        self.taxels.iter().copied().fold(0.0, f32::max)
    }

    /// Sum of all taxel forces, N.
    pub fn total_taxel(&self) -> f32 {
        self.taxels.iter().sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn palm_index_skips_corners() {
        assert_eq!(palm_cell_index(0, 0), None);
        assert_eq!(palm_cell_index(0, 6), None);
        assert_eq!(palm_cell_index(3, 0), None);
        assert_eq!(palm_cell_index(3, 6), None);
        assert_eq!(palm_cell_index(0, 1), Some(0));
        assert_eq!(palm_cell_index(1, 0), Some(5));
        assert_eq!(palm_cell_index(3, 5), Some(23));
        assert_eq!(palm_cell_index(4, 0), None);
    }

    #[test]
    fn features_order() {
        let mut s = SensorFrame::default();
        s.pregrasp[0] = 1.0;
        s.joints[6] = 2.0;
        s.taxels[0] = 3.0;
        s.taxels[95] = 4.0;
        s.strain[2] = 5.0;
        let f = s.features();
        assert_eq!(f.len(), FEATURE_LEN);
        assert_eq!(f[0], 1.0);
        assert_eq!(f[13], 2.0);
        assert_eq!(f[14], 3.0);
        assert_eq!(f[109], 4.0);
        assert_eq!(f[112], 5.0);
        let g = s.palm_grid();
        assert_eq!(g[0][1], 3.0);
        assert_eq!(g[0][0], 0.0);
        assert_eq!(s.finger_grid(2).expect("f3")[2][7], 4.0);
        assert!(s.finger_grid(3).is_none());
    }
}
