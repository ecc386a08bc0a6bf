//! Ground geometry for the penalty contact of eqs. 3.17–3.19: the thesis's plane z = 0 or a
//! height field `z = h(x, y)` on a regular grid, and seeded generators of the latter.
//!
//! # Interpolation: uniform quadratic B-spline (C¹)
//! The contact normal is `n = (−h_x, −h_y, 1)/√(1 + h_x² + h_y²)`, so the gradient must be
//! continuous: bilinear interpolation (C⁰) would make the normal, and hence the contact force
//! direction, jump at every cell edge. Among C¹ schemes the uniform quadratic B-spline
//! (Schoenberg's quasi-interpolant, 3 × 3 samples per lookup) is chosen over bicubic
//! Catmull–Rom (4 × 4): its weights are non-negative, so the surface stays within the range
//! of the neighbouring samples (no spurious dip of ≈ 4 % of the riser height in front of a
//! step, which Catmull–Rom produces), it reproduces planes exactly (a `slope` field is an exact
//! inclined plane away from its start), and it costs 9 instead of 16 reads. It does not pass
//! through the samples: it low-passes them with the transfer function `sinc³(k Δ / 2)`, which
//! for the `rough` generator's correlation lengths (≥ 4 grid spacings) removes under 1 % of
//! the height variance (the RMS test measures the interpolated surface).
//!
//! Outside the grid the border samples are repeated (the terrain continues level).

use std::sync::Arc;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::error::{check_range, Error};
use crate::math::standard_normal;

/// Height, m, and gradient `(∂h/∂x, ∂h/∂y)` of the ground at one point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surface {
    /// Ground height `h(x, y)`, world z, m.
    pub height: f64,
    /// `∂h/∂x`, dimensionless.
    pub dx: f64,
    /// `∂h/∂y`, dimensionless.
    pub dy: f64,
}

/// Heights on a regular grid: sample `(i, j)` sits at world `(x0 + i Δ, y0 + j Δ)`.
#[derive(Clone, PartialEq)]
pub struct HeightField {
    origin: [f64; 2],
    spacing: f64,
    nx: usize,
    ny: usize,
    /// The samples with a one-sample border replicating the edge, `(nx + 2) × (ny + 2)`,
    /// row-major in x.
    padded: Vec<f64>,
    max_height: f64,
    /// Highest sample each point of a [`TILE`] × [`TILE`] block of cells can see through its
    /// stencil, row-major in x: a contact point above its block's value cannot touch, which
    /// spares the full lookup for swing feet.
    tile_max: Vec<f64>,
    tiles_x: usize,
}

/// Cells per side of a block of [`HeightField::tile_max`].
const TILE: usize = 4;

impl std::fmt::Debug for HeightField {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "HeightField {{ origin: {:?}, spacing: {}, nx: {}, ny: {}, max_height: {} }}",
            self.origin, self.spacing, self.nx, self.ny, self.max_height
        )
    }
}

/// Quadratic B-spline weights and their derivatives for fractional position `t ∈ [0, 1)`
/// between the middle sample's lower and upper half-cell.
#[inline(always)]
fn weights(t: f64) -> ([f64; 3], [f64; 3]) {
    let s = 1.0 - t;
    (
        [0.5 * s * s, 0.5 + t * s, 0.5 * t * t],
        [-s, 1.0 - 2.0 * t, t],
    )
}

impl HeightField {
    /// A field of `nx × ny` samples (row-major in x: sample `(i, j)` is `heights[j nx + i]`),
    /// spacing `spacing` m, sample `(0, 0)` at world `origin` (m).
    ///
    /// # Errors
    /// Non-positive or non-finite spacing, fewer than 3 samples along an axis, a length
    /// mismatch or a non-finite height.
    pub fn new(
        origin: [f64; 2],
        spacing: f64,
        nx: usize,
        ny: usize,
        heights: Vec<f64>,
    ) -> Result<HeightField, Error> {
        check_range("terrain spacing", spacing, 1e-3, 10.0)?;
        crate::error::check_finite("terrain origin", &origin)?;
        if nx < 3 || ny < 3 || heights.len() != nx * ny {
            return Err(Error::invalid(
                "terrain heights",
                format!("{} samples for a {nx} × {ny} grid", heights.len()),
                "nx, ny >= 3 and nx * ny samples",
            ));
        }
        crate::error::check_finite("terrain heights", &heights)?;
        let max_height = heights.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mut padded = Vec::with_capacity((nx + 2) * (ny + 2));
        for jp in 0..ny + 2 {
            let j = jp.clamp(1, ny) - 1;
            for ip in 0..nx + 2 {
                padded.push(heights[j * nx + ip.clamp(1, nx) - 1]);
            }
        }
        let (tiles_x, tiles_y) = ((nx - 1) / TILE + 1, (ny - 1) / TILE + 1);
        let mut tile_max = vec![f64::NEG_INFINITY; tiles_x * tiles_y];
        for (t, m) in tile_max.iter_mut().enumerate() {
            let (ti, tj) = (t % tiles_x, t / tiles_x);
            // A point in the block has round(u) in [TILE ti, TILE (ti + 1)], so its stencil
            // reads samples TILE ti − 1 ..= TILE (ti + 1) + 1 (clamped to the grid).
            let i0 = (TILE * ti).saturating_sub(1);
            let i1 = (TILE * (ti + 1) + 1).min(nx - 1);
            let j0 = (TILE * tj).saturating_sub(1);
            let j1 = (TILE * (tj + 1) + 1).min(ny - 1);
            for j in j0..=j1 {
                for i in i0..=i1 {
                    *m = m.max(heights[j * nx + i]);
                }
            }
        }
        Ok(HeightField {
            origin,
            spacing,
            nx,
            ny,
            padded,
            max_height,
            tile_max,
            tiles_x,
        })
    }

    /// A field sampling `f(x, y)` on the grid of `extent`.
    pub fn from_fn(extent: &GridExtent, f: impl Fn(f64, f64) -> f64) -> Result<HeightField, Error> {
        let (nx, ny) = extent.samples()?;
        let d = extent.spacing;
        let mut heights = Vec::with_capacity(nx * ny);
        for j in 0..ny {
            let y = extent.y[0] + j as f64 * d;
            for i in 0..nx {
                heights.push(f(extent.x[0] + i as f64 * d, y));
            }
        }
        HeightField::new([extent.x[0], extent.y[0]], d, nx, ny, heights)
    }

    /// Largest sample height, m: no point of the surface is higher (the B-spline weights are
    /// non-negative and sum to one), so a contact point above it cannot touch.
    #[inline]
    pub fn max_height(&self) -> f64 {
        self.max_height
    }

    /// An upper bound of the surface height near world `(x, y)` (m): the highest sample the
    /// B-spline reads anywhere in the block of cells around the point. One read; a point
    /// above it is not in contact.
    #[inline]
    pub fn local_max_height(&self, x: f64, y: f64) -> f64 {
        let inv = 1.0 / (self.spacing * TILE as f64);
        let tiles_y = self.tile_max.len() / self.tiles_x;
        let ti = (((x - self.origin[0]) * inv).max(0.0) as usize).min(self.tiles_x - 1);
        let tj = (((y - self.origin[1]) * inv).max(0.0) as usize).min(tiles_y - 1);
        self.tile_max[tj * self.tiles_x + ti]
    }

    /// Grid spacing Δ, m.
    pub fn spacing(&self) -> f64 {
        self.spacing
    }

    /// Samples `(nx, ny)`.
    pub fn shape(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    /// World `(x, y)` of sample `(0, 0)`, m.
    pub fn origin(&self) -> [f64; 2] {
        self.origin
    }

    /// Height and gradient at world `(x, y)` (m).
    #[inline]
    pub fn surface(&self, x: f64, y: f64) -> Surface {
        let inv = 1.0 / self.spacing;
        let (i, tx, gx) = axis((x - self.origin[0]) * inv, self.nx);
        let (j, ty, gy) = axis((y - self.origin[1]) * inv, self.ny);
        let (wx, dwx) = weights(tx);
        let (wy, dwy) = weights(ty);
        let stride = self.nx + 2;
        let mut h = 0.0;
        let mut hx = 0.0;
        let mut hy = 0.0;
        for b in 0..3 {
            let k = (j + b) * stride + i;
            let row = &self.padded[k..k + 3];
            let along = wx[0] * row[0] + wx[1] * row[1] + wx[2] * row[2];
            let slope = dwx[0] * row[0] + dwx[1] * row[1] + dwx[2] * row[2];
            h += wy[b] * along;
            hx += wy[b] * slope;
            hy += dwy[b] * along;
        }
        Surface {
            height: h,
            dx: hx * inv * gx,
            dy: hy * inv * gy,
        }
    }

    /// Height at world `(x, y)`, m.
    #[inline]
    pub fn height(&self, x: f64, y: f64) -> f64 {
        self.surface(x, y).height
    }
}

/// Stencil start (in the padded grid), B-spline parameter and gradient factor along one axis
/// for grid coordinate `u` (in spacings from sample 0). Outside `[0, n − 1]` the coordinate is
/// clamped: the terrain continues level from the border (height continuous, gradient zero).
#[inline(always)]
fn axis(u: f64, n: usize) -> (usize, f64, f64) {
    let top = (n - 1) as f64;
    let (u, g) = if u < 0.0 {
        (0.0, 0.0)
    } else if u > top {
        (top, 0.0)
    } else {
        (u, 1.0)
    };
    // The middle sample of the 3-sample stencil is round(u); padded index = sample + 1.
    let c = (u + 0.5).floor().min(top);
    (c as usize, u + 0.5 - c, g)
}

/// The rectangle a generated [`HeightField`] covers and its grid spacing (world frame, m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridExtent {
    /// `[x_min, x_max]`, m.
    pub x: [f64; 2],
    /// `[y_min, y_max]`, m.
    pub y: [f64; 2],
    /// Grid spacing Δ, m.
    pub spacing: f64,
}

impl Default for GridExtent {
    /// x ∈ [−5, 35] m, y ∈ [−10, 10] m at Δ = 5 cm (321,201 samples, 2.6 MB): a 20 s
    /// episode at 1 m/s stays inside, and Δ is a quarter of the shortest default bump.
    fn default() -> Self {
        GridExtent {
            x: [-5.0, 35.0],
            y: [-10.0, 10.0],
            spacing: 0.05,
        }
    }
}

/// Most samples a generated field may have (32 MB of heights).
pub const MAX_SAMPLES: usize = 4_000_000;

impl GridExtent {
    /// Samples `(nx, ny)` along x and y.
    ///
    /// # Errors
    /// A non-finite bound, an empty or inverted interval, a spacing outside [1 mm, 10 m], or
    /// more than [`MAX_SAMPLES`] samples.
    pub fn samples(&self) -> Result<(usize, usize), Error> {
        check_range("terrain spacing", self.spacing, 1e-3, 10.0)?;
        crate::error::check_finite(
            "terrain extent",
            &[self.x[0], self.x[1], self.y[0], self.y[1]],
        )?;
        let count = |name: &str, lo: f64, hi: f64| -> Result<usize, Error> {
            let n = ((hi - lo) / self.spacing).round() + 1.0;
            if !(3.0..=MAX_SAMPLES as f64).contains(&n) {
                return Err(Error::invalid(
                    name,
                    format!("[{lo}, {hi}] m"),
                    &format!(
                        "an interval of at least 2 spacings ({} m)",
                        2.0 * self.spacing
                    ),
                ));
            }
            Ok(n as usize)
        };
        let nx = count("terrain extent x", self.x[0], self.x[1])?;
        let ny = count("terrain extent y", self.y[0], self.y[1])?;
        if nx * ny > MAX_SAMPLES {
            return Err(Error::invalid(
                "terrain extent",
                format!("{nx} × {ny} samples"),
                &format!("at most {MAX_SAMPLES} samples (enlarge the spacing)"),
            ));
        }
        Ok((nx, ny))
    }
}

/// The ground the contact model of eqs. 3.17–3.19 acts on.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Terrain {
    /// The thesis's plane z = 0 (the fast path: bit-identical to the model without terrain).
    #[default]
    Plane,
    /// A height field, shared read-only by every clone of the model.
    Field(Arc<HeightField>),
}

impl Terrain {
    /// Ground height at world `(x, y)`, m.
    #[inline]
    pub fn height(&self, x: f64, y: f64) -> f64 {
        match self {
            Terrain::Plane => 0.0,
            Terrain::Field(f) => f.height(x, y),
        }
    }
}

/// A seeded recipe for a [`Terrain`]; every field in SI units. Slopes and steps rise along +x
/// from `start` (the ground is level before it), so a robot standing at the origin starts on
/// level ground when `start` is ahead of its front feet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TerrainSpec {
    /// The plane z = 0 ([`Terrain::Plane`]).
    Flat,
    /// Smooth random bumps: Gaussian-filtered white noise with RMS height `rms` (m) and
    /// Gaussian autocorrelation `C(r) = rms² exp(−r²/ℓ²)`, `ℓ = correlation` (m: the lag at
    /// which the correlation falls to 1/e), drawn from ChaCha8 seeded with `seed`.
    Rough {
        /// RMS height, m, in [0, 0.2].
        rms: f64,
        /// Correlation length ℓ, m, in [4 Δ, 5].
        correlation: f64,
        /// Generator seed.
        seed: u64,
    },
    /// `h = tan(angle) · max(0, x − start)`: an inclined plane rising along +x.
    Slope {
        /// Inclination, rad, in [−π/4, π/4] (positive: uphill along +x).
        angle: f64,
        /// x where the slope begins, m.
        start: f64,
    },
    /// A staircase along +x: `h = height · (⌊(x − start)/run⌋ + 1)` for `x ≥ start`, else 0.
    /// The B-spline turns each riser into a ramp about 2 Δ wide.
    Steps {
        /// Riser height, m, in [−0.3, 0.3] (negative: descending).
        height: f64,
        /// Tread depth, m, in [4 Δ, 10].
        run: f64,
        /// x of the first riser, m.
        start: f64,
    },
}

/// Separable Gaussian smoothing of unit white noise: kernel `g_k ∝ exp(−(kΔ)²/(2 s²))` with
/// `s = ℓ/2` (the autocorrelation of the result is then `exp(−r²/(4 s²)) = exp(−r²/ℓ²)`),
/// normalised to `Σ g_k² = 1` so the result has unit variance per axis.
fn rough_samples(nx: usize, ny: usize, spacing: f64, correlation: f64, seed: u64) -> Vec<f64> {
    let s = 0.5 * correlation / spacing;
    let r = (3.0 * s).ceil() as usize;
    let mut kernel: Vec<f64> = (0..=2 * r)
        .map(|k| {
            let d = k as f64 - r as f64;
            (-d * d / (2.0 * s * s)).exp()
        })
        .collect();
    let norm = kernel.iter().map(|g| g * g).sum::<f64>().sqrt();
    kernel.iter_mut().for_each(|g| *g /= norm);
    let (wx, wy) = (nx + 2 * r, ny + 2 * r);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let noise: Vec<f64> = (0..wx * wy).map(|_| standard_normal(&mut rng)).collect();
    // Along x: wy rows of nx outputs.
    let mut rows = vec![0.0; nx * wy];
    for j in 0..wy {
        let src = &noise[j * wx..(j + 1) * wx];
        for i in 0..nx {
            rows[j * nx + i] = kernel.iter().zip(&src[i..]).map(|(g, z)| g * z).sum();
        }
    }
    // Along y.
    let mut out = vec![0.0; nx * ny];
    for j in 0..ny {
        for (k, g) in kernel.iter().enumerate() {
            let src = &rows[(j + k) * nx..(j + k + 1) * nx];
            for (o, z) in out[j * nx..(j + 1) * nx].iter_mut().zip(src) {
                *o += g * z;
            }
        }
    }
    out
}

impl TerrainSpec {
    /// Checks the parameters against the ranges in the variant docs.
    pub fn validate(&self, extent: &GridExtent) -> Result<(), Error> {
        extent.samples()?;
        let d = extent.spacing;
        match *self {
            TerrainSpec::Flat => Ok(()),
            TerrainSpec::Rough {
                rms, correlation, ..
            } => {
                check_range("terrain_rms", rms, 0.0, 0.2)?;
                check_range("terrain_correlation", correlation, 4.0 * d, 5.0).map(|_| ())
            }
            TerrainSpec::Slope { angle, start } => {
                let q = std::f64::consts::FRAC_PI_4;
                check_range("terrain_angle", angle, -q, q)?;
                crate::error::check_finite("terrain_start", &[start])
            }
            TerrainSpec::Steps { height, run, start } => {
                check_range("terrain_step_height", height, -0.3, 0.3)?;
                check_range("terrain_step_run", run, 4.0 * d, 10.0)?;
                crate::error::check_finite("terrain_start", &[start])
            }
        }
    }

    /// Builds the terrain of `self` on `extent` with its magnitude — the RMS height of
    /// `Rough`, the inclination of `Slope`, the riser height of `Steps` — scaled at each
    /// sample by `grade(y) ∈ [0, 1]`, a function of world y (m): bands of ground of one kind
    /// and growing difficulty side by side (the terrain curriculum's levels). `grade ≡ 1` is
    /// [`TerrainSpec::build`]; [`TerrainSpec::Flat`] gives the plane.
    pub fn build_graded(
        &self,
        extent: &GridExtent,
        grade: impl Fn(f64) -> f64,
    ) -> Result<Terrain, Error> {
        self.validate(extent)?;
        let (nx, ny) = extent.samples()?;
        let d = extent.spacing;
        let at = |i: usize, j: usize| (extent.x[0] + i as f64 * d, extent.y[0] + j as f64 * d);
        let mut h = match *self {
            TerrainSpec::Flat => return Ok(Terrain::Plane),
            TerrainSpec::Rough {
                rms,
                correlation,
                seed,
            } => {
                let mut h = rough_samples(nx, ny, d, correlation, seed);
                h.iter_mut().for_each(|z| *z *= rms);
                h
            }
            _ => vec![0.0; nx * ny],
        };
        for j in 0..ny {
            let g = grade(at(0, j).1).clamp(0.0, 1.0);
            for i in 0..nx {
                let x = at(i, j).0;
                let z = &mut h[j * nx + i];
                *z = match *self {
                    TerrainSpec::Slope { angle, start } => (g * angle).tan() * (x - start).max(0.0),
                    TerrainSpec::Steps { height, run, start } if x >= start => {
                        g * height * (((x - start) / run).floor() + 1.0)
                    }
                    TerrainSpec::Rough { .. } => *z * g,
                    _ => 0.0,
                };
            }
        }
        Ok(Terrain::Field(Arc::new(HeightField::new(
            [extent.x[0], extent.y[0]],
            d,
            nx,
            ny,
            h,
        )?)))
    }

    /// Builds the terrain on `extent` ([`TerrainSpec::Flat`] gives [`Terrain::Plane`]).
    pub fn build(&self, extent: &GridExtent) -> Result<Terrain, Error> {
        self.build_graded(extent, |_| 1.0)
    }
}
