//! A small software ray-caster of the scene's analytic shapes (no GPU): bins, objects, hand.

use rapier3d::parry::query::{Ray, RayCast};
use rapier3d::prelude::*;

use super::grasp_world::GraspWorld;
use super::scene::Part;
use crate::error::{Error, Result};

fn colour(part: Option<Part>) -> [f32; 3] {
    match part {
        Some(Part::Ground) => [0.55, 0.55, 0.52],
        Some(Part::SourceBin) => [0.25, 0.45, 0.85],
        Some(Part::DestinationBin) => [0.95, 0.80, 0.25],
        Some(Part::Object) => [0.95, 0.95, 0.92],
        Some(Part::Palm) => [0.20, 0.20, 0.22],
        Some(Part::Finger) => [0.35, 0.35, 0.38],
        Some(Part::Knuckle) => [0.30, 0.30, 0.33],
        None => [1.0, 0.0, 1.0],
    }
}

impl GraspWorld {
    /// An RGB image (row-major, 3 bytes per pixel, top row first) of the scene seen from above
    /// and in front of the bins. `width` and `height` must be in 1..=4096. Allocates the image.
    pub fn render_rgb(&self, width: usize, height: usize) -> Result<Vec<u8>> {
        if width == 0 || width > 4096 {
            return Err(Error::config("width", "must be in 1..=4096"));
        }
        if height == 0 || height > 4096 {
            return Err(Error::config("height", "must be in 1..=4096"));
        }
        let (src, dst) = self.bins();
        let centre = [
            (src.centre[0] + dst.centre[0]) * 0.5,
            (src.centre[1] + dst.centre[1]) * 0.5,
            0.05,
        ];
        let eye = [centre[0], centre[1] - 0.75, centre[2] + 0.85];
        self.render_rgb_from(width, height, eye, centre)
    }

    /// [`Self::render_rgb`] from camera position `eye` looking at `target` (world, m).
    pub fn render_rgb_from(
        &self,
        width: usize,
        height: usize,
        eye: [f32; 3],
        target: [f32; 3],
    ) -> Result<Vec<u8>> {
        if width == 0 || width > 4096 {
            return Err(Error::config("width", "must be in 1..=4096"));
        }
        if height == 0 || height > 4096 {
            return Err(Error::config("height", "must be in 1..=4096"));
        }
        let pw = self.physics();
        let centre = Vector::from(target);
        let eye = Vector::from(eye);
        if !(centre - eye).length().is_normal() {
            return Err(Error::config("eye", "must differ from target"));
        }
        let fwd = (centre - eye).normalize();
        let right = fwd.cross(Vector::Z).normalize();
        let up = right.cross(fwd);
        let fov = 50f32.to_radians();
        let half_h = (fov * 0.5).tan();
        let aspect = width as f32 / height as f32;
        let light = Vector::new(0.3, -0.4, 1.0).normalize();
        // Collect the colliders with their world AABBs once.
        let items: Vec<(&Collider, rapier3d::parry::bounding_volume::Aabb, [f32; 3])> = pw
            .colliders
            .iter()
            .map(|(_, c)| (c, c.compute_aabb(), colour(Part::of(c.user_data))))
            .collect();
        let mut img = vec![0u8; width * height * 3];
        for py in 0..height {
            for px in 0..width {
                let sx = ((px as f32 + 0.5) / width as f32 * 2.0 - 1.0) * half_h * aspect;
                let sy = (1.0 - (py as f32 + 0.5) / height as f32 * 2.0) * half_h;
                let dir = (fwd + right * sx + up * sy).normalize();
                let ray = Ray::new(eye, dir);
                let mut best = f32::MAX;
                let mut hit: Option<(Vector, [f32; 3])> = None;
                for (c, aabb, col) in &items {
                    let Some(t0) = aabb.cast_local_ray(&ray, best, true) else {
                        continue;
                    };
                    if t0 >= best {
                        continue;
                    }
                    if let Some(inter) =
                        c.shape()
                            .cast_ray_and_get_normal(c.position(), &ray, best, false)
                        && inter.time_of_impact < best
                    {
                        best = inter.time_of_impact;
                        hit = Some((inter.normal, *col));
                    }
                }
                let rgb = match hit {
                    Some((n, col)) => {
                        let d = n.dot(light).abs();
                        let s = 0.35 + 0.65 * d;
                        [col[0] * s, col[1] * s, col[2] * s]
                    }
                    None => [0.85, 0.90, 0.97],
                };
                let o = (py * width + px) * 3;
                for (i, v) in rgb.iter().enumerate() {
                    img[o + i] = (v.clamp(0.0, 1.0) * 255.0).round() as u8;
                }
            }
        }
        Ok(img)
    }

    /// Renders the scene and writes it as a PNG to `path` (the one atomic writer).
    pub fn write_png(&self, path: &std::path::Path, width: usize, height: usize) -> Result<()> {
        let img = self.render_rgb(width, height)?;
        write_png_image(path, &img, width, height)
    }
}

/// PNG bytes of an 8-bit RGB image of `width * height` pixels.
pub fn png_bytes(img: &[u8], width: usize, height: usize) -> Result<Vec<u8>> {
    if img.len() != width * height * 3 {
        return Err(Error::config("img", "length must be width * height * 3"));
    }
    let (w, h) = (
        u32::try_from(width).map_err(|_| Error::config("width", "too large"))?,
        u32::try_from(height).map_err(|_| Error::config("height", "too large"))?,
    );
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let image = |e: png::EncodingError| Error::Image(e.to_string());
    let mut writer = enc.write_header().map_err(image)?;
    writer.write_image_data(img).map_err(image)?;
    writer.finish().map_err(image)?;
    Ok(out)
}

/// Writes an RGB image as PNG with the one atomic, durable writer (`mogt_mdp::io`).
pub fn write_png_image(
    path: &std::path::Path,
    img: &[u8],
    width: usize,
    height: usize,
) -> Result<()> {
    let bytes = png_bytes(img, width, height)?;
    mogt_mdp::io::write_atomic(path, &bytes).map_err(Error::Output)
}
