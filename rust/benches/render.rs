//! Frame time of the software renderer at 480 x 480 px: a mock quadruped
//! (trunk and 16 leg links, 17 boxes) and, for reference, the empty scene
//! (sky and ground only), on the plane z = 0 and on the environments' default
//! 40 m x 20 m, 5 cm height fields (rough 2 cm RMS, a 0.1 rad slope).
//! Frames/s = 1 / reported time.

use criterion::{criterion_group, criterion_main, Criterion};
use quadgait::physics::terrain::{GridExtent, TerrainSpec};
use quadgait::render::{BoxShape, Camera, Renderer};
use std::hint::black_box;

/// Trunk (centre at z = 0.5 m) plus four legs of four links, world frame, m;
/// the thighs and shanks are tilted so the faces are not axis-aligned.
fn quadruped() -> Vec<BoxShape> {
    let (s, c) = 0.3f64.sin_cos();
    let tilt = [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]];
    let identity = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut boxes = vec![BoxShape {
        center: [0.0, 0.0, 0.5],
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
        let mut top = 0.425;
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
    boxes
}

fn bench_render(c: &mut Criterion) {
    let mut renderer = Renderer::new(480, 480).expect("480 is a valid size");
    let boxes = quadruped();
    let camera = Camera::follow([0.0, 0.0, 0.5]);
    c.bench_function("render_480x480_quadruped_17_boxes", |b| {
        b.iter(|| renderer.render(black_box(&camera), black_box(&boxes))[0])
    });
    c.bench_function("render_480x480_empty_scene", |b| {
        b.iter(|| renderer.render(black_box(&camera), black_box(&[]))[0])
    });
    let extent = GridExtent::default();
    let fields = [
        (
            "rough_2cm",
            TerrainSpec::Rough {
                rms: 0.02,
                correlation: 0.3,
                seed: 1,
            },
        ),
        (
            "slope_0.1rad",
            TerrainSpec::Slope {
                angle: 0.1,
                start: -5.0,
            },
        ),
    ];
    for (name, spec) in fields {
        let terrain = spec.build(&extent).expect("a valid terrain");
        // The mock robot stands at z = 0; lift it and the camera onto the local ground.
        let lift = terrain.height(0.0, 0.0);
        let lifted: Vec<BoxShape> = boxes
            .iter()
            .map(|b| BoxShape {
                center: [b.center[0], b.center[1], b.center[2] + lift],
                ..*b
            })
            .collect();
        let camera = Camera::follow([0.0, 0.0, 0.5 + lift]);
        c.bench_function(&format!("render_480x480_quadruped_17_boxes_{name}"), |b| {
            b.iter(|| renderer.render_on(black_box(&camera), black_box(&lifted), &terrain)[0])
        });
    }
}

criterion_group!(benches, bench_render);
criterion_main!(benches);
