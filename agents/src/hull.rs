//! Volume of the convex hull of a point set (the in-grasp volume that defines the MCPG),
//! computed with parry3d's quickhull and the divergence theorem.

use parry3d::math::Vector;
use parry3d::transformation::try_convex_hull;

use crate::error::{Error, Result};

/// Volume (m^3 for points in metres) of the convex hull of `points`; 0 for fewer than 4 points
/// or a flat set.
///
/// # Errors
/// A non-finite coordinate.
pub fn hull_volume(points: &[[f64; 3]]) -> Result<f64> {
    if points.iter().flatten().any(|v| !v.is_finite()) {
        return Err(Error::Invalid {
            field: "hull.points".into(),
            reason: "coordinates must be finite".into(),
        });
    }
    if points.len() < 4 {
        return Ok(0.0);
    }
    // parry works in f32: centre the points first so the precision is spent on the shape.
    let n = points.len() as f64;
    let c = [0, 1, 2].map(|k| points.iter().map(|p| p[k]).sum::<f64>() / n);
    let pts: Vec<Vector> = points
        .iter()
        .map(|p| {
            Vector::new(
                (p[0] - c[0]) as f32,
                (p[1] - c[1]) as f32,
                (p[2] - c[2]) as f32,
            )
        })
        .collect();
    let Ok((verts, tris)) = try_convex_hull(&pts) else {
        return Ok(0.0);
    };
    let mut six_v = 0.0f64;
    for t in &tris {
        let [a, b, d] = t.map(|i| verts[i as usize]);
        let f = |v: Vector| [f64::from(v.x), f64::from(v.y), f64::from(v.z)];
        let (a, b, d) = (f(a), f(b), f(d));
        let cross = [
            b[1] * d[2] - b[2] * d[1],
            b[2] * d[0] - b[0] * d[2],
            b[0] * d[1] - b[1] * d[0],
        ];
        six_v += a[0] * cross[0] + a[1] * cross[1] + a[2] * cross[2];
    }
    Ok((six_v / 6.0).abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_cube_and_tetrahedron() {
        let mut cube = Vec::new();
        for x in [0.0, 1.0] {
            for y in [0.0, 1.0] {
                for z in [0.0, 1.0] {
                    cube.push([x, y, z]);
                }
            }
        }
        cube.push([0.5, 0.5, 0.5]); // interior points do not count
        assert!((hull_volume(&cube).unwrap() - 1.0).abs() < 1e-5);
        let tet = [
            [0.0, 0.0, 0.0],
            [0.1, 0.0, 0.0],
            [0.0, 0.1, 0.0],
            [0.0, 0.0, 0.1],
        ];
        assert!((hull_volume(&tet).unwrap() - 0.001 / 6.0).abs() < 1e-9);
    }

    #[test]
    fn degenerate_sets_have_zero_volume() {
        assert_eq!(hull_volume(&[[0.0; 3], [1.0, 0.0, 0.0]]).unwrap(), 0.0);
        let flat = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
        ];
        assert!(hull_volume(&flat).unwrap() < 1e-9);
        assert!(hull_volume(&[[f64::NAN, 0.0, 0.0]; 4]).is_err());
    }
}
