//! Renders N frames of `benches/render.rs`'s scene (a 17-box mock quadruped from the follow
//! camera, 480 x 480 px) on one ground; with `valgrind --tool=callgrind
//! --toggle-collect='*render_on*'` it counts the instructions per frame of the plane vs a
//! height field independently of machine noise. Usage: `render_loop {plane|rough|slope} N`
//! (rough: RMS 2 cm, correlation 0.3 m; slope: 0.1 rad from x = -5 m; default 40 m x 20 m,
//! 5 cm grid).

use quadgait::physics::terrain::{GridExtent, TerrainSpec};
use quadgait::render::{BoxShape, Camera, Renderer};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let spec = match args.get(1).map(String::as_str) {
        Some("rough") => TerrainSpec::Rough {
            rms: 0.02,
            correlation: 0.3,
            seed: 1,
        },
        Some("slope") => TerrainSpec::Slope {
            angle: 0.1,
            start: -5.0,
        },
        _ => TerrainSpec::Flat,
    };
    let frames: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(10);
    let terrain = spec.build(&GridExtent::default()).expect("valid terrain");
    let lift = terrain.height(0.0, 0.0);
    let (s, c) = 0.3f64.sin_cos();
    let tilt = [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]];
    let identity = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut boxes = vec![BoxShape {
        center: [0.0, 0.0, 0.5 + lift],
        rotation: identity,
        half_extents: [0.6, 0.3, 0.075],
        color: [220, 120, 40],
    }];
    let links = [
        (identity, 0.06, 0.03),
        (tilt, 0.04, 0.08),
        (tilt, 0.03, 0.08),
        (identity, 0.045, 0.0225),
    ];
    for (x, y) in [(0.45, 0.3), (0.45, -0.3), (-0.45, 0.3), (-0.45, -0.3)] {
        let mut top = 0.425 + lift;
        for (rotation, half_width, half_height) in links {
            boxes.push(BoxShape {
                center: [x, y, top - half_height],
                rotation,
                half_extents: [half_width, half_width, half_height],
                color: [90, 120, 200],
            });
            top -= 2.0 * half_height;
        }
    }
    let camera = Camera::follow([0.0, 0.0, 0.5 + lift]);
    let mut renderer = Renderer::new(480, 480).expect("valid size");
    let mut checksum = 0u64;
    for _ in 0..frames {
        let frame = renderer.render_on(&camera, &boxes, &terrain);
        checksum = frame.iter().fold(checksum, |h, &b| {
            h.wrapping_mul(31).wrapping_add(u64::from(b))
        });
    }
    println!("{frames} frames, checksum {checksum:016x}");
}
