//! Ring spreading (Cartwright & Stamatellos 2010, Sect. 6.1; Lynden-Bell & Pringle 1974).
//!
//! - δΣ(%) = 100 (Σ_max(0) − Σ_max(t_end)) / Σ_max(0), the paper's measure;
//! - δΣ_trend(%): the same from a least-squares straight line Σ_max(t) ≈ a + b t, i.e.
//!   −100 b t_end / a, less sensitive to the oscillation of Σ_max the paper reports;
//! - the mass-weighted radial variance s²(t) = Σ m (R − R̄)² / Σ m, which needs no bins.
//!   A narrow ring (width ≪ R) spreads like a diffusion with coefficient 3ν
//!   (∂Σ/∂t ≈ 3ν ∂²Σ/∂R²), so s² grows as 6νt and ν_eff = Δs²/(6t).

use crate::profile::cylindrical_radius;
use sph_core::Vector;

/// Percentage fall of the peak surface density.
pub fn delta_sigma_percent(sigma_max_start: f64, sigma_max_end: f64) -> f64 {
    100.0 * (sigma_max_start - sigma_max_end) / sigma_max_start
}

/// Least-squares line y ≈ a + b t; returns (a, b).
pub fn linear_fit(t: &[f64], y: &[f64]) -> (f64, f64) {
    let n = t.len() as f64;
    let tm = t.iter().sum::<f64>() / n;
    let ym = y.iter().sum::<f64>() / n;
    let mut stt = 0.0;
    let mut sty = 0.0;
    for (ti, yi) in t.iter().zip(y) {
        stt += (ti - tm) * (ti - tm);
        sty += (ti - tm) * (yi - ym);
    }
    let b = if stt > 0.0 { sty / stt } else { 0.0 };
    (ym - b * tm, b)
}

/// δΣ(%) from the linear trend of Σ_max(t) over the whole series.
pub fn delta_sigma_trend_percent(t: &[f64], sigma_max: &[f64]) -> f64 {
    let (a, b) = linear_fit(t, sigma_max);
    let t_end = *t.last().unwrap_or(&0.0);
    -100.0 * b * (t_end - t[0]) / (a + b * t[0])
}

/// Mass-weighted mean and variance of the cylindrical radius.
pub fn radial_moments<const D: usize>(position: &[Vector<D>], mass: &[f64]) -> (f64, f64) {
    let mtot: f64 = mass.iter().sum();
    let mean = position
        .iter()
        .zip(mass)
        .map(|(x, m)| m * cylindrical_radius(x))
        .sum::<f64>()
        / mtot;
    let var = position
        .iter()
        .zip(mass)
        .map(|(x, m)| m * (cylindrical_radius(x) - mean).powi(2))
        .sum::<f64>()
        / mtot;
    (mean, var)
}

/// Effective kinematic viscosity of a narrow spreading ring, ν = Δs²/(6Δt).
pub fn effective_viscosity(variance_start: f64, variance_end: f64, duration: f64) -> f64 {
    (variance_end - variance_start) / (6.0 * duration)
}

/// The constant K of the AV's effective viscosity ν = α c h / K (Murray 1996; Artymowicz &
/// Lubow 1994): K = α c h / ν_eff for an AV multiplier α, sound speed c and smoothing length
/// h. Murray's continuum limit gives K = 8 in 2D (and 10 in 3D) for the M4 kernel with AV on
/// every pair and β = 0; AV only between approaching pairs, or a switch that lowers α,
/// raises it. Any consistent units.
pub fn viscosity_constant(alpha: f64, sound_speed: f64, smoothing_length: f64, nu: f64) -> f64 {
    alpha * sound_speed * smoothing_length / nu
}

/// The Shakura-Sunyaev α of a kinematic viscosity ν in gas of sound speed c at angular
/// velocity Ω: ν = α_SS c H with H = c/Ω, so α_SS = ν Ω / c². Any consistent units.
pub fn shakura_sunyaev_alpha(nu: f64, sound_speed: f64, angular_velocity: f64) -> f64 {
    nu * angular_velocity / (sound_speed * sound_speed)
}
