//! Headless software renderer: oriented boxes (the robot), the ground (the
//! plane z = 0 or a height field, see [`Renderer::render_on`]) with a grid, a
//! faint checker and drop shadows, and a sky gradient, rasterised on the CPU
//! into an RGB byte buffer. No GPU, display or OpenGL.
//!
//! Conventions: the world frame is right-handed with z up, lengths in metres,
//! angles in radians. Images are row-major RGB8 (3 bytes per pixel), row 0 at
//! the top, column 0 at the left; pixel (column `i`, row `j`) has its centre at
//! image coordinates (`i + 0.5`, `j + 0.5`) px.

//!
//! Split by idea: `camera` (the pinhole camera, view transforms and
//! clipping), `raster` (scan conversion and shading), [`scene`] (box
//! geometry and the robot's boxes), [`terrain`] (the height-field mesh, its
//! shading and the shadow map); the public items are re-exported here.

mod camera;
mod raster;
pub mod scene;
pub mod terrain;
#[cfg(test)]
mod terrain_tests;
#[cfg(test)]
mod tests;

pub use camera::Camera;
pub use scene::robot_boxes;

use crate::math::{add, cross, dot, normalize, scale, sub};
use crate::physics::model::Model;
use crate::physics::state::Data;
use crate::physics::terrain::Terrain;
use camera::*;
use raster::*;
use scene::*;
use std::fmt;
use terrain::{GroundAttr, MeshVert, ShadowMap};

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

/// Software renderer owning its frame buffers. The buffers are allocated in
/// [`Renderer::new`] (those of the height-field ground at its first frame)
/// and reused, so rendering does not allocate.
pub struct Renderer {
    width: usize,
    height: usize,
    /// Row-major RGB8 frame, `height * width * 3` bytes.
    rgb: Vec<u8>,
    /// Per-pixel 1 / view depth (1/m); larger is nearer, 0 is the sky.
    depth: Vec<f32>,
    /// Per-pixel flag: the ground seen here is in a drop shadow (plane only).
    shadow: Vec<u8>,
    /// Per-pixel height-field shading attributes (empty until needed).
    ground_attr: GroundAttr,
    /// The boxes' depth map from the sun, for shadows on a height field.
    shadow_map: ShadowMap,
    /// One clipmap level's vertices, reused.
    mesh: Vec<MeshVert>,
    /// The robot's boxes for [`Renderer::render_model`], reused.
    boxes: Vec<BoxShape>,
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
            ground_attr: GroundAttr::default(),
            shadow_map: ShadowMap::new(0),
            mesh: Vec::new(),
            boxes: Vec::new(),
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

    /// Renders `boxes` (world frame) on `terrain` as seen by `camera`: for
    /// [`Terrain::Plane`] exactly [`Renderer::render`]; for a
    /// [`Terrain::Field`] the surface `z = h(x, y)` (the contact model's
    /// C1 B-spline) as a shaded mesh around the view (see [`terrain`]),
    /// to about 50 m, with the same grid, checker, haze and drop shadows and
    /// relief lighting from the surface normal; boxes are depth-tested
    /// against it. Non-finite boxes and degenerate cameras as in
    /// [`Renderer::render`]; the surface is one-sided (seen from below,
    /// only the sky is drawn).
    pub fn render_on(&mut self, camera: &Camera, boxes: &[BoxShape], terrain: &Terrain) -> &[u8] {
        match terrain {
            Terrain::Plane => self.render(camera, boxes),
            Terrain::Field(field) => self.render_field(camera, boxes, field),
        }
    }

    /// Renders the robot of `model` at the body poses of `data` (after the
    /// kinematics of a step) on `model.terrain`, as seen by `camera`: the
    /// one call an environment's `render` needs ([`robot_boxes`] and
    /// [`Renderer::render_on`]).
    pub fn render_model(&mut self, camera: &Camera, model: &Model, data: &Data) -> &[u8] {
        let mut boxes = std::mem::take(&mut self.boxes);
        scene::fill_robot_boxes(model, data, &mut boxes);
        self.render_on(camera, &boxes, &model.terrain);
        self.boxes = boxes;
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
