//! Static scene (ground, two bins), object bodies, hand bodies, and the seeded pile drop.

use rand::Rng as _;
use rapier3d::prelude::*;

use super::config::{BinSpec, HandDrive, HandSpec, PileSpec, ShapeKind};
use super::hand::{HandConfig, NUM_FINGERS, forward_kinematics};
use mogt_mdp::seed::Rng;

/// What a collider is, stored in its `user_data` (the renderer colours by it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Part {
    /// The ground outside the bins.
    Ground = 1,
    /// A wall or the floor of the source bin.
    SourceBin = 2,
    /// A wall or the floor of the destination bin.
    DestinationBin = 3,
    /// A pile object.
    Object = 4,
    /// The palm.
    Palm = 5,
    /// A finger link (proximal or distal).
    Finger = 6,
    /// A knuckle (spread) link.
    Knuckle = 7,
}

impl Part {
    /// The part stored in a collider's user data.
    pub fn of(user_data: u128) -> Option<Self> {
        Some(match user_data & 0xff {
            1 => Self::Ground,
            2 => Self::SourceBin,
            3 => Self::DestinationBin,
            4 => Self::Object,
            5 => Self::Palm,
            6 => Self::Finger,
            7 => Self::Knuckle,
            _ => return None,
        })
    }
}

/// Collision groups: hand links touch only objects (kinematic-vs-fixed pairs would do nothing).
pub const HAND_GROUP: Group = Group::GROUP_1;
/// Objects touch everything.
pub const OBJECT_GROUP: Group = Group::GROUP_2;
/// Ground and bins touch only objects.
pub const STATIC_GROUP: Group = Group::GROUP_3;

fn groups(member: Group) -> InteractionGroups {
    let filter = if member == OBJECT_GROUP {
        HAND_GROUP | OBJECT_GROUP | STATIC_GROUP
    } else {
        OBJECT_GROUP
    };
    InteractionGroups::new(member, filter, InteractionTestMode::And)
}

/// An axis-aligned bin footprint: centre and inner half extents; floor top at z = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BinBox {
    /// Centre [x, y], m.
    pub centre: [f32; 2],
    /// Inner half extents [x, y], m.
    pub half: [f32; 2],
    /// Rim height, m.
    pub height: f32,
}

impl BinBox {
    /// True when (x, y) lies over the bin's inner floor (with tolerance `tol`).
    pub fn contains_xy(&self, x: f32, y: f32, tol: f32) -> bool {
        (x - self.centre[0]).abs() <= self.half[0] + tol
            && (y - self.centre[1]).abs() <= self.half[1] + tol
    }
}

/// Inserts the ground and both bins; returns (source, destination) footprints.
pub fn build_static(world: &mut PhysicsWorld, bins: &BinSpec) -> (BinBox, BinBox) {
    let w = bins.wall;
    let ground = world.insert_body(RigidBodyBuilder::fixed());
    world.insert_collider(
        ColliderBuilder::cuboid(2.0, 2.0, 0.05)
            .translation(Vector::new(0.0, 0.0, -w - 0.05))
            .friction(bins.friction)
            .collision_groups(groups(STATIC_GROUP))
            .user_data(Part::Ground as u128),
        Some(ground),
    );
    let hx = bins.inner[0] * 0.5;
    let hy = bins.inner[1] * 0.5;
    let h = bins.inner[2];
    let src = BinBox {
        centre: [0.0, 0.0],
        half: [hx, hy],
        height: h,
    };
    let dst = BinBox {
        centre: bins.destination_offset,
        ..src
    };
    for (b, part) in [(src, Part::SourceBin), (dst, Part::DestinationBin)] {
        let body = world.insert_body(RigidBodyBuilder::fixed().translation(Vector::new(
            b.centre[0],
            b.centre[1],
            0.0,
        )));
        let pieces = [
            // floor slab under z = 0
            (
                Vector::new(hx + w, hy + w, w * 0.5),
                Vector::new(0.0, 0.0, -w * 0.5),
            ),
            (
                Vector::new(w * 0.5, hy + w, h * 0.5),
                Vector::new(hx + w * 0.5, 0.0, h * 0.5),
            ),
            (
                Vector::new(w * 0.5, hy + w, h * 0.5),
                Vector::new(-hx - w * 0.5, 0.0, h * 0.5),
            ),
            (
                Vector::new(hx, w * 0.5, h * 0.5),
                Vector::new(0.0, hy + w * 0.5, h * 0.5),
            ),
            (
                Vector::new(hx, w * 0.5, h * 0.5),
                Vector::new(0.0, -hy - w * 0.5, h * 0.5),
            ),
        ];
        for (half, at) in pieces {
            world.insert_collider(
                ColliderBuilder::cuboid(half.x, half.y, half.z)
                    .translation(at)
                    .friction(bins.friction)
                    .collision_groups(groups(STATIC_GROUP))
                    .user_data(part as u128),
                Some(body),
            );
        }
    }
    (src, dst)
}

/// Bounding radius of object `i`.
pub fn bounding_radius(pile: &PileSpec, kind: ShapeKind) -> f32 {
    match kind {
        ShapeKind::Sphere => pile.size,
        ShapeKind::Cube => pile.size * 3f32.sqrt(),
        ShapeKind::Cylinder => pile.size.hypot(pile.cylinder_half_height),
    }
}

/// Shape of object `i`.
pub fn shape_of(pile: &PileSpec, i: usize) -> ShapeKind {
    pile.shapes[i % pile.shapes.len()]
}

/// Inserts the N object bodies (parked in a grid high above the source bin).
pub fn build_objects(
    world: &mut PhysicsWorld,
    pile: &PileSpec,
) -> Vec<(RigidBodyHandle, ColliderHandle)> {
    let mut out = Vec::with_capacity(pile.count);
    for i in 0..pile.count {
        let kind = shape_of(pile, i);
        let park = Vector::new((i % 10) as f32 * 0.1 - 0.45, (i / 10) as f32 * 0.1, 5.0);
        let body = world.insert_body(
            RigidBodyBuilder::dynamic()
                .translation(park)
                .angular_damping(pile.angular_damping)
                .linear_damping(pile.linear_damping),
        );
        let col = match kind {
            ShapeKind::Sphere => ColliderBuilder::ball(pile.size),
            ShapeKind::Cube => ColliderBuilder::cuboid(pile.size, pile.size, pile.size),
            // rapier cylinders are along local y; rotate to stand upright along z.
            ShapeKind::Cylinder => ColliderBuilder::cylinder(pile.cylinder_half_height, pile.size)
                .rotation(Vector::new(std::f32::consts::FRAC_PI_2, 0.0, 0.0)),
        };
        let c = world.insert_collider(
            col.mass(pile.mass)
                .friction(pile.friction)
                .restitution(pile.restitution)
                .collision_groups(groups(OBJECT_GROUP))
                .user_data(Part::Object as u128 | ((i as u128) << 8)),
            Some(body),
        );
        out.push((body, c));
    }
    out
}

/// Handles of the hand's kinematic bodies and their colliders.
#[derive(Debug, Clone, Copy)]
pub struct HandBodies {
    /// Palm body and collider.
    pub palm: (RigidBodyHandle, ColliderHandle),
    /// Knuckle bodies of F1, F2.
    pub knuckle: [RigidBodyHandle; 2],
    /// Proximal link bodies and colliders of F1..F3.
    pub proximal: [(RigidBodyHandle, ColliderHandle); NUM_FINGERS],
    /// Distal link bodies and colliders of F1..F3.
    pub distal: [(RigidBodyHandle, ColliderHandle); NUM_FINGERS],
    /// With `drive = motor`: the [proximal, distal] revolute joint of each finger. Each joint's
    /// angle about its local x is minus the [`HandConfig`] joint value.
    pub motors: Option<[[ImpulseJointHandle; 2]; NUM_FINGERS]>,
}

/// Inserts the hand's kinematic links (parked far above the scene).
pub fn build_hand(world: &mut PhysicsWorld, spec: &HandSpec) -> HandBodies {
    let park = Vector::new(0.0, 0.0, 3.0);
    let kin = |w: &mut PhysicsWorld, shape: ColliderBuilder, part: Part| {
        let b = w.insert_body(RigidBodyBuilder::kinematic_position_based().translation(park));
        let c = w.insert_collider(
            shape
                .friction(spec.friction)
                .restitution(0.0)
                .collision_groups(groups(HAND_GROUP))
                .user_data(part as u128),
            Some(b),
        );
        (b, c)
    };
    let [px, py, pt] = spec.palm_half;
    let palm = kin(
        world,
        ColliderBuilder::cuboid(px, py, pt).translation(Vector::new(0.0, 0.0, -pt)),
        Part::Palm,
    );
    let t = spec.finger_thickness;
    let w = spec.finger_width * 0.5;
    let knuckle_shape = || {
        ColliderBuilder::cuboid(w, t * 0.5, spec.a1 * 0.5).translation(Vector::new(
            0.0,
            -t * 0.5,
            spec.a1 * 0.5,
        ))
    };
    let k0 = kin(world, knuckle_shape(), Part::Knuckle).0;
    let k1 = kin(world, knuckle_shape(), Part::Knuckle).0;
    let link = |len: f32| {
        ColliderBuilder::cuboid(w, t * 0.5, len * 0.5).translation(Vector::new(
            0.0,
            -t * 0.5,
            len * 0.5,
        ))
    };
    let motor = spec.drive == HandDrive::Motor;
    let finger = |w: &mut PhysicsWorld, len: f32| {
        if !motor {
            return kin(w, link(len), Part::Finger);
        }
        let b = w.insert_body(RigidBodyBuilder::dynamic().translation(park));
        let c = w.insert_collider(
            link(len)
                .mass(spec.link_mass)
                .friction(spec.friction)
                .restitution(0.0)
                .collision_groups(groups(HAND_GROUP))
                .user_data(Part::Finger as u128),
            Some(b),
        );
        (b, c)
    };
    let proximal = [0, 1, 2].map(|_| finger(world, spec.a2));
    let distal = [0, 1, 2].map(|_| finger(world, spec.a3));
    let motors = motor.then(|| {
        // Joint frames from the open hand's forward kinematics: the child link's joint frame
        // in its parent's frame is the same at every spread and joint value.
        let p = forward_kinematics(spec, &HandConfig::default());
        let lim = [
            spec.proximal_max_deg.to_radians(),
            spec.distal_max_deg.to_radians(),
        ];
        std::array::from_fn(|k| {
            let (parent, parent_pose) = match k {
                0 | 1 => (if k == 0 { k0 } else { k1 }, p.knuckle[k]),
                _ => (palm.0, Pose::IDENTITY),
            };
            let pairs = [
                (parent, parent_pose, proximal[k].0, p.proximal[k], lim[0]),
                (
                    proximal[k].0,
                    p.proximal[k],
                    distal[k].0,
                    p.distal[k],
                    lim[1],
                ),
            ];
            pairs.map(|(b1, pose1, b2, pose2, max)| {
                let mut j: GenericJoint = RevoluteJointBuilder::new(Vector::X)
                    .contacts_enabled(false)
                    .build()
                    .into();
                j.set_local_frame1(pose1.inverse() * pose2)
                    .set_local_frame2(Pose::IDENTITY)
                    .set_limits(JointAxis::AngX, [-max - 0.02, 0.02])
                    .set_motor_model(JointAxis::AngX, MotorModel::ForceBased)
                    .set_motor_position(
                        JointAxis::AngX,
                        0.0,
                        spec.motor_stiffness,
                        spec.motor_damping,
                    )
                    .set_motor_max_force(JointAxis::AngX, spec.motor_max_torque);
                world.impulse_joints.insert(b1, b2, j, true)
            })
        })
    });
    HandBodies {
        palm,
        knuckle: [k0, k1],
        proximal,
        distal,
        motors,
    }
}

/// Uniform random unit quaternion (Shoemake).
fn random_rotation(rng: &mut Rng) -> Rotation {
    let (u1, u2, u3): (f32, f32, f32) = (rng.random(), rng.random(), rng.random());
    let tau = std::f32::consts::TAU;
    let a = (1.0 - u1).sqrt();
    let b = u1.sqrt();
    Rotation::from_xyzw(
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
        b * (tau * u3).cos(),
    )
    .normalize()
}

/// Seeded drop poses of the pile: a shuffled lattice over the source bin, jittered, with random
/// heights so the objects tumble, and random orientations for non-spheres.
pub fn drop_poses(pile: &PileSpec, bin: &BinBox, rng: &mut Rng) -> Vec<Pose> {
    let rmax = (0..pile.count)
        .map(|i| bounding_radius(pile, shape_of(pile, i)))
        .fold(0.0, f32::max);
    let cell = 2.0 * rmax * 1.1;
    let nx = (((2.0 * bin.half[0]) / cell).floor() as usize).max(1);
    let ny = (((2.0 * bin.half[1]) / cell).floor() as usize).max(1);
    let per_layer = nx * ny;
    let layers = pile.count.div_ceil(per_layer) + 1;
    let mut slots: Vec<usize> = (0..per_layer * layers).collect();
    // Fill the lower layers first, shuffled within each layer.
    for l in 0..layers {
        let s = &mut slots[l * per_layer..(l + 1) * per_layer];
        for i in (1..s.len()).rev() {
            let j = rng.random_range(0..=i);
            s.swap(i, j);
        }
    }
    let slack = (cell - 2.0 * rmax) * 0.45;
    let x0 = bin.centre[0] - nx as f32 * cell * 0.5 + cell * 0.5;
    let y0 = bin.centre[1] - ny as f32 * cell * 0.5 + cell * 0.5;
    (0..pile.count)
        .map(|i| {
            let slot = slots[i];
            let l = slot / per_layer;
            let ix = (slot % per_layer) % nx;
            let iy = (slot % per_layer) / nx;
            let x = x0 + ix as f32 * cell + rng.random_range(-slack..=slack);
            let y = y0 + iy as f32 * cell + rng.random_range(-slack..=slack);
            let z = rmax + 0.005 + l as f32 * (cell + 0.03) + rng.random_range(0.0..0.03);
            let rot = match shape_of(pile, i) {
                ShapeKind::Sphere => Rotation::IDENTITY,
                _ => random_rotation(rng),
            };
            Pose::from_parts(Vector::new(x, y, z), rot)
        })
        .collect()
}
