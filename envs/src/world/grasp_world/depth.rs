//! The overhead depth camera over the source bin: a height map from vertical ray casts through
//! rapier's query pipeline (the hand excluded: the camera images the bin with the arm out of
//! view), Gaussian height noise in the `real` domain, and the objects it shows (smoothed
//! height-map peaks, one object radius below each), which is all the depth aim plans on.

use rapier3d::prelude::*;

use super::super::config::Domain;
use super::super::scene::{BinBox, HAND_GROUP};
use super::{GraspWorld, gauss};

/// A height map of the source bin's inside, row-major (`index = iy * nx + ix`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct HeightMap {
    /// Cell size, m.
    pub cell: f32,
    /// Cells along x.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// World (x, y) of the centre of cell (0, 0), m.
    pub origin: [f32; 2],
    /// Height of the first surface under each cell centre above the bin floor, m.
    pub heights: Vec<f32>,
    smooth: Vec<f32>,
    seen: Vec<[f32; 3]>,
}

impl HeightMap {
    /// An empty map covering `bin`'s inside with square cells of `cell` m, with room for
    /// `objects` detections (so a capture allocates nothing).
    pub(super) fn over(bin: &BinBox, cell: f32, objects: usize) -> Self {
        let nx = ((2.0 * bin.half[0] / cell).floor() as usize).max(1);
        let ny = ((2.0 * bin.half[1] / cell).floor() as usize).max(1);
        let origin = [
            bin.centre[0] - 0.5 * (nx as f32 - 1.0) * cell,
            bin.centre[1] - 0.5 * (ny as f32 - 1.0) * cell,
        ];
        Self {
            cell,
            nx,
            ny,
            origin,
            heights: vec![0.0; nx * ny],
            smooth: vec![0.0; nx * ny],
            seen: Vec::with_capacity(objects.max(1) * 2),
        }
    }

    /// World (x, y) of the centre of cell (ix, iy), m.
    #[must_use]
    pub fn cell_centre(&self, ix: usize, iy: usize) -> [f32; 2] {
        [
            self.origin[0] + ix as f32 * self.cell,
            self.origin[1] + iy as f32 * self.cell,
        ]
    }

    /// Objects the last capture showed: estimated centres (x, y, z), m.
    #[must_use]
    pub fn seen(&self) -> &[[f32; 3]] {
        &self.seen
    }

    /// 3 x 3 box filter of `heights` into `smooth` (edges average what exists).
    fn smooth(&mut self) {
        let (nx, ny) = (self.nx, self.ny);
        for iy in 0..ny {
            for ix in 0..nx {
                let (mut sum, mut n) = (0.0f32, 0.0f32);
                for jy in iy.saturating_sub(1)..(iy + 2).min(ny) {
                    for jx in ix.saturating_sub(1)..(ix + 2).min(nx) {
                        sum += self.heights[jy * nx + jx];
                        n += 1.0;
                    }
                }
                self.smooth[iy * nx + ix] = sum / n;
            }
        }
    }

    /// Fills `seen` with the smoothed map's peaks: cells higher than every cell within
    /// `radius` (ties go to the lower index) and higher than `radius` above the floor; each
    /// object's centre is estimated `radius` below its top.
    fn detect(&mut self, radius: f32) {
        self.seen.clear();
        let (nx, ny) = (self.nx, self.ny);
        let w = (radius / self.cell).ceil() as isize;
        let w2 = (w * w) as f32 + 0.5;
        for iy in 0..ny {
            for ix in 0..nx {
                let i = iy * nx + ix;
                let h = self.smooth[i];
                if h <= radius {
                    continue;
                }
                let mut peak = true;
                'win: for dy in -w..=w {
                    for dx in -w..=w {
                        let (jx, jy) = (ix as isize + dx, iy as isize + dy);
                        if (dx == 0 && dy == 0)
                            || (dx * dx + dy * dy) as f32 > w2
                            || jx < 0
                            || jy < 0
                            || jx >= nx as isize
                            || jy >= ny as isize
                        {
                            continue;
                        }
                        let j = jy as usize * nx + jx as usize;
                        let hj = self.smooth[j];
                        if hj > h || (hj == h && j < i) {
                            peak = false;
                            break 'win;
                        }
                    }
                }
                if peak && self.seen.len() < self.seen.capacity() {
                    let [x, y] = self.cell_centre(ix, iy);
                    self.seen.push([x, y, h - radius]);
                }
            }
        }
    }
}

impl GraspWorld {
    /// Takes the overhead depth image of the source bin (a ray per cell, straight down from
    /// above the rim; the floor where nothing is hit), adds `real.depth_noise` in the `real`
    /// domain, and finds the objects it shows. No allocation.
    pub fn capture_depth(&mut self) -> &HeightMap {
        let top = self.source.height + 0.5;
        let not_hand = |_: ColliderHandle, c: &Collider| {
            !c.collision_groups().memberships.intersects(HAND_GROUP)
        };
        let filter = QueryFilter::default().predicate(&not_hand);
        let qp = self.pw.broad_phase.as_query_pipeline(
            self.pw.narrow_phase.query_dispatcher(),
            &self.pw.bodies,
            &self.pw.colliders,
            filter,
        );
        let noise = match self.cfg.domain {
            Domain::Real => self.cfg.real.depth_noise,
            Domain::Sim => 0.0,
        };
        let d = &mut self.depth;
        for iy in 0..d.ny {
            for ix in 0..d.nx {
                let [x, y] = d.cell_centre(ix, iy);
                let ray = Ray::new(Vector::new(x, y, top), Vector::new(0.0, 0.0, -1.0));
                let h = qp
                    .cast_ray(&ray, top, true)
                    .map_or(0.0, |(_, toi)| (top - toi).max(0.0));
                d.heights[iy * d.nx + ix] = h;
            }
        }
        if noise > 0.0 {
            for h in &mut self.depth.heights {
                *h += noise * gauss(&mut self.trial.rng);
            }
        }
        self.depth.smooth();
        self.depth.detect(self.cfg.pile.size);
        &self.depth
    }

    /// The last depth image [`Self::capture_depth`] took.
    #[must_use]
    pub fn depth_image(&self) -> &HeightMap {
        &self.depth
    }
}

#[cfg(test)]
mod tests {
    use rapier3d::prelude::*;

    use crate::world::{Phase, SceneConfig};

    use super::super::GraspWorld;

    /// A world with one sphere resting at (x, y) on the source bin floor.
    fn one_sphere(x: f32, y: f32) -> GraspWorld {
        let mut c = SceneConfig::default();
        c.pile.count = 1;
        c.pile.cache_size = 1;
        let mut w = GraspWorld::new(c, 1).unwrap();
        let b = w.objects[0].0;
        let body = &mut w.pw.bodies[b];
        body.set_translation(Vector::new(x, y, 0.02), true);
        body.set_linvel(Vector::ZERO, true);
        w.step_idle(30);
        assert_eq!(w.phase(), Phase::Parked);
        w
    }

    #[test]
    fn the_depth_image_of_one_sphere_is_its_height_map() {
        let (x, y, r) = (0.03, -0.04, 0.02);
        let mut w = one_sphere(x, y);
        let p = w.object_positions()[0];
        let map = w.capture_depth().clone();
        assert_eq!(map.nx * map.ny, map.heights.len());
        let mut max_err = 0.0f32;
        for iy in 0..map.ny {
            for ix in 0..map.nx {
                let [cx, cy] = map.cell_centre(ix, iy);
                let d2 = (cx - p[0]).powi(2) + (cy - p[1]).powi(2);
                // The analytic height of the sphere's top surface, or the floor.
                let want = if d2 < r * r {
                    p[2] + (r * r - d2).sqrt()
                } else {
                    0.0
                };
                max_err = max_err.max((map.heights[iy * map.nx + ix] - want).abs());
            }
        }
        assert!(max_err < 1e-3, "largest height error {max_err} m");
        let seen = map.seen();
        assert_eq!(seen.len(), 1, "{seen:?}");
        let e = ((seen[0][0] - p[0]).powi(2) + (seen[0][1] - p[1]).powi(2)).sqrt();
        assert!(e <= map.cell, "seen at {:?}, sphere at {p:?}", seen[0]);
        assert!((seen[0][2] - p[2]).abs() < 0.005, "{:?}", seen[0]);
    }

    #[test]
    fn the_depth_image_ignores_the_hand() {
        let mut w = one_sphere(0.0, 0.0);
        let before = w.capture_depth().heights.clone();
        // Park the hand right above the sphere: the camera must not see it.
        w.trial.hand_pose = GraspWorld::down_pose(0.0, 0.0, 0.12, 0.0);
        w.teleport_hand();
        w.step_idle(1);
        assert!(w.hand_pose().translation.z < 0.15);
        let after = &w.capture_depth().heights;
        for (a, b) in after.iter().zip(&before) {
            assert!((a - b).abs() < 1e-4, "{a} vs {b}");
        }
    }
}
