//! Height-field generators and interpolation (`physics::terrain`): exact planes and treads,
//! C¹ continuity, the rough field's RMS and correlation length, the block bound, refusals.
use std::sync::Arc;

use quadgait::physics::terrain::{GridExtent, HeightField, Terrain, TerrainSpec};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn field(spec: TerrainSpec, extent: &GridExtent) -> Arc<HeightField> {
    match spec.build(extent).unwrap() {
        Terrain::Field(f) => f,
        Terrain::Plane => panic!("expected a height field"),
    }
}

/// The B-spline reproduces linear data, so a slope is an exact inclined plane (to
/// rounding) more than 1.5 Δ past its start.
#[test]
fn slope_is_an_exact_plane() {
    let e = GridExtent::default();
    let angle = 0.3f64;
    let f = field(TerrainSpec::Slope { angle, start: 0.0 }, &e);
    for k in 0..200 {
        let (x, y) = (0.2 + 0.137 * k as f64, -3.0 + 0.031 * k as f64);
        let s = f.surface(x, y);
        assert!((s.height - angle.tan() * x).abs() < 1e-12 * (1.0 + x));
        assert!((s.dx - angle.tan()).abs() < 1e-12 && s.dy.abs() < 1e-12);
    }
}

/// C¹: across a cell edge the gradient changes by at most `2 δ max|h''|`, with
/// `|h''| ≤ 4 max|h| / Δ²` (the second difference of the samples), while a bilinear patch
/// would jump by O(max|h| / Δ).
#[test]
fn rough_surface_gradient_is_continuous_across_cell_edges() {
    let e = GridExtent::default();
    let rms = 0.05;
    let f = field(
        TerrainSpec::Rough {
            rms,
            correlation: 0.3,
            seed: 7,
        },
        &e,
    );
    let hmax = f.max_height().max(5.0 * rms);
    let delta = 1e-7;
    let bound = 2.0 * delta * 4.0 * hmax / (e.spacing * e.spacing) * 2.0;
    for k in 0..100 {
        // Cell edges of the stencil lie half-way between samples.
        let x = e.x[0] + (100.5 + k as f64) * e.spacing;
        let y = 0.37 * k as f64 - 9.0;
        let (a, b) = (f.surface(x - delta, y), f.surface(x + delta, y));
        assert!((a.dx - b.dx).abs() <= bound && (a.dy - b.dy).abs() <= bound);
        assert!((a.height - b.height).abs() <= 2.0 * delta * (a.dx.abs() + 1.0));
    }
}

/// RMS height and correlation length of the interpolated rough surface. For a Gaussian
/// autocorrelation `σ² exp(−r²/ℓ²)` the sample variance over an area A has relative
/// standard deviation `√(π ℓ² / A)` (≈ 1.9 % here, so ≈ 0.9 % on the RMS) and the sample
/// correlation at a lag a standard deviation of about the same size; the B-spline removes
/// < 1 % of the variance at ℓ = 6 Δ. Tolerances: 4 standard deviations plus 1 %.
#[test]
fn rough_surface_has_the_requested_rms_and_correlation_length() {
    let e = GridExtent::default();
    let (rms, ell) = (0.04, 0.3);
    let area = (e.x[1] - e.x[0]) * (e.y[1] - e.y[0]);
    let rel = (std::f64::consts::PI * ell * ell / area).sqrt();
    let f = field(
        TerrainSpec::Rough {
            rms,
            correlation: ell,
            seed: 3,
        },
        &e,
    );
    let step = 0.1; // 1/3 ℓ: samples of the interpolated surface.
    let lag = (ell / step).round() as usize;
    let (nx, ny) = (399, 199);
    let h: Vec<f64> = (0..ny)
        .flat_map(|j| (0..nx).map(move |i| (i, j)))
        .map(|(i, j)| f.height(-4.9 + i as f64 * step, -9.9 + j as f64 * step))
        .collect();
    let mean = h.iter().sum::<f64>() / h.len() as f64;
    let var = h.iter().map(|z| (z - mean).powi(2)).sum::<f64>() / h.len() as f64;
    let got = var.sqrt();
    assert!(
        (got - rms).abs() <= (2.0 * rel + 0.01) * rms,
        "RMS {got} vs {rms} (rel sd of the RMS {:.4})",
        rel / 2.0
    );
    let mut c = 0.0;
    for j in 0..ny {
        for i in 0..nx - lag {
            c += (h[j * nx + i] - mean) * (h[j * nx + i + lag] - mean);
        }
    }
    let rho = c / ((ny * (nx - lag)) as f64 * var);
    println!("RMS {got:.5} (asked {rms}), rho(l) {rho:.4} (1/e = 0.3679), rel {rel:.4}");
    let expected = (-1.0f64).exp();
    assert!(
        (rho - expected).abs() <= 4.0 * rel + 0.01,
        "ρ(ℓ) = {rho} vs 1/e"
    );
    // Same seed, same bits; another seed, another field.
    let again = field(
        TerrainSpec::Rough {
            rms,
            correlation: ell,
            seed: 3,
        },
        &e,
    );
    assert_eq!(
        again.height(1.234, 0.5).to_bits(),
        f.height(1.234, 0.5).to_bits()
    );
    let other = field(
        TerrainSpec::Rough {
            rms,
            correlation: ell,
            seed: 4,
        },
        &e,
    );
    assert_ne!(other.height(1.234, 0.5), f.height(1.234, 0.5));
}

/// The block bound never lies below the surface (else a touching point would be missed),
/// inside and outside the grid.
#[test]
fn local_max_height_bounds_the_surface() {
    let e = GridExtent::default();
    let f = field(
        TerrainSpec::Rough {
            rms: 0.05,
            correlation: 0.2,
            seed: 9,
        },
        &e,
    );
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..100_000 {
        let x = rng.random_range(-6.0..36.0);
        let y = rng.random_range(-11.0..11.0);
        assert!(f.height(x, y) <= f.local_max_height(x, y), "({x}, {y})");
    }
}

/// Steps: exact tread heights away from the risers, and no dip anywhere (the B-spline's
/// weights are non-negative: the profile is non-decreasing for a rising staircase).
#[test]
fn steps_have_exact_treads_and_no_overshoot() {
    let e = GridExtent::default();
    let (height, run, start) = (0.05, 0.4, 1.0);
    let f = field(TerrainSpec::Steps { height, run, start }, &e);
    for k in 0..10 {
        let x = start + (k as f64 + 0.5) * run;
        assert!((f.height(x, 0.3) - height * (k + 1) as f64).abs() < 1e-12);
    }
    let mut last = f.height(0.0, 0.0);
    assert!(last.abs() < 1e-15);
    for k in 0..5000 {
        let h = f.height(k as f64 * 1e-3, 0.0);
        assert!(h >= last - 1e-15, "dip at x = {}", k as f64 * 1e-3);
        last = h;
    }
}

#[test]
fn bad_parameters_are_refused_with_their_range() {
    let e = GridExtent::default();
    let bad = [
        TerrainSpec::Rough {
            rms: 0.5,
            correlation: 0.3,
            seed: 0,
        },
        TerrainSpec::Rough {
            rms: 0.01,
            correlation: 0.1,
            seed: 0,
        },
        TerrainSpec::Slope {
            angle: 1.0,
            start: 0.0,
        },
        TerrainSpec::Steps {
            height: 0.1,
            run: f64::NAN,
            start: 0.0,
        },
    ];
    for (spec, name) in bad.iter().zip([
        "terrain_rms",
        "terrain_correlation",
        "terrain_angle",
        "terrain_step_run",
    ]) {
        let msg = spec.build(&e).unwrap_err().to_string();
        assert!(msg.contains(name), "{msg}");
    }
    let huge = GridExtent {
        spacing: 0.001,
        ..e
    };
    assert!(TerrainSpec::Flat.build(&huge).is_err());
}
