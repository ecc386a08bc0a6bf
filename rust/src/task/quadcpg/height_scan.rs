//! The height scan ([`ScanGrid`]): terrain heights at a grid of points fixed in the trunk's
//! yaw frame — horizontal, x along the trunk's heading (the yaw of its Z-Y-X Euler angles),
//! y to its left —, centred on the trunk centre's ground projection, each reported as the
//! trunk centre's height minus the terrain's height there (m; positive: ground below the
//! trunk; about 0.55 m everywhere on flat ground in the standing pose), read from the model's
//! [`Terrain`] directly.
//!
//! Point `(i, j)`, `i ∈ 0..nx` back to front along the heading, `j ∈ 0..ny` right to left,
//! is the component `j · nx + i`, at yaw-frame offset `((i − (nx − 1)/2) s, (j − (ny − 1)/2)
//! s)` from the trunk centre, `s` the spacing.

use crate::physics::terrain::Terrain;
use crate::physics::transcendental::sin_cos;
use crate::task::common::OBS_LIMIT;

/// The points of a height scan (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScanGrid {
    /// Points along the heading.
    pub nx: usize,
    /// Points across the heading.
    pub ny: usize,
    /// Distance between neighbouring points, m.
    pub spacing: f64,
}

impl ScanGrid {
    /// The default grid: 11 × 7 points 0.2 m apart, 2.0 m × 1.2 m, covering the 1.2 m ×
    /// 0.6 m trunk, the feet and 0.4 m ahead of the front feet.
    pub const DEFAULT: ScanGrid = ScanGrid {
        nx: 11,
        ny: 7,
        spacing: 0.2,
    };

    /// Number of points, `nx · ny`.
    pub fn len(&self) -> usize {
        self.nx * self.ny
    }

    /// Whether the grid has no point (never for a validated grid).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// World `(x, y)` of point `k = j · nx + i` for a trunk centre at world `(x, y)` (m) with
    /// heading `yaw` (rad).
    pub fn point(&self, k: usize, [x, y]: [f64; 2], yaw: f64) -> [f64; 2] {
        let (i, j) = (k % self.nx, k / self.nx);
        let u = (i as f64 - 0.5 * (self.nx - 1) as f64) * self.spacing;
        let w = (j as f64 - 0.5 * (self.ny - 1) as f64) * self.spacing;
        let (s, c) = sin_cos(yaw);
        [x + c * u - s * w, y + s * u + c * w]
    }

    /// Writes the scan of a trunk centre at world `position` (m) with heading `yaw` (rad)
    /// over `terrain` into `out` ([`ScanGrid::len`] entries, m, clamped to ±[`OBS_LIMIT`]).
    pub fn write(&self, out: &mut [f64], terrain: &Terrain, position: [f64; 3], yaw: f64) {
        for (k, o) in out.iter_mut().enumerate().take(self.len()) {
            let [px, py] = self.point(k, [position[0], position[1]], yaw);
            *o = (position[2] - terrain.height(px, py)).clamp(-OBS_LIMIT, OBS_LIMIT);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::terrain::{GridExtent, TerrainSpec};

    #[test]
    fn the_points_turn_with_the_heading_about_the_trunk() {
        let g = ScanGrid::DEFAULT;
        // The first point is back right, the last front left; the centre is the trunk's.
        let c = [1.0, 2.0];
        assert_eq!(g.point(0, c, 0.0), [0.0, 1.4]);
        let [x, y] = g.point(g.len() - 1, c, 0.0);
        assert!((x - 2.0).abs() < 1e-12 && (y - 2.6).abs() < 1e-12);
        assert_eq!(g.point(g.len() / 2, c, 0.7), c);
        // A quarter turn left: ahead is +y, left is −x.
        let [x, y] = g.point(10, c, std::f64::consts::FRAC_PI_2);
        assert!(
            (x - 1.6).abs() < 1e-12 && (y - 3.0).abs() < 1e-12,
            "{x} {y}"
        );
    }

    #[test]
    fn the_scan_is_trunk_height_minus_the_terrain_s() {
        let g = ScanGrid::DEFAULT;
        let spec = TerrainSpec::Slope {
            angle: 0.2,
            start: 0.0,
        };
        let terrain = spec.build(&GridExtent::default()).unwrap();
        let mut out = vec![0.0; g.len()];
        g.write(&mut out, &terrain, [3.0, 0.5, 1.2], 0.3);
        for (k, o) in out.iter().enumerate() {
            let [x, y] = g.point(k, [3.0, 0.5], 0.3);
            assert_eq!(*o, 1.2 - terrain.height(x, y));
            assert!((*o - (1.2 - 0.2f64.tan() * x)).abs() < 1e-9);
        }
    }
}
