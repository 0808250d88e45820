//! Barrett BH8-282 kinematics: joint configuration, limits, forward kinematics of the links in
//! the hand frame, and in-grasp surface points (no physics).
//!
//! Hand frame H: origin at the centre of the palm's contact face, x/y in the palm plane, +z out
//! of the palm towards the objects (the fingers point along +z at proximal angle 0). F1's spread
//! pivot is at (-pivot_offset, 0), F2's at (+pivot_offset, 0); at spread 0 their knuckles point
//! along +y and the fingers close towards -y, facing F3, whose proximal joint is fixed at
//! (0, -f3_offset) and closes towards +y. Spread s turns F1's knuckle by +s and F2's by -s about
//! +z, so at 90 deg F1 and F2 face each other and at 180 deg all three fingers close towards +y.

use rapier3d::math::{Pose, Rotation, Vector};
use serde::{Deserialize, Serialize};

use super::config::HandSpec;
use crate::grasp::PreGrasp;

/// Number of joints in a [`HandConfig`].
pub const NUM_JOINTS: usize = 7;
/// Number of fingers.
pub const NUM_FINGERS: usize = 3;

/// The 7 joint values of the hand, radians: spread, proximal F1..F3, distal F1..F3.
///
/// The one joint-vector type of the crate. `T` is the precision: the physics world runs in
/// `f32` (rapier's scalar, the default), the grasp routines plan in `f64`; [`Self::map`]
/// converts between them. Indexing (`q[SPREAD]`, `q[PROXIMAL + i]`, `q[DISTAL + i]`, see
/// [`crate::grasp`]) follows the encoder order of [`Self::to_array`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct HandConfig<T = f32> {
    /// Spread of F1/F2 about the palm normal, rad, in [0, spread_max]. Default 0.
    pub spread: T,
    /// Proximal joint of F1, F2, F3, rad, in [0, proximal_max]. Default 0.
    pub proximal: [T; 3],
    /// Distal joint of F1, F2, F3 (beyond the fixed offset), rad, in [0, distal_max]. Default 0.
    pub distal: [T; 3],
}

impl<T: Copy> HandConfig<T> {
    /// The joints as one array [spread, p1, p2, p3, d1, d2, d3] (the encoder order).
    pub fn to_array(&self) -> [T; NUM_JOINTS] {
        [
            self.spread,
            self.proximal[0],
            self.proximal[1],
            self.proximal[2],
            self.distal[0],
            self.distal[1],
            self.distal[2],
        ]
    }

    /// Inverse of [`Self::to_array`].
    pub fn from_array(a: [T; NUM_JOINTS]) -> Self {
        Self {
            spread: a[0],
            proximal: [a[1], a[2], a[3]],
            distal: [a[4], a[5], a[6]],
        }
    }

    /// Applies `f` to every joint (e.g. a precision or unit conversion).
    #[must_use]
    pub fn map<U: Copy>(&self, f: impl Fn(T) -> U) -> HandConfig<U> {
        HandConfig::from_array(self.to_array().map(f))
    }

    /// Combines two configurations joint by joint (e.g. an interpolation).
    #[must_use]
    pub fn zip_map<U: Copy, V: Copy>(
        &self,
        other: &HandConfig<U>,
        f: impl Fn(T, U) -> V,
    ) -> HandConfig<V> {
        let (a, b) = (self.to_array(), other.to_array());
        HandConfig::from_array(std::array::from_fn(|i| f(a[i], b[i])))
    }

    /// The joints in encoder order, by value.
    pub fn iter(&self) -> std::array::IntoIter<T, NUM_JOINTS> {
        self.to_array().into_iter()
    }
}

impl<T: Copy> IntoIterator for &HandConfig<T> {
    type Item = T;
    type IntoIter = std::array::IntoIter<T, NUM_JOINTS>;

    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

impl<T> std::ops::Index<usize> for HandConfig<T> {
    type Output = T;

    /// Joint `i` in encoder order; panics past 6 like an array (indices are the crate's constants).
    fn index(&self, i: usize) -> &T {
        let ([p1, p2, p3], [d1, d2, d3]) = (&self.proximal, &self.distal);
        [&self.spread, p1, p2, p3, d1, d2, d3][i]
    }
}

impl<T> std::ops::IndexMut<usize> for HandConfig<T> {
    fn index_mut(&mut self, i: usize) -> &mut T {
        match i {
            0 => &mut self.spread,
            1..=3 => &mut self.proximal[i - 1],
            _ => &mut self.distal[i - 4],
        }
    }
}

/// Joint limits in radians, derived from a [`HandSpec`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Spread upper limit, rad (lower is 0).
    pub spread_max: f32,
    /// Proximal upper limit, rad (lower is 0).
    pub proximal_max: f32,
    /// Distal upper limit, rad (lower is 0).
    pub distal_max: f32,
}

impl JointLimits {
    /// Limits of `spec`.
    pub fn of(spec: &HandSpec) -> Self {
        Self {
            spread_max: spec.spread_max_deg.to_radians(),
            proximal_max: spec.proximal_max_deg.to_radians(),
            distal_max: spec.distal_max_deg.to_radians(),
        }
    }
}

impl HandConfig {
    /// This configuration with every joint clamped into `limits` (NaN becomes 0).
    pub fn clamped(&self, limits: &JointLimits) -> Self {
        let c = |v: f32, hi: f32| if v.is_nan() { 0.0 } else { v.clamp(0.0, hi) };
        Self {
            spread: c(self.spread, limits.spread_max),
            proximal: self.proximal.map(|v| c(v, limits.proximal_max)),
            distal: self.distal.map(|v| c(v, limits.distal_max)),
        }
    }

    /// True when every joint is finite and within `limits`.
    pub fn within(&self, limits: &JointLimits) -> bool {
        self.clamped(limits) == *self && self.to_array().iter().all(|v| v.is_finite())
    }

    /// Coupled configuration of a pre-grasp: distal joints at 1/3 of their proximal (the world
    /// runs in f32, so the angles are rounded first and the coupling is taken in f32).
    pub fn from_pregrasp(pg: &PreGrasp) -> Self {
        let p = [pg.f12 as f32, pg.f12 as f32, pg.f3 as f32];
        Self {
            spread: pg.spread as f32,
            proximal: p,
            distal: p.map(|v| v / 3.0),
        }
    }

    /// The pre-grasp (id 0) this configuration starts from: its spread and the proximal
    /// angles of F1 (standing for F1 and F2) and F3; the inverse of [`Self::from_pregrasp`].
    #[must_use]
    pub fn pregrasp(&self) -> PreGrasp {
        PreGrasp {
            id: 0,
            spread: f64::from(self.spread),
            f12: f64::from(self.proximal[0]),
            f3: f64::from(self.proximal[2]),
        }
    }
}

/// Which link of the hand.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LinkId {
    /// The palm.
    Palm,
    /// The knuckle (spread) link of F1 (0) or F2 (1).
    Knuckle(usize),
    /// The proximal link of finger 0..3.
    Proximal(usize),
    /// The distal link of finger 0..3.
    Distal(usize),
}

/// Poses of every hand link in the hand frame H, from forward kinematics.
///
/// Each finger link's frame: origin at its joint, +z along the link, +y the inner face normal
/// (towards the grasp), +x the joint axis; the link's box spans x in +-width/2, y in
/// [-thickness, 0], z in [0, length], so its inner face is the plane y = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandPoses {
    /// Knuckle link frames of F1, F2 (origin at the spread pivot, +z along the knuckle... see
    /// [`knuckle_pose`]).
    pub knuckle: [Pose; 2],
    /// Proximal link frames of F1..F3.
    pub proximal: [Pose; 3],
    /// Distal link frames of F1..F3.
    pub distal: [Pose; 3],
}

/// In-plane geometry of finger `k` at `spread`: (proximal joint position, closing direction),
/// both in the palm plane of H (z = 0).
pub fn finger_base(spec: &HandSpec, k: usize, spread: f32) -> (Vector, Vector) {
    match k {
        0 | 1 => {
            let sign = if k == 0 { 1.0 } else { -1.0 };
            let pivot = Vector::new(-sign * spec.pivot_offset, 0.0, 0.0);
            // F1 turns its knuckle by +spread about +z, F2 by -spread.
            let (s, c) = (sign * spread).sin_cos();
            let knuckle_dir = Vector::new(-s, c, 0.0);
            (pivot + knuckle_dir * spec.a1, -knuckle_dir)
        }
        _ => (
            Vector::new(0.0, -spec.f3_offset, 0.0),
            Vector::new(0.0, 1.0, 0.0),
        ),
    }
}

/// Spread pivot of F1 (k = 0) or F2 (k = 1) in H.
pub fn spread_pivot(spec: &HandSpec, k: usize) -> Vector {
    let sign = if k == 0 { 1.0 } else { -1.0 };
    Vector::new(-sign * spec.pivot_offset, 0.0, 0.0)
}

/// Frame of a finger link whose axis makes angle `phi` with +z, tilting towards `close`.
fn link_frame(origin: Vector, close: Vector, phi: f32) -> Pose {
    let z_h = Vector::Z;
    // At phi = 0: x = close x z_h, y = close, z = z_h; then rotate by -phi about local x.
    let x0 = close.cross(z_h);
    let base = Rotation::from_mat3(&rapier3d::glamx::Mat3::from_cols(x0, close, z_h));
    let rot = base * Rotation::from_rotation_x(-phi);
    Pose::from_parts(origin, rot)
}

/// Frame of knuckle `k` (F1/F2): origin at the spread pivot, +z along the knuckle (outwards),
/// +y = palm normal; its box spans z in [0, a1].
pub fn knuckle_pose(spec: &HandSpec, k: usize, spread: f32) -> Pose {
    let (_, close) = finger_base(spec, k, spread);
    let pivot = spread_pivot(spec, k);
    let out = -close;
    let x = Vector::Z.cross(out);
    let rot = Rotation::from_mat3(&rapier3d::glamx::Mat3::from_cols(x, Vector::Z, out));
    Pose::from_parts(pivot, rot)
}

/// Proximal and distal link frames of finger `k` (0..3) for `q` (hand frame H).
pub fn finger_poses(spec: &HandSpec, q: &HandConfig, k: usize) -> (Pose, Pose) {
    let k = k.min(NUM_FINGERS - 1);
    let offset = spec.distal_offset_deg.to_radians();
    let (joint, close) = finger_base(spec, k, q.spread);
    let p = link_frame(joint, close, q.proximal[k]);
    let tip = joint + p.rotation * Vector::new(0.0, 0.0, spec.a2);
    (
        p,
        link_frame(tip, close, q.proximal[k] + q.distal[k] + offset),
    )
}

/// Forward kinematics of all links for `q` (hand frame H).
pub fn forward_kinematics(spec: &HandSpec, q: &HandConfig) -> HandPoses {
    let mut proximal = [Pose::IDENTITY; 3];
    let mut distal = [Pose::IDENTITY; 3];
    for k in 0..NUM_FINGERS {
        (proximal[k], distal[k]) = finger_poses(spec, q, k);
    }
    HandPoses {
        knuckle: [
            knuckle_pose(spec, 0, q.spread),
            knuckle_pose(spec, 1, q.spread),
        ],
        proximal,
        distal,
    }
}

/// Fingertip (end of the distal link's inner face, centre line) of finger `k` in H.
pub fn fingertip(spec: &HandSpec, poses: &HandPoses, k: usize) -> Vector {
    poses.distal[k].transform_point(Vector::new(0.0, 0.0, spec.a3))
}

/// Points on the grasping surfaces for the in-grasp volume (MCPG): a `n x n` grid on the palm
/// face and on the inner face of every proximal and distal link, in the hand frame H
/// (`n >= 2`; smaller values are raised to 2). Allocates the returned vector.
pub fn grasp_surface_points(spec: &HandSpec, q: &HandConfig, n: usize) -> Vec<[f32; 3]> {
    let n = n.max(2);
    let poses = forward_kinematics(spec, q);
    let mut out = Vec::with_capacity(n * n * 7);
    let t = |i: usize| i as f32 / (n - 1) as f32;
    let [px, py, _] = spec.palm_half;
    for i in 0..n {
        for j in 0..n {
            out.push([px * (2.0 * t(i) - 1.0), py * (2.0 * t(j) - 1.0), 0.0]);
        }
    }
    let w = spec.finger_width * 0.5;
    for k in 0..NUM_FINGERS {
        for (pose, len) in [(poses.proximal[k], spec.a2), (poses.distal[k], spec.a3)] {
            for i in 0..n {
                for j in 0..n {
                    let p =
                        pose.transform_point(Vector::new(w * (2.0 * t(i) - 1.0), 0.0, len * t(j)));
                    out.push([p.x, p.y, p.z]);
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vector, b: Vector) -> bool {
        (a - b).length() < 1e-5
    }

    #[test]
    fn open_hand_fingers_point_along_palm_normal() {
        let spec = HandSpec::default();
        let poses = forward_kinematics(&spec, &HandConfig::default());
        // F3 at proximal 0: joint (0,-0.05,0), distal joint 70 mm along +z.
        let j3 = poses.distal[2].translation;
        assert!(close(j3, Vector::new(0.0, -0.05, 0.07)), "{j3:?}");
        // F1 at spread 0: proximal joint at (-0.025, 0.05, 0).
        assert!(close(
            poses.proximal[0].translation,
            Vector::new(-0.025, 0.05, 0.0)
        ));
        // Inner normal of F1 points to -y (towards F3).
        let n = poses.proximal[0].rotation * Vector::Y;
        assert!(close(n, Vector::new(0.0, -1.0, 0.0)), "{n:?}");
    }

    #[test]
    fn proximal_90_lies_under_the_palm() {
        let spec = HandSpec {
            distal_offset_deg: 0.0,
            ..HandSpec::default()
        };
        let q = HandConfig {
            proximal: [0.0, 0.0, std::f32::consts::FRAC_PI_2],
            ..HandConfig::default()
        };
        let poses = forward_kinematics(&spec, &q);
        // F3 proximal at 90 deg: tip at (0, -0.05 + 0.07, 0); distal straight on to y = 0.07.
        assert!(close(
            poses.distal[2].translation,
            Vector::new(0.0, 0.02, 0.0)
        ));
        let tip = fingertip(&spec, &poses, 2);
        assert!(close(tip, Vector::new(0.0, 0.07, 0.0)), "{tip:?}");
        // Inner face normal faces the palm (-z).
        assert!(close(
            poses.proximal[2].rotation * Vector::Y,
            Vector::new(0.0, 0.0, -1.0)
        ));
    }

    #[test]
    fn spread_90_f1_f2_face_each_other() {
        let spec = HandSpec::default();
        let at = |spread: f32| {
            forward_kinematics(
                &spec,
                &HandConfig {
                    spread,
                    ..HandConfig::default()
                },
            )
        };
        let poses = at(std::f32::consts::FRAC_PI_2);
        let base = |f: usize| poses.proximal[f].translation;
        assert!(close(base(0), Vector::new(-0.075, 0.0, 0.0)));
        assert!(close(base(1), Vector::new(0.075, 0.0, 0.0)));
        assert!(close(poses.proximal[0].rotation * Vector::Y, Vector::X));
        assert!(close(poses.proximal[1].rotation * Vector::Y, -Vector::X));
        // Spread 180: F1 closes towards +y like F3.
        let poses = at(std::f32::consts::PI);
        let f1 = poses.proximal[0];
        assert!(close(f1.translation, Vector::new(-0.025, -0.05, 0.0)));
        assert!(close(f1.rotation * Vector::Y, Vector::Y));
    }

    #[test]
    fn distal_offset_and_coupling() {
        let spec = HandSpec {
            distal_offset_deg: 42.0,
            ..HandSpec::default()
        };
        let pg = PreGrasp::from_degrees(0.0, 60.0, 30.0);
        let q = HandConfig::from_pregrasp(&pg);
        assert!((q.distal[0] - 20f32.to_radians()).abs() < 1e-6);
        assert!((q.distal[2] - 10f32.to_radians()).abs() < 1e-6);
        let poses = forward_kinematics(&spec, &q);
        // Distal of F3 tilted by 30 + 10 + 42 = 82 deg from +z towards +y.
        let axis = poses.distal[2].rotation * Vector::Z;
        let phi = 82f32.to_radians();
        assert!(
            close(axis, Vector::new(0.0, phi.sin(), phi.cos())),
            "{axis:?}"
        );
    }

    #[test]
    fn limits_clamp() {
        let lim = JointLimits::of(&HandSpec::default());
        let q = HandConfig {
            spread: -1.0,
            proximal: [3.0, f32::NAN, 1.0],
            distal: [2.0, 0.1, -0.2],
        };
        let c = q.clamped(&lim);
        assert_eq!(c.spread, 0.0);
        assert!((c.proximal[0] - 140f32.to_radians()).abs() < 1e-6);
        assert_eq!(c.proximal[1], 0.0);
        assert!((c.distal[0] - 48f32.to_radians()).abs() < 1e-6);
        assert_eq!(c.distal[2], 0.0);
        assert!(c.within(&lim));
        assert!(!q.within(&lim));
    }

    #[test]
    fn surface_points_count_and_palm_plane() {
        let spec = HandSpec::default();
        let pts = grasp_surface_points(&spec, &HandConfig::default(), 3);
        assert_eq!(pts.len(), 9 * 7);
        assert!(pts[..9].iter().all(|p| p[2] == 0.0));
        assert!(pts[9..].iter().all(|p| p[2] >= -1e-6));
    }
}
