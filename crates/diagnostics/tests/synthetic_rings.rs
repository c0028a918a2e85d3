//! Diagnostics on synthetic rings whose answer is known.
use diagnostics::{profile, ring, stats};
use sph_core::Vector;
use std::f64::consts::PI;

/// A Gaussian ring Σ(R) = Σ₀ exp(−(R − R₀)²/2w²) laid on a fine polar lattice: each lattice
/// cell (dR × dφ) carries the mass Σ(R) R dR dφ, so the binned profile must return Σ(R) at
/// the bin centres to the accuracy of the midpoint rule, O((bin/w)²) ≈ 1e-3 here.
fn gaussian_ring(sigma0: f64, r0: f64, w: f64) -> (Vec<Vector<2>>, Vec<f64>) {
    let (nr, nphi) = (4000, 64);
    let (lo, hi) = (r0 - 5.0 * w, r0 + 5.0 * w);
    let dr = (hi - lo) / nr as f64;
    let dphi = 2.0 * PI / nphi as f64;
    let (mut pos, mut mass) = (Vec::new(), Vec::new());
    for i in 0..nr {
        let r = lo + (i as f64 + 0.5) * dr;
        let s = sigma0 * (-(r - r0).powi(2) / (2.0 * w * w)).exp();
        for k in 0..nphi {
            let phi = k as f64 * dphi;
            pos.push(Vector::<2>::new(r * phi.cos(), r * phi.sin()));
            mass.push(s * r * dr * dphi);
        }
    }
    (pos, mass)
}

#[test]
fn gaussian_ring_profile_peak_and_variance() {
    let (r0, w) = (10.0, 1.0);
    let (pos, mass) = gaussian_ring(2.0, r0, w);
    let p = profile::surface_density(&pos, &mass, 5.0, 15.0, 100);
    for (rc, s) in p.centres().iter().zip(&p.sigma) {
        let exact = 2.0 * (-(rc - r0).powi(2) / (2.0 * w * w)).exp();
        assert!(
            (s - exact).abs() < 2e-3 * 2.0,
            "Σ({rc}) = {s}, exact {exact}"
        );
    }
    assert!((p.maximum() - 2.0).abs() < 2e-3 * 2.0);
    // Mass-weighted variance of R: for Σ ∝ exp(−x²/2w²) weighted by R = R₀ + x the exact
    // variance is w² (1 − w²/R₀²) = 0.99 (5w truncation changes it by < 1e-5).
    let (mean, var) = ring::radial_moments(&pos, &mass);
    assert!((mean - (r0 + w * w / r0)).abs() < 1e-4, "mean {mean}");
    assert!(
        (var - w * w * (1.0 - w * w / (r0 * r0))).abs() < 1e-4,
        "variance {var}"
    );
}

#[test]
fn delta_sigma_and_trend() {
    assert!((ring::delta_sigma_percent(2.0, 1.9) - 5.0).abs() < 1e-12);
    // Σ_max(t) = 1 − 0.001 t plus an oscillation with zero mean over whole periods: the
    // trend recovers the 10 % fall over t = 100 to the accuracy of the fit (< 0.2 %).
    let t: Vec<f64> = (0..=1000).map(|k| k as f64 * 0.1).collect();
    let y: Vec<f64> = t
        .iter()
        .map(|t| 1.0 - 0.001 * t + 0.01 * (2.0 * PI * t / 10.0).sin())
        .collect();
    let d = ring::delta_sigma_trend_percent(&t, &y);
    assert!((d - 10.0).abs() < 0.2, "trend δΣ = {d}");
    assert!((ring::effective_viscosity(1.0, 1.6, 10.0) - 0.01).abs() < 1e-15);
}

#[test]
fn summary_statistics() {
    let s = stats::summarise(&[0.0, 0.1, 0.4, 0.7, 0.8], 0.3, 0.6);
    assert!((s.mean - 0.4).abs() < 1e-12);
    assert_eq!(s.median, 0.4);
    assert!((s.fraction_above_low - 0.6).abs() < 1e-12);
    assert!((s.fraction_above_high - 0.4).abs() < 1e-12);
}

/// SPH interpolation reproduces a uniform surface density inside a lattice (away from its
/// edges) to the kernel's summation error, well under 1 % for ~50 neighbours.
#[test]
fn interpolated_surface_density_of_a_uniform_lattice() {
    use diagnostics::map::{Grid, surface_density_grid};
    let (n, side) = (80usize, 4.0);
    let dx = side / n as f64;
    let mut pos = Vec::new();
    for i in 0..n {
        for j in 0..n {
            pos.push(Vector::<2>::new(
                (i as f64 + 0.5) * dx,
                (j as f64 + 0.5) * dx,
            ));
        }
    }
    let sigma = 3.0;
    let m = vec![sigma * dx * dx; pos.len()];
    // 50 neighbours in π (2h)²: h = sqrt(50/π) dx / 2.
    let h = vec![(50.0 / PI).sqrt() * dx / 2.0; pos.len()];
    let g = surface_density_grid(
        sph_core::Kernel::CubicSpline,
        &pos,
        &m,
        &h,
        Grid {
            x: [1.0, 3.0],
            y: [1.0, 3.0],
            nx: 10,
            ny: 10,
            value: Vec::new(),
        },
    );
    for v in &g.value {
        assert!((v / sigma - 1.0).abs() < 0.01, "Σ = {v}");
    }
}
