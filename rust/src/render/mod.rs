//! Headless software renderer: oriented boxes (the robot), the ground plane
//! z = 0 with a grid, a faint checker and drop shadows, and a sky gradient,
//! rasterised on the CPU into an RGB byte buffer. No GPU, display or OpenGL.
//!
//! Conventions: the world frame is right-handed with z up, lengths in metres,
//! angles in radians. Images are row-major RGB8 (3 bytes per pixel), row 0 at
//! the top, column 0 at the left; pixel (column `i`, row `j`) has its centre at
//! image coordinates (`i + 0.5`, `j + 0.5`) px.

use std::fmt;

/// Smallest accepted image width or height, px.
pub const MIN_SIZE: usize = 16;

/// Largest accepted image width or height, px.
pub const MAX_SIZE: usize = 4096;

/// Unit direction in which sunlight travels, world frame (z up): down, and
/// towards +x/-y so that shadows fall sideways in the [`Camera::follow`] view.
pub const LIGHT_DIR: [f64; 3] = [0.321_520_6, -0.229_657_6, -0.918_630_4];

/// Spacing of the ground grid lines along world x and y, m.
pub const GRID_SPACING: f64 = 0.5;

/// Near clipping distance along the view axis, m; small so that a camera
/// almost touching a box still shows most of it.
const NEAR: f64 = 0.01;
/// Guard band in NDC units: polygons are clipped to |x|,|y| <= GUARD * w so
/// fixed-point screen coordinates stay small, while the few polygons that
/// poke slightly off-screen need no clipping.
const GUARD: f64 = 2.0;
/// Sub-pixel precision of the rasteriser: 1/16 px.
const SUBPIXEL: f64 = 16.0;
/// Upper bound on any box or camera coordinate or extent, m; beyond it f32
/// shading and depth lose meaning, so such boxes are skipped and such
/// cameras treated as degenerate.
const MAX_COORD: f64 = 1.0e6;
/// Ground intersections farther than this (m) are clamped; they are fully
/// hazed anyway and the clamp keeps the per-pixel arithmetic finite.
const MAX_GROUND_DIST: f32 = 1.0e4;
/// Polygons have 4 vertices and each of the 5 clip planes adds at most one
/// to a convex polygon; the slack absorbs rounding on near-degenerate ones.
const MAX_VERTS: usize = 16;

/// Box face brightness = `AMBIENT + DIFFUSE * max(0, n . -LIGHT_DIR)`, so faces
/// turned away from the light keep readable detail.
const AMBIENT: f64 = 0.35;
const DIFFUSE: f64 = 0.65;
/// Colours, sRGB 0..=255: sky straight up and at the horizon (also the haze
/// the distant ground fades into), and the unshadowed ground.
const SKY_ZENITH: [f32; 3] = [58.0, 118.0, 196.0];
const SKY_HORIZON: [f32; 3] = [196.0, 214.0, 232.0];
const GROUND: [f32; 3] = [158.0, 156.0, 144.0];
/// Relative brightness change of alternate checker cells.
const CHECKER: f32 = 0.06;
/// Relative darkening at the centre of a grid line.
const LINE_DARK: f32 = 0.45;
/// Grid line half-width, in units of [`GRID_SPACING`] (0.0125 m).
const LINE_HALF_WIDTH: f32 = 0.025;
/// Ground brightness factor inside a drop shadow.
const SHADOW: f32 = 0.55;
/// Distance at which the ground is half faded into the horizon haze, m.
const HAZE_DIST: f32 = 14.0;

/// Pinhole camera in the world frame. The image plane has square pixels; the
/// horizontal field of view follows from `fov_y` and the image aspect ratio.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Eye (projection centre) position, world frame, m.
    pub eye: [f64; 3],
    /// Point the optical axis passes through, world frame, m.
    pub target: [f64; 3],
    /// Approximate up direction, world frame (any length); projected to be
    /// perpendicular to the view direction. If it is parallel to the view
    /// direction, world +z (or +y when looking straight up or down) is used.
    pub up: [f64; 3],
    /// Full vertical field of view, rad, in (0, pi).
    pub fov_y: f64,
}

impl Camera {
    /// Offset from the followed point to the eye used by [`Camera::follow`],
    /// world frame, m: behind and to the right of a robot facing +x, and
    /// above it.
    pub const FOLLOW_OFFSET: [f64; 3] = [-1.6, -2.2, 1.0];

    /// Three-quarter view of `target` (world frame, m): eye at
    /// `target + FOLLOW_OFFSET` (about 2.9 m away, 20 deg above the horizon),
    /// up = world +z, vertical field of view 50 deg, which frames the 1.2 m
    /// trunk with its legs and shadows.
    pub fn follow(target: [f64; 3]) -> Camera {
        Camera {
            eye: add(target, Self::FOLLOW_OFFSET),
            target,
            up: [0.0, 0.0, 1.0],
            fov_y: 50f64.to_radians(),
        }
    }

    /// Projects a world point (m) into a `width` x `height` px image seen by
    /// this camera. Returns image coordinates (x right, y down, px, origin at
    /// the top-left image corner), possibly outside the image, or `None` if
    /// the point is closer than the near plane (or behind the eye), the
    /// camera is degenerate, or an argument is not finite or zero-sized.
    pub fn project(&self, point: [f64; 3], width: usize, height: usize) -> Option<[f64; 2]> {
        let view = View::new(self, width, height)?;
        if point.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let c = view.world_to_clip(point);
        if c.w < NEAR {
            return None;
        }
        let s = view.clip_to_screen(c);
        Some([s.x, s.y])
    }
}

/// A solid box: the robot's trunk and leg links are drawn as these.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxShape {
    /// Box centre, world frame, m.
    pub center: [f64; 3],
    /// Rotation `world_from_box`, row-major: `rotation[r][c]`; column `c` is
    /// the box's local axis `c` expressed in the world frame.
    pub rotation: [[f64; 3]; 3],
    /// Half the edge lengths along the box's local x, y, z axes, m (the sign
    /// is ignored).
    pub half_extents: [f64; 3],
    /// Base colour, sRGB 0..=255, before Lambert shading.
    pub color: [u8; 3],
}

/// Error returned by [`Renderer::new`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RenderError {
    /// An image dimension is outside [`MIN_SIZE`]..=[`MAX_SIZE`] px.
    SizeOutOfRange {
        /// Name of the offending parameter: `"width"` or `"height"`.
        parameter: &'static str,
        /// The rejected value, px.
        value: usize,
    },
}

impl fmt::Display for RenderError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RenderError::SizeOutOfRange { parameter, value } => write!(
                f,
                "{parameter} = {value} px is outside the supported range {MIN_SIZE}..={MAX_SIZE} px"
            ),
        }
    }
}

impl std::error::Error for RenderError {}

/// Software renderer owning its frame buffers. All buffers are allocated in
/// [`Renderer::new`] and reused, so [`Renderer::render`] does not allocate.
pub struct Renderer {
    width: usize,
    height: usize,
    /// Row-major RGB8 frame, `height * width * 3` bytes.
    rgb: Vec<u8>,
    /// Per-pixel 1 / view depth (1/m); larger is nearer, 0 is the sky.
    depth: Vec<f32>,
    /// Per-pixel flag: the ground seen here is in a drop shadow.
    shadow: Vec<u8>,
}

impl Renderer {
    /// Creates a renderer for `width` x `height` px images.
    ///
    /// # Errors
    ///
    /// [`RenderError::SizeOutOfRange`] if `width` or `height` lies outside
    /// [`MIN_SIZE`]..=[`MAX_SIZE`] (width is checked first).
    pub fn new(width: usize, height: usize) -> Result<Renderer, RenderError> {
        for (parameter, value) in [("width", width), ("height", height)] {
            if !(MIN_SIZE..=MAX_SIZE).contains(&value) {
                return Err(RenderError::SizeOutOfRange { parameter, value });
            }
        }
        let n = width * height;
        Ok(Renderer {
            width,
            height,
            rgb: vec![0; n * 3],
            depth: vec![0.0; n],
            shadow: vec![0; n],
        })
    }

    /// Image width, px.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Image height, px.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Renders `boxes` (world frame) with the sky, the ground plane z = 0 and
    /// the boxes' drop shadows as seen by `camera`, and returns the frame:
    /// row-major RGB8, `height * width * 3` bytes, row 0 at the top.
    ///
    /// Boxes with a non-finite field, or a coordinate or extent beyond 1e6 m,
    /// are skipped. A degenerate camera (non-finite field, a coordinate
    /// beyond 1e6 m, `eye == target`, `fov_y` outside (0, pi)) yields a
    /// frame of uniform horizon colour. The
    /// ground is one-sided: from below (eye z <= 0) only the sky is drawn.
    pub fn render(&mut self, camera: &Camera, boxes: &[BoxShape]) -> &[u8] {
        let Some(view) = View::new(camera, self.width, self.height) else {
            self.fill_uniform(SKY_HORIZON);
            return &self.rgb;
        };
        self.shadow.fill(0);
        if view.ground_visible {
            for b in boxes {
                if let Some(geom) = BoxGeom::new(b) {
                    self.draw_shadow(&view, &geom);
                }
            }
        }
        self.draw_background(&view);
        for b in boxes {
            if let Some(geom) = BoxGeom::new(b) {
                self.draw_box(&view, &geom, b.color);
            }
        }
        &self.rgb
    }

    fn fill_uniform(&mut self, color: [f32; 3]) {
        let px = color.map(to_u8);
        for p in self.rgb.chunks_exact_mut(3) {
            p.copy_from_slice(&px);
        }
        self.depth.fill(0.0);
    }

    /// Marks the ground pixels covered by the box's shadow. The shadow of a
    /// convex box is exactly tiled by the projections of its lit faces.
    fn draw_shadow(&mut self, view: &View, geom: &BoxGeom) {
        if geom.corners.iter().all(|c| c[2] <= 0.0) {
            return;
        }
        let l = LIGHT_DIR;
        // Corners below ground cast from where they cross it.
        let ground = geom.corners.map(|c| {
            let z = c[2].max(0.0);
            let s = z / l[2];
            [c[0] - s * l[0], c[1] - s * l[1], 0.0]
        });
        let (w, h) = (self.width, self.height);
        let mask = &mut self.shadow;
        for face in &FACES {
            let n = geom.normals[face.normal];
            if dot(n, l) >= 0.0 {
                continue;
            }
            let mut poly = [ScreenVert::default(); MAX_VERTS];
            let count = clip_project(view, face.corners.map(|k| ground[k]), &mut poly);
            rasterize(&poly[..count], w, h, |row, x0, x1| {
                mask[row * w + x0..row * w + x1].fill(1);
            });
        }
    }

    /// Per-pixel sky gradient or ray-plane ground shading, which also
    /// initialises the depth buffer (ground depth, sky at infinity).
    fn draw_background(&mut self, view: &View) {
        let w = self.width;
        let d_col = view.d_col.map(|v| v as f32);
        let d_row = view.d_row.map(|v| v as f32);
        let eye = view.eye.map(|v| v as f32);
        let rows = self
            .rgb
            .chunks_exact_mut(w * 3)
            .zip(self.depth.chunks_exact_mut(w))
            .zip(self.shadow.chunks_exact(w));
        for (j, ((rgb, depth), shadow)) in rows.enumerate() {
            let start = add(view.d_origin, scale(view.d_row, j as f64));
            // Ground where the ray's z component is negative; it is linear
            // along the row, so the row splits into one sky and one ground run.
            let (g0, g1) = if !view.ground_visible {
                (0, 0)
            } else if view.d_col[2] == 0.0 {
                if start[2] < 0.0 {
                    (0, w)
                } else {
                    (0, 0)
                }
            } else {
                let cross = (-start[2] / view.d_col[2]).clamp(0.0, w as f64);
                if view.d_col[2] > 0.0 {
                    (0, cross.ceil() as usize)
                } else {
                    (cross.ceil() as usize, w)
                }
            };
            let start = start.map(|v| v as f32);
            let sky = SkyRun { start, d_col };
            sky.shade(&mut rgb[..g0 * 3], &mut depth[..g0], 0);
            let ground = GroundRun {
                start,
                d_col,
                d_row,
                eye,
            };
            ground.shade(
                &mut rgb[g0 * 3..g1 * 3],
                &mut depth[g0..g1],
                &shadow[g0..g1],
                g0,
            );
            sky.shade(&mut rgb[g1 * 3..], &mut depth[g1..], g1);
        }
    }

    fn draw_box(&mut self, view: &View, geom: &BoxGeom, color: [u8; 3]) {
        let (w, h) = (self.width, self.height);
        let to_light = scale(LIGHT_DIR, -1.0);
        for face in &FACES {
            let n = geom.normals[face.normal];
            let corners = face.corners.map(|k| geom.corners[k]);
            // Back-face culling in the world frame, before any projection.
            if dot(n, sub(corners[0], view.eye)) >= 0.0 {
                continue;
            }
            let mut poly = [ScreenVert::default(); MAX_VERTS];
            let count = clip_project(view, corners, &mut poly);
            let poly = &poly[..count];
            let Some(plane) = DepthPlane::new(poly) else {
                continue;
            };
            let shade = AMBIENT + DIFFUSE * dot(n, to_light).max(0.0);
            let px = color.map(|c| to_u8((c as f64 * shade) as f32));
            let (rgb, depth) = (&mut self.rgb, &mut self.depth);
            rasterize(poly, w, h, |row, x0, x1| {
                let base = row * w;
                let z0 = plane.at(x0, row);
                let cells = depth[base + x0..base + x1].iter_mut();
                let pixels = rgb[(base + x0) * 3..(base + x1) * 3].chunks_exact_mut(3);
                for (k, (d, p)) in cells.zip(pixels).enumerate() {
                    let z = (z0 + plane.a * k as f32).max(plane.min).min(plane.max);
                    if z > *d {
                        *d = z;
                        p.copy_from_slice(&px);
                    }
                }
            });
        }
    }
}

/// Camera basis and the per-pixel ray parametrisation derived from it.
#[derive(Debug, Clone, Copy)]
struct View {
    eye: [f64; 3],
    right: [f64; 3],
    up: [f64; 3],
    forward: [f64; 3],
    /// tan of the half field of view, horizontal and vertical.
    tan_x: f64,
    tan_y: f64,
    width: f64,
    height: f64,
    /// Ray direction through pixel (i, j) is
    /// `d_origin + i * d_col + j * d_row`; its forward component is 1, so the
    /// ray parameter of a hit equals its view depth.
    d_origin: [f64; 3],
    d_col: [f64; 3],
    d_row: [f64; 3],
    ground_visible: bool,
}

impl View {
    fn new(camera: &Camera, width: usize, height: usize) -> Option<View> {
        let finite = camera
            .eye
            .iter()
            .chain(&camera.target)
            .chain(&camera.up)
            .all(|v| v.is_finite() && v.abs() <= MAX_COORD);
        let fov_ok = camera.fov_y > 0.0 && camera.fov_y < std::f64::consts::PI;
        if !finite || !fov_ok || width == 0 || height == 0 {
            return None;
        }
        let forward = normalize(sub(camera.target, camera.eye))?;
        let right = [camera.up, [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]]
            .into_iter()
            .find_map(|up| normalize(cross(forward, up)))?;
        let up = cross(right, forward);
        let tan_y = (camera.fov_y * 0.5).tan();
        let tan_x = tan_y * width as f64 / height as f64;
        let (wf, hf) = (width as f64, height as f64);
        let d_col = scale(right, 2.0 * tan_x / wf);
        let d_row = scale(up, -2.0 * tan_y / hf);
        let d_origin = add(
            forward,
            add(
                scale(right, tan_x * (1.0 / wf - 1.0)),
                scale(up, tan_y * (1.0 - 1.0 / hf)),
            ),
        );
        Some(View {
            eye: camera.eye,
            right,
            up,
            forward,
            tan_x,
            tan_y,
            width: wf,
            height: hf,
            d_origin,
            d_col,
            d_row,
            ground_visible: camera.eye[2] > 1e-6,
        })
    }

    /// World point to clip coordinates: x, y in NDC units times w, and w the
    /// view depth (m).
    fn world_to_clip(&self, p: [f64; 3]) -> ClipVert {
        let r = sub(p, self.eye);
        ClipVert {
            x: dot(r, self.right) / self.tan_x,
            y: dot(r, self.up) / self.tan_y,
            w: dot(r, self.forward),
        }
    }

    /// Clip coordinates (w >= NEAR) to image coordinates, px.
    fn clip_to_screen(&self, c: ClipVert) -> ScreenVert {
        let inv_w = 1.0 / c.w;
        ScreenVert {
            x: (c.x * inv_w + 1.0) * 0.5 * self.width,
            y: (1.0 - c.y * inv_w) * 0.5 * self.height,
            inv_w,
        }
    }
}

#[derive(Debug, Clone, Copy, Default)]
struct ClipVert {
    x: f64,
    y: f64,
    w: f64,
}

impl ClipVert {
    fn lerp(self, o: ClipVert, t: f64) -> ClipVert {
        ClipVert {
            x: self.x + (o.x - self.x) * t,
            y: self.y + (o.y - self.y) * t,
            w: self.w + (o.w - self.w) * t,
        }
    }

    /// Signed distances to the near plane and the four guard-band planes;
    /// all non-negative means inside.
    fn plane_dists(self) -> [f64; 5] {
        let g = GUARD * self.w;
        [
            self.w - NEAR,
            g - self.x,
            g + self.x,
            g - self.y,
            g + self.y,
        ]
    }
}

/// Image position (px) and 1 / view depth (1/m) of a polygon vertex.
#[derive(Debug, Clone, Copy, Default)]
struct ScreenVert {
    x: f64,
    y: f64,
    inv_w: f64,
}

/// Clips a planar convex quad (world frame) against the near and guard-band
/// planes (Sutherland-Hodgman) and projects it; returns the vertex count
/// written to `out` (0 if nothing is left).
fn clip_project(view: &View, quad: [[f64; 3]; 4], out: &mut [ScreenVert; MAX_VERTS]) -> usize {
    let mut a = [ClipVert::default(); MAX_VERTS];
    let mut b = [ClipVert::default(); MAX_VERTS];
    for (dst, p) in a.iter_mut().zip(quad) {
        *dst = view.world_to_clip(p);
    }
    let mut n = 4;
    if !a[..n]
        .iter()
        .all(|v| v.plane_dists().iter().all(|&d| d >= 0.0))
    {
        for plane in 0..5 {
            let mut m = 0;
            for i in 0..n {
                let (p, q) = (a[i], a[(i + 1) % n]);
                let (dp, dq) = (p.plane_dists()[plane], q.plane_dists()[plane]);
                if dp >= 0.0 && m < MAX_VERTS {
                    b[m] = p;
                    m += 1;
                }
                if (dp >= 0.0) != (dq >= 0.0) && m < MAX_VERTS {
                    b[m] = p.lerp(q, dp / (dp - dq));
                    m += 1;
                }
            }
            std::mem::swap(&mut a, &mut b);
            n = m;
            if n < 3 {
                return 0;
            }
        }
    }
    for (dst, &c) in out.iter_mut().zip(&a[..n]) {
        *dst = view.clip_to_screen(c);
    }
    n
}

/// 1 / view depth as an affine function of image position: exact for planar
/// polygons, which is what makes the depth test perspective-correct.
struct DepthPlane {
    /// Change per column (a) and per row (b), and the value at the centre
    /// of pixel (0, 0) (c).
    a: f32,
    b: f32,
    c: f32,
    /// Range over the polygon's vertices; clamping to it stops pixels at the
    /// polygon's rim from extrapolating.
    min: f32,
    max: f32,
}

impl DepthPlane {
    fn new(poly: &[ScreenVert]) -> Option<DepthPlane> {
        let p0 = *poly.first()?;
        // The best-conditioned fan triangle defines the plane.
        let mut best = (0.0f64, 1);
        for k in 1..poly.len().saturating_sub(1) {
            let (p1, p2) = (poly[k], poly[k + 1]);
            let det = (p1.x - p0.x) * (p2.y - p0.y) - (p2.x - p0.x) * (p1.y - p0.y);
            if det.abs() > best.0.abs() {
                best = (det, k);
            }
        }
        let (det, k) = best;
        if det.abs() < 1e-9 {
            return None;
        }
        let (p1, p2) = (poly[k], poly[k + 1]);
        let (dz1, dz2) = (p1.inv_w - p0.inv_w, p2.inv_w - p0.inv_w);
        let a = (dz1 * (p2.y - p0.y) - dz2 * (p1.y - p0.y)) / det;
        let b = (dz2 * (p1.x - p0.x) - dz1 * (p2.x - p0.x)) / det;
        let c = p0.inv_w + a * (0.5 - p0.x) + b * (0.5 - p0.y);
        let (min, max) = poly.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
            (lo.min(v.inv_w), hi.max(v.inv_w))
        });
        Some(DepthPlane {
            a: a as f32,
            b: b as f32,
            c: c as f32,
            min: min as f32,
            max: max as f32,
        })
    }

    fn at(&self, col: usize, row: usize) -> f32 {
        self.c + self.a * col as f32 + self.b * row as f32
    }
}

/// Calls `span(row, x0, x1)` for every image row crossed by the convex
/// polygon with the half-open run of columns `x0..x1` whose pixel centres it
/// covers. Vertices are snapped to 1/16 px and edges evaluated exactly in
/// integers with a top-left style tie rule, so polygons sharing an edge
/// neither overlap nor leave gaps. Either winding is accepted.
fn rasterize(
    poly: &[ScreenVert],
    width: usize,
    height: usize,
    mut span: impl FnMut(usize, usize, usize),
) {
    let n = poly.len();
    if n < 3 {
        return;
    }
    // The clamp only matters for callers outside the guard band; it keeps
    // the edge products far from i64 overflow.
    let snap = |v: f64| (v * SUBPIXEL).clamp(-1e9, 1e9).round() as i64;
    let mut fixed = [(0i64, 0i64); MAX_VERTS];
    for (f, v) in fixed.iter_mut().zip(poly) {
        *f = (snap(v.x), snap(v.y));
    }
    let pts = &mut fixed[..n];
    let area2: i64 = (0..n)
        .map(|i| {
            let (a, b) = (pts[i], pts[(i + 1) % n]);
            a.0 * b.1 - b.0 * a.1
        })
        .sum();
    if area2 == 0 {
        return;
    }
    if area2 < 0 {
        pts.reverse();
    }
    let sub = SUBPIXEL as i64;
    let half = sub / 2;
    let (y_min, y_max) = pts.iter().fold((i64::MAX, i64::MIN), |(lo, hi), p| {
        (lo.min(p.1), hi.max(p.1))
    });
    // Rows whose pixel-centre line y = 16 j + 8 lies within the polygon.
    let row_lo = div_ceil(y_min - half, sub).max(0);
    let row_hi = (y_max - half).div_euclid(sub).min(height as i64 - 1);
    for row in row_lo..=row_hi {
        let yc = row * sub + half;
        let (mut lo, mut hi) = (0i64, width as i64 - 1);
        for i in 0..n {
            let (x0, y0) = pts[i];
            let (x1, y1) = pts[(i + 1) % n];
            let (dx, dy) = (x1 - x0, y1 - y0);
            // Snapping or clipping can merge vertices; such an edge has no
            // side and must not veto the row.
            if dx == 0 && dy == 0 {
                continue;
            }
            // Inside means E = dx (py - y0) - dy (px - x0) >= bias; the bias
            // breaks ties on a shared edge in favour of exactly one side.
            let bias = i64::from(!(dy < 0 || (dy == 0 && dx > 0)));
            let k = dx * (yc - y0);
            if dy == 0 {
                if k < bias {
                    hi = -1;
                }
                continue;
            }
            // By convexity only the edges crossing this row bound its span.
            if yc < y0.min(y1) || yc > y0.max(y1) {
                continue;
            }
            // With px = 16 i + 8: -16 dy i >= bias - k + dy (8 - x0).
            let a = -sub * dy;
            let r = bias - k + dy * (half - x0);
            if a > 0 {
                lo = lo.max(div_ceil(r, a));
            } else {
                hi = hi.min((-r).div_euclid(-a));
            }
        }
        if lo <= hi {
            span(row as usize, lo as usize, hi as usize + 1);
        }
    }
}

/// ceil(a / b) for b > 0.
fn div_ceil(a: i64, b: i64) -> i64 {
    -((-a).div_euclid(b))
}

/// Pixels shaded per block: the per-pixel loops fill fixed-size f32 arrays,
/// free of casts and branches, so that the compiler vectorises them.
const BLOCK: usize = 64;

/// 0, 1, 2, ... as f32, to form column indices without int-to-float casts.
const IOTA: [f32; BLOCK] = {
    let mut a = [0.0; BLOCK];
    let mut i = 0;
    while i < BLOCK {
        a[i] = i as f32;
        i += 1;
    }
    a
};

/// A horizontal run of sky pixels.
struct SkyRun {
    /// Ray direction at column 0 and its change per column.
    start: [f32; 3],
    d_col: [f32; 3],
}

impl SkyRun {
    fn shade(&self, rgb: &mut [u8], depth: &mut [f32], col0: usize) {
        depth.fill(0.0);
        let (s, c) = (self.start, self.d_col);
        let mut mix = [0.0f32; BLOCK];
        for (n, block) in rgb.chunks_mut(3 * BLOCK).enumerate() {
            let base = (col0 + n * BLOCK) as f32;
            for (m, &k) in mix.iter_mut().zip(&IOTA) {
                let i = base + k;
                let d = [s[0] + i * c[0], s[1] + i * c[1], s[2] + i * c[2]];
                let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                let elev = (d[2] / len).clamp(0.0, 1.0);
                // Saturates quickly above the horizon, like a real sky.
                *m = 1.0 - (1.0 - elev) * (1.0 - elev);
            }
            for (p, &m) in block.chunks_exact_mut(3).zip(&mix) {
                for ((out, lo), hi) in p.iter_mut().zip(SKY_HORIZON).zip(SKY_ZENITH) {
                    *out = to_u8(lo + (hi - lo) * m);
                }
            }
        }
    }
}

/// A horizontal run of ground pixels: ray-plane intersection with z = 0,
/// anti-aliased grid lines and checker, shadows, and distance haze.
struct GroundRun {
    /// Ray direction at column 0, its change per column and per row.
    start: [f32; 3],
    d_col: [f32; 3],
    d_row: [f32; 3],
    eye: [f32; 3],
}

impl GroundRun {
    fn shade(&self, rgb: &mut [u8], depth: &mut [f32], shadow: &[u8], col0: usize) {
        let mut bright = [0.0f32; BLOCK];
        let mut haze = [0.0f32; BLOCK];
        let blocks = rgb
            .chunks_mut(3 * BLOCK)
            .zip(depth.chunks_mut(BLOCK))
            .zip(shadow.chunks(BLOCK));
        for (n, ((rgb, depth), shadow)) in blocks.enumerate() {
            let base = (col0 + n * BLOCK) as f32;
            self.shade_block(base, depth, shadow, &mut bright, &mut haze);
            for ((p, &b), &h) in rgb.chunks_exact_mut(3).zip(&bright).zip(&haze) {
                for ((out, g), s) in p.iter_mut().zip(GROUND).zip(SKY_HORIZON) {
                    *out = to_u8(g * b * (1.0 - h) + s * h);
                }
            }
        }
    }

    /// Brightness factor (grid, checker, shadow) and haze fraction of up to
    /// `BLOCK` pixels from column `base`; writes their depth.
    fn shade_block(
        &self,
        base: f32,
        depth: &mut [f32],
        shadow: &[u8],
        bright: &mut [f32; BLOCK],
        haze: &mut [f32; BLOCK],
    ) {
        let inv_spacing = (1.0 / GRID_SPACING) as f32;
        let (s, c, r, e) = (self.start, self.d_col, self.d_row, self.eye);
        let inv_ez = 1.0 / e[2];
        let lanes = depth
            .iter_mut()
            .zip(shadow)
            .zip(bright.iter_mut().zip(haze.iter_mut()))
            .zip(&IOTA);
        for (((z, &shadowed), (b, h)), &k) in lanes {
            let i = base + k;
            let dx = s[0] + i * c[0];
            let dy = s[1] + i * c[1];
            let dz = (s[2] + i * c[2]).min(-1e-12);
            let inv_dz = 1.0 / dz;
            let t = (-e[2] * inv_dz).min(MAX_GROUND_DIST);
            // 1 / view depth = 1/t (the ray's forward component is 1), here
            // without a division.
            *z = (-dz * inv_ez).max(1.0 / MAX_GROUND_DIST);
            let gx = (e[0] + t * dx) * inv_spacing;
            let gy = (e[1] + t * dy) * inv_spacing;
            // Ground footprint of one pixel (grid cells), from the analytic
            // derivative of the hit point along image columns and rows.
            let (kc, kr) = (c[2] * inv_dz, r[2] * inv_dz);
            let ts = t * inv_spacing;
            let wx = ts * ((c[0] - dx * kc).abs() + (r[0] - dx * kr).abs()) + 1e-6;
            let wy = ts * ((c[1] - dy * kc).abs() + (r[1] - dy * kr).abs()) + 1e-6;
            let line = grid_line(gx, wx).max(grid_line(gy, wy));
            // Checker: the sign of a product of two period-2 saw waves.
            let saw = (fract(gx * 0.5) - 0.5) * (fract(gy * 0.5) - 0.5);
            let check = CHECKER * (1.0 - 2.0 * wx.max(wy)).clamp(0.0, 1.0);
            let check = if saw > 0.0 { 1.0 + check } else { 1.0 - check };
            let lit = if shadowed != 0 { SHADOW } else { 1.0 };
            *b = check * (1.0 - LINE_DARK * line) * lit;
            let t2 = t * t;
            *h = t2 / (t2 + HAZE_DIST * HAZE_DIST);
        }
    }
}

/// Coverage (0..=1) of the nearest grid line at coordinate `g` (grid cells)
/// for a pixel footprint `w` (cells). Lines thinner than a pixel are drawn
/// one pixel wide at proportionally lower contrast, which keeps the average
/// brightness right and suppresses moire in the distance.
fn grid_line(g: f32, w: f32) -> f32 {
    let inv_w = 1.0 / w;
    let dist = (g - round(g)).abs();
    let half = LINE_HALF_WIDTH.max(0.5 * w);
    ((half - dist) * inv_w + 0.5).clamp(0.0, 1.0) * (2.0 * LINE_HALF_WIDTH * inv_w).min(1.0)
}

/// Nearest integer (ties to even) for |x| < 2^22, by the float-add trick:
/// unlike `f32::round` it is branch- and call-free, so loops vectorise.
fn round(x: f32) -> f32 {
    const MAGIC: f32 = 12_582_912.0; // 1.5 * 2^23
    (x + MAGIC) - MAGIC
}

/// x - floor(x) in [0, 1] for |x| < 2^22 (see [`round`]).
fn fract(x: f32) -> f32 {
    let f = x - round(x);
    if f < 0.0 {
        f + 1.0
    } else {
        f
    }
}

fn to_u8(v: f32) -> u8 {
    // Adding 2^23 leaves round(v) in the low mantissa bits: a cast-free
    // conversion that vectorises (a saturating `as u8` does not).
    const MAGIC: f32 = 8_388_608.0;
    (((v.clamp(0.0, 255.0)) + MAGIC).to_bits() & 0xff) as u8
}

/// Box corners (world frame, m) and outward face normals (unit, world).
struct BoxGeom {
    /// Corner `k` has local sign `-` or `+` on axis `a` when bit `a` of `k`
    /// is 0 or 1.
    corners: [[f64; 3]; 8],
    /// Indexed by `Face::normal`: -x, +x, -y, +y, -z, +z.
    normals: [[f64; 3]; 6],
}

impl BoxGeom {
    fn new(b: &BoxShape) -> Option<BoxGeom> {
        let values = b
            .center
            .iter()
            .chain(b.rotation.iter().flatten())
            .chain(&b.half_extents);
        // NaN fails the comparison, so this also rejects non-finite values.
        if !values.into_iter().all(|v| v.abs() <= MAX_COORD) {
            return None;
        }
        let axes: [[f64; 3]; 3] = [0, 1, 2].map(|c| [0, 1, 2].map(|r| b.rotation[r][c]));
        let half = b.half_extents.map(f64::abs);
        let corners = std::array::from_fn(|k| {
            let mut p = b.center;
            for (a, axis) in axes.iter().enumerate() {
                let s = if (k >> a) & 1 == 1 { half[a] } else { -half[a] };
                p = add(p, scale(*axis, s));
            }
            p
        });
        // The normal of face +a is axes[a+1] x axes[a+2], flipped for a
        // mirroring rotation so it stays outward. Where a degenerate rotation
        // makes it vanish, the zero normal fails both culling tests.
        let det = dot(axes[0], cross(axes[1], axes[2]));
        let normals = std::array::from_fn(|f| {
            let a = f / 2;
            let sign = (if f % 2 == 1 { 1.0 } else { -1.0 }) * det.signum();
            let n = cross(axes[(a + 1) % 3], axes[(a + 2) % 3]);
            normalize(scale(n, sign)).unwrap_or([0.0; 3])
        });
        Some(BoxGeom { corners, normals })
    }
}

/// A box face: index into `BoxGeom::normals` and its corners in cyclic order.
struct Face {
    normal: usize,
    corners: [usize; 4],
}

const FACES: [Face; 6] = [
    Face {
        normal: 0,
        corners: [0, 2, 6, 4],
    },
    Face {
        normal: 1,
        corners: [1, 3, 7, 5],
    },
    Face {
        normal: 2,
        corners: [0, 1, 5, 4],
    },
    Face {
        normal: 3,
        corners: [2, 3, 7, 6],
    },
    Face {
        normal: 4,
        corners: [0, 1, 3, 2],
    },
    Face {
        normal: 5,
        corners: [4, 5, 7, 6],
    },
];

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// Unit vector along `a`, or `None` if `a` is (nearly) zero or not finite.
fn normalize(a: [f64; 3]) -> Option<[f64; 3]> {
    let n = norm(a);
    (n > 1e-12 && n.is_finite()).then(|| scale(a, 1.0 / n))
}

/// Colours of the robot's boxes: trunk, thigh, shank, foot.
const ROBOT_COLORS: [[u8; 3]; 4] = [
    [214, 120, 40],
    [60, 100, 170],
    [150, 150, 155],
    [40, 40, 45],
];

/// The boxes of `model` placed at the body poses of `data` (after the kinematics of a step),
/// for [`Renderer::render`]. The massless hip links have no box.
pub fn robot_boxes(
    model: &crate::physics::model::Model,
    data: &crate::physics::state::Data,
) -> Vec<BoxShape> {
    let mut boxes = Vec::with_capacity(crate::physics::model::N_BODIES);
    for (b, geometry) in model.geometry.iter().enumerate() {
        let Some((center, size)) = geometry else {
            continue;
        };
        let p = &data.world_placement[b];
        let c = p.point(center);
        let color = if b == 0 {
            ROBOT_COLORS[0]
        } else {
            ROBOT_COLORS[(b - 1) % 4]
        };
        boxes.push(BoxShape {
            center: [c.x, c.y, c.z],
            rotation: [
                [p.rot[(0, 0)], p.rot[(0, 1)], p.rot[(0, 2)]],
                [p.rot[(1, 0)], p.rot[(1, 1)], p.rot[(1, 2)]],
                [p.rot[(2, 0)], p.rot[(2, 1)], p.rot[(2, 2)]],
            ],
            half_extents: [0.5 * size.x, 0.5 * size.y, 0.5 * size.z],
            color,
        });
    }
    boxes
}

#[cfg(test)]
mod tests {
    use super::*;

    const IDENTITY: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

    fn cube(center: [f64; 3], half: f64, color: [u8; 3]) -> BoxShape {
        BoxShape {
            center,
            rotation: IDENTITY,
            half_extents: [half; 3],
            color,
        }
    }

    fn looking(eye: [f64; 3], target: [f64; 3]) -> Camera {
        Camera {
            eye,
            target,
            up: [0.0, 0.0, 1.0],
            fov_y: 50f64.to_radians(),
        }
    }

    fn pixel(r: &Renderer, x: usize, y: usize) -> [u8; 3] {
        let i = (y * r.width() + x) * 3;
        [r.rgb[i], r.rgb[i + 1], r.rgb[i + 2]]
    }

    /// Pixel whose area contains the projection of world point `p`.
    fn pixel_of(r: &Renderer, camera: &Camera, p: [f64; 3]) -> (usize, usize) {
        let [x, y] = camera.project(p, r.width(), r.height()).expect("in front");
        assert!(x >= 0.0 && y >= 0.0 && x < r.width() as f64 && y < r.height() as f64);
        (x as usize, y as usize)
    }

    /// Expected colour of a face with outward normal `n`.
    fn shaded(color: [u8; 3], n: [f64; 3]) -> [u8; 3] {
        let s = AMBIENT + DIFFUSE * dot(n, scale(LIGHT_DIR, -1.0)).max(0.0);
        color.map(|c| to_u8((c as f64 * s) as f32))
    }

    fn brightness(p: [u8; 3]) -> u32 {
        p.iter().map(|&c| u32::from(c)).sum()
    }

    /// Deterministic pseudo-random numbers in [0, 1) (64-bit LCG).
    struct Lcg(u64);

    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn light_dir_is_unit() {
        assert!((norm(LIGHT_DIR) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn box_covers_its_projected_centre_with_shaded_colour_and_ground_elsewhere() {
        let camera = looking([0.0, -3.0, 0.5], [0.0, 0.0, 0.5]);
        let red = cube([0.0, 0.0, 0.5], 0.2, [200, 0, 0]);
        let mut empty = Renderer::new(96, 96).unwrap();
        empty.render(&camera, &[]);
        let mut r = Renderer::new(96, 96).unwrap();
        r.render(&camera, &[red]);
        let (cx, cy) = pixel_of(&r, &camera, red.center);
        assert_eq!((cx, cy), (48, 48));
        // The camera faces the box's -y side, which the light does not reach.
        assert_eq!(pixel(&r, cx, cy), shaded(red.color, [0.0, -1.0, 0.0]));
        assert_eq!(pixel(&r, cx, cy), [70, 0, 0]);
        // Well away from the box and its shadow: the same ground as without it.
        for (x, y) in [(2, 93), (93, 93), (48, 90), (5, 70)] {
            assert!(r.depth[y * 96 + x] > 0.0, "({x}, {y}) is ground");
            assert_eq!(pixel(&r, x, y), pixel(&empty, x, y));
        }
    }

    #[test]
    fn nearer_box_occludes_farther_one_in_either_order() {
        let camera = looking([0.0, -3.0, 0.5], [0.0, 0.0, 0.5]);
        let near = cube([0.0, -1.0, 0.5], 0.1, [200, 0, 0]);
        let far = cube([0.0, 1.0, 0.5], 0.5, [0, 0, 200]);
        let mut r = Renderer::new(96, 96).unwrap();
        let near_first = r.render(&camera, &[near, far]).to_vec();
        let far_first = r.render(&camera, &[far, near]).to_vec();
        assert_eq!(near_first, far_first);
        let (cx, cy) = pixel_of(&r, &camera, near.center);
        assert_eq!(pixel(&r, cx, cy), shaded(near.color, [0.0, -1.0, 0.0]));
        let (fx, fy) = pixel_of(&r, &camera, [0.35, 0.5, 0.5]);
        assert_eq!(pixel(&r, fx, fy), shaded(far.color, [0.0, -1.0, 0.0]));
    }

    #[test]
    fn empty_scene_is_sky_above_the_horizon_and_ground_below() {
        // Level camera: the horizon lies between rows 31 and 32.
        let camera = looking([0.0, 0.0, 1.0], [1.0, 0.0, 1.0]);
        let mut r = Renderer::new(80, 64).unwrap();
        r.render(&camera, &[]);
        for y in 0..64 {
            for x in 0..80 {
                let d = r.depth[y * 80 + x];
                assert_eq!(d > 0.0, y >= 32, "pixel ({x}, {y}) depth {d}");
            }
        }
        for x in 0..80 {
            let [sr, _, sb] = pixel(&r, x, 0);
            assert!(
                sb > sr + 40,
                "sky is blue at the top: {:?}",
                pixel(&r, x, 0)
            );
            let [gr, gg, gb] = pixel(&r, x, 63);
            assert!(
                gr > gb && gg > gb,
                "ground is grey-beige: {:?}",
                pixel(&r, x, 63)
            );
            // The sky gradient: deeper blue towards the zenith.
            assert!(brightness(pixel(&r, x, 0)) < brightness(pixel(&r, x, 30)));
        }
    }

    #[test]
    fn rolled_camera_splits_sky_and_ground_along_the_tilted_horizon() {
        for up in [[0.0, 0.6, 1.0], [0.0, -2.0, 1.0], [0.0, 1.0, 0.0]] {
            let camera = Camera {
                up,
                ..looking([0.0, 0.0, 1.0], [1.0, 0.0, 0.8])
            };
            let mut r = Renderer::new(70, 50).unwrap();
            r.render(&camera, &[]);
            let view = View::new(&camera, 70, 50).unwrap();
            let (mut sky, mut ground) = (0, 0);
            for y in 0..50 {
                for x in 0..70 {
                    let d = add(
                        view.d_origin,
                        add(scale(view.d_col, x as f64), scale(view.d_row, y as f64)),
                    );
                    if d[2].abs() > 1e-9 {
                        let is_ground = r.depth[y * 70 + x] > 0.0;
                        assert_eq!(is_ground, d[2] < 0.0, "up {up:?} pixel ({x}, {y})");
                        if is_ground {
                            ground += 1;
                        } else {
                            sky += 1;
                        }
                    }
                }
            }
            assert!(sky > 100 && ground > 100, "the horizon crosses the image");
        }
    }

    #[test]
    fn shadow_under_a_floating_box_is_darker_than_the_lit_ground() {
        // A box 1 m up whose shadow centre falls on the cell centre g.
        let g = [0.25, 0.25, 0.0];
        let s = 1.0 / -LIGHT_DIR[2];
        let floating = cube(sub(g, scale(LIGHT_DIR, s)), 0.15, [200, 200, 200]);
        assert!((floating.center[2] - 1.0).abs() < 1e-12);
        let camera = Camera::follow(g);
        let mut r = Renderer::new(120, 120).unwrap();
        let mut empty = Renderer::new(120, 120).unwrap();
        r.render(&camera, &[floating]);
        empty.render(&camera, &[]);
        let (x, y) = pixel_of(&r, &camera, g);
        let i = y * 120 + x;
        assert_eq!(r.depth[i], empty.depth[i], "the box does not hide g");
        let dark = brightness(pixel(&r, x, y));
        assert!(dark * 10 < brightness(pixel(&empty, x, y)) * 7);
        let (lx, ly) = pixel_of(&r, &camera, [-0.25, 0.25, 0.0]);
        assert_eq!(pixel(&r, lx, ly), pixel(&empty, lx, ly), "neighbour is lit");
        assert!(dark * 10 < brightness(pixel(&r, lx, ly)) * 7);
    }

    #[test]
    fn box_on_the_ground_touches_its_shadow() {
        // Contact: the pixel just beside a resting foot, on the shadow side,
        // is shadowed; the one on the lit side is not.
        let foot = cube([0.0, 0.0, 0.1], 0.1, [200, 200, 200]);
        let camera = looking([0.0, 0.0, 3.0], [0.0, 0.0, 0.0]);
        let camera = Camera {
            up: [0.0, 1.0, 0.0],
            ..camera
        };
        let mut r = Renderer::new(100, 100).unwrap();
        r.render(&camera, &[foot]);
        let shadow_side = [0.12 * LIGHT_DIR[0].signum(), 0.0, 0.0];
        let (sx, sy) = pixel_of(&r, &camera, shadow_side);
        let (lx, ly) = pixel_of(&r, &camera, scale(shadow_side, -1.0));
        assert_eq!(r.shadow[sy * 100 + sx], 1);
        assert_eq!(r.shadow[ly * 100 + lx], 0);
    }

    #[test]
    fn box_behind_the_camera_draws_nothing() {
        let camera = looking([0.0, 0.0, 1.0], [1.0, 0.0, 1.0]);
        let behind = [
            cube([-2.0, 0.0, 1.0], 0.2, [200, 0, 0]),
            cube([-0.5, 0.3, 0.6], 0.3, [0, 200, 0]),
        ];
        let mut r = Renderer::new(64, 64).unwrap();
        let with = r.render(&camera, &behind).to_vec();
        assert_eq!(with, r.render(&camera, &[]));
    }

    #[test]
    fn wall_from_behind_to_in_front_of_the_camera_is_clipped_correctly() {
        // A wall at x = 0.4 from y = -10 (behind) to y = 10, seen looking
        // along +y: it must fill the right half of the centre row exactly.
        let camera = looking([0.0, 0.0, 0.5], [0.0, 1.0, 0.5]);
        let wall = BoxShape {
            center: [0.45, 0.0, 0.5],
            rotation: IDENTITY,
            half_extents: [0.05, 10.0, 2.0],
            color: [0, 200, 0],
        };
        let mut r = Renderer::new(64, 64).unwrap();
        r.render(&camera, &[wall]);
        let green = shaded(wall.color, [-1.0, 0.0, 0.0]);
        for x in 0..64 {
            let p = pixel(&r, x, 32);
            if x >= 36 {
                assert_eq!(p, green, "column {x}");
            } else if x < 31 {
                assert!(p[0] > 0, "column {x} is background: {p:?}");
            }
        }
    }

    #[test]
    fn cameras_close_to_or_inside_boxes_never_panic_or_produce_non_finite_depth() {
        let mut rng = Lcg(7);
        let mut r = Renderer::new(48, 40).unwrap();
        for _ in 0..300 {
            let mut p = || [0, 1, 2].map(|_| rng.next() * 2.0 - 1.0);
            let (eye, dir, centre) = (p(), p(), p());
            let camera = looking(eye, add(eye, dir));
            let boxes: Vec<BoxShape> = (0..4)
                .map(|k| BoxShape {
                    center: add(eye, scale(centre, 0.3 * k as f64)),
                    rotation: IDENTITY,
                    half_extents: [0.01, 0.3, 2.0].map(|h| h * (k + 1) as f64),
                    color: [100, 150, 200],
                })
                .collect();
            r.render(&camera, &boxes);
            assert!(r.depth.iter().all(|d| d.is_finite() && *d >= 0.0));
        }
    }

    #[test]
    fn non_finite_and_huge_boxes_are_skipped() {
        let camera = Camera::follow([0.0, 0.0, 0.5]);
        let good = cube([0.0, 0.0, 0.5], 0.2, [200, 100, 0]);
        let mut nan_center = good;
        nan_center.center[1] = f64::NAN;
        let mut inf_extent = good;
        inf_extent.half_extents[2] = f64::INFINITY;
        let mut nan_rotation = good;
        nan_rotation.rotation[1][2] = f64::NAN;
        let mut huge = good;
        huge.center[0] = 1e300;
        let mut r = Renderer::new(64, 64).unwrap();
        let only_good = r.render(&camera, &[good]).to_vec();
        let bad = [nan_center, good, inf_extent, nan_rotation, huge];
        assert_eq!(r.render(&camera, &bad), only_good);
    }

    #[test]
    fn degenerate_cameras_give_a_uniform_frame() {
        let mut r = Renderer::new(32, 32).unwrap();
        let boxes = [cube([0.0, 0.0, 0.5], 0.2, [200, 100, 0])];
        let same_point = looking([1.0, 1.0, 1.0], [1.0, 1.0, 1.0]);
        let nan_fov = Camera {
            fov_y: f64::NAN,
            ..Camera::follow([0.0; 3])
        };
        let wide = Camera {
            fov_y: std::f64::consts::PI,
            ..Camera::follow([0.0; 3])
        };
        for camera in [same_point, nan_fov, wide] {
            let frame = r.render(&camera, &boxes);
            assert!(frame.chunks_exact(3).all(|p| p == frame[..3].to_vec()));
            assert!(camera.project([0.0; 3], 32, 32).is_none());
        }
        // An up vector along the view direction falls back to world +z.
        let straight = Camera {
            up: [1.0, 0.0, 0.0],
            ..looking([0.0, 0.0, 1.0], [1.0, 0.0, 1.0])
        };
        let level = looking([0.0, 0.0, 1.0], [1.0, 0.0, 1.0]);
        assert_eq!(
            r.render(&straight, &boxes).to_vec(),
            r.render(&level, &boxes)
        );
    }

    #[test]
    fn ground_is_one_sided() {
        let camera = looking([0.0, 0.0, -1.0], [1.0, 0.0, -1.5]);
        let mut r = Renderer::new(32, 32).unwrap();
        r.render(&camera, &[cube([0.0, 0.0, 0.5], 0.2, [200, 100, 0])]);
        assert!(r.depth.iter().all(|&d| d == 0.0));
    }

    #[test]
    fn buffer_has_height_times_width_times_three_bytes() {
        let mut r = Renderer::new(64, 32).unwrap();
        assert_eq!((r.width(), r.height()), (64, 32));
        let frame = r.render(&Camera::follow([0.0; 3]), &[]);
        assert_eq!(frame.len(), 32 * 64 * 3);
    }

    #[test]
    fn sizes_outside_the_range_are_rejected_with_the_parameter_named() {
        let err = Renderer::new(15, 100).err().unwrap();
        assert_eq!(
            err,
            RenderError::SizeOutOfRange {
                parameter: "width",
                value: 15
            }
        );
        let text = err.to_string();
        assert!(
            text.contains("width") && text.contains("16..=4096"),
            "{text}"
        );
        let err = Renderer::new(16, 4097).err().unwrap();
        assert!(err.to_string().starts_with("height = 4097"), "{err}");
        assert!(Renderer::new(MAX_SIZE, MIN_SIZE).is_ok());
    }

    #[test]
    fn rendering_is_deterministic() {
        let camera = Camera::follow([0.1, -0.2, 0.5]);
        let boxes: Vec<BoxShape> = (0..17)
            .map(|k| {
                let a = k as f64 * 0.4;
                let (s, c) = a.sin_cos();
                BoxShape {
                    center: [0.3 * c, 0.3 * s, 0.1 + 0.03 * k as f64],
                    rotation: [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
                    half_extents: [0.1, 0.05, 0.08],
                    color: [(k * 15) as u8, 100, 200],
                }
            })
            .collect();
        let mut r = Renderer::new(100, 80).unwrap();
        let first = r.render(&camera, &boxes).to_vec();
        r.render(&Camera::follow([3.0, 0.0, 0.0]), &boxes[..3]);
        assert_eq!(r.render(&camera, &boxes), first);
        let mut fresh = Renderer::new(100, 80).unwrap();
        assert_eq!(fresh.render(&camera, &boxes), first);
    }

    #[test]
    fn follow_camera_centres_its_target() {
        let target = [1.0, 2.0, 0.5];
        let camera = Camera::follow(target);
        let offset = sub(camera.eye, target);
        assert!(offset
            .iter()
            .zip(Camera::FOLLOW_OFFSET)
            .all(|(a, b)| (a - b).abs() < 1e-12));
        let [x, y] = camera.project(target, 480, 360).unwrap();
        assert!((x - 240.0).abs() < 1e-9 && (y - 180.0).abs() < 1e-9);
        assert!(camera.project(camera.eye, 480, 360).is_none());
    }

    #[test]
    fn fan_triangles_cover_their_polygon_exactly_once() {
        let mut rng = Lcg(3);
        let mut covered = 0;
        for _ in 0..200 {
            // A random convex hexagon: points on a circle in angle order.
            let (cx, cy, radius) = (rng.next() * 32.0, rng.next() * 32.0, rng.next() * 30.0);
            let mut angles = [0.0; 6].map(|_| rng.next() * std::f64::consts::TAU);
            angles.sort_by(f64::total_cmp);
            let hexagon = angles.map(|a| ScreenVert {
                x: cx + radius * a.cos(),
                y: cy + radius * a.sin(),
                inv_w: 1.0,
            });
            let mut whole = [0u8; 32 * 32];
            rasterize(&hexagon, 32, 32, |row, x0, x1| {
                whole[row * 32 + x0..row * 32 + x1].fill(1);
            });
            let mut count = [0u8; 32 * 32];
            for k in 1..5 {
                let tri = [hexagon[0], hexagon[k], hexagon[k + 1]];
                rasterize(&tri, 32, 32, |row, x0, x1| {
                    for n in &mut count[row * 32 + x0..row * 32 + x1] {
                        *n += 1;
                    }
                });
            }
            assert_eq!(count, whole, "no gaps, no double cover");
            covered += whole.iter().filter(|&&n| n == 1).count();
        }
        assert!(covered > 20_000, "the polygons are not mostly empty");
    }
}
