//! A planet's spiral wake: the azimuth linear theory gives it at radius r (Rafikov 2002;
//! Ogilvie & Lubow 2002), and the densest point of a circle of Σ away from the gas bound to
//! the planet, with its azimuth from the planet, to set beside it. Pure functions of a
//! sampled circle; the caller interpolates Σ onto it.
//!
//! The wake is the locus of constant phase of the planet's density waves, launched at the
//! Lindblad resonances and sheared by the disc: for Ω ∝ r^(−3/2) and a sound speed
//! c ∝ r^(−b) (b = 0 isothermal), with h_p = H/r at the orbit r_p and x = r/r_p,
//!
//!   φ(r) − φ_p = −sgn(x − 1) / h_p · [ x^(1+b) (1/(1+b) − x^(−3/2)/(b − 1/2)) − (1/(1+b) − 1/(b − 1/2)) ]
//!
//! (Rafikov 2002; azimuths in the disc's sense of rotation): the outer wake trails
//! the planet, the inner one leads it, and near the orbit φ − φ_p → −sgn(x − 1) (3/4) (x − 1)²/h_p.
//! For a planet above the thermal mass (q > h_p³; a Jupiter at h_p = 0.02 has q/h_p³ ≈ 120)
//! the waves are non-linear and the arms more open than this curve (Zhu et al. 2015): the
//! densest point's azimuth says where the wake is.

use std::f64::consts::PI;

/// The azimuth of the linear wake at radius `r` relative to the planet's, in the disc's
/// sense of rotation (radians; negative outside the orbit: the outer wake trails).
pub fn linear_wake_azimuth(
    r: f64,
    orbit_radius: f64,
    aspect_ratio: f64,
    sound_exponent: f64,
) -> f64 {
    let x = r / orbit_radius;
    let b = sound_exponent;
    let bracket = |x: f64| x.powf(1.0 + b) * (1.0 / (1.0 + b) - x.powf(-1.5) / (b - 0.5));
    -(x - 1.0).signum() / aspect_ratio * (bracket(x) - bracket(1.0))
}

/// `a − b` wrapped into (−π, π].
pub fn azimuth_difference(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(2.0 * PI);
    if d > PI { d - 2.0 * PI } else { d }
}

/// The densest point of a circle, away from the gas bound to the planet.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CirclePeak {
    /// The largest Σ over the circle's mean Σ, both without the samples near the planet.
    pub contrast: f64,
    /// Where that largest Σ is, from the planet (radians in the sense of rotation,
    /// (−π, π]); to set beside [`linear_wake_azimuth`].
    pub azimuth_from_planet: f64,
    /// The fraction of the circle's samples left out for being near the planet.
    pub excluded: f64,
}

/// The densest point of a circle sampled at azimuths `phi` (radians, in the sense of
/// rotation) with surface densities `sigma`, the planet at azimuth `planet_azimuth`;
/// samples with `near_planet` set (within the gas bound to it) are left out of the maximum
/// and the mean. `None` if every sample is left out.
pub fn circle_peak(
    phi: &[f64],
    sigma: &[f64],
    near_planet: &[bool],
    planet_azimuth: f64,
) -> Option<CirclePeak> {
    let kept: Vec<usize> = (0..phi.len()).filter(|&k| !near_planet[k]).collect();
    let best = kept
        .iter()
        .copied()
        .max_by(|&a, &b| sigma[a].total_cmp(&sigma[b]))?;
    let mean = kept.iter().map(|&k| sigma[k]).sum::<f64>() / kept.len() as f64;
    Some(CirclePeak {
        contrast: sigma[best] / mean,
        azimuth_from_planet: azimuth_difference(phi[best], planet_azimuth),
        excluded: 1.0 - kept.len() as f64 / phi.len() as f64,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_wake_follows_its_near_orbit_limit_and_trails_outside() {
        // Near the orbit φ − φ_p → −sgn(x − 1) (3/4) (x − 1)²/h_p, the bracket's second-order
        // term; the next changes it by −(5/6)(x − 1), under 2e-3 here.
        let h = 0.05;
        for dx in [1e-3, -1e-3, 2e-3, -2e-3] {
            let phi = linear_wake_azimuth(10.0 * (1.0 + dx), 10.0, h, 0.0);
            let limit = -dx.signum() * 0.75 * dx * dx / h;
            assert!(
                (phi / limit - 1.0).abs() < 5e-3,
                "{dx}: {phi} against {limit}"
            );
        }
        assert!(linear_wake_azimuth(12.0, 10.0, h, 0.0) < 0.0);
        assert!(linear_wake_azimuth(8.0, 10.0, h, 0.0) > 0.0);
        assert_eq!(linear_wake_azimuth(10.0, 10.0, h, 0.0), 0.0);
    }

    #[test]
    fn the_isothermal_wake_is_the_closed_form() {
        // b = 0: the bracket is x (1 + 2 x^(−3/2)) − 3 = x + 2/√x − 3.
        let (h, x) = (0.02, 1.15_f64);
        let expected = -(x + 2.0 / x.sqrt() - 3.0) / h;
        assert!((linear_wake_azimuth(11.5, 10.0, h, 0.0) - expected).abs() < 1e-12);
    }

    fn circle(n: usize) -> Vec<f64> {
        (0..n).map(|k| 2.0 * PI * k as f64 / n as f64).collect()
    }

    #[test]
    fn a_bump_is_found_with_its_height_and_azimuth() {
        // Σ = 1 + 2 exp(−(Δφ/0.05)²) about 252 samples (0.44 rad) behind the planet, across
        // φ = 0, both on samples: the contrast is 3/mean and the peak at −0.44 rad.
        let phi = circle(3600);
        let (planet, wake) = (phi[100], phi[3600 - 152]);
        let sigma: Vec<f64> = phi
            .iter()
            .map(|&p| 1.0 + 2.0 * (-(azimuth_difference(p, wake) / 0.05).powi(2)).exp())
            .collect();
        let mean = sigma.iter().sum::<f64>() / sigma.len() as f64;
        let peak = circle_peak(&phi, &sigma, &vec![false; phi.len()], planet).unwrap();
        assert!((peak.contrast - 3.0 / mean).abs() < 1e-9, "{peak:?}");
        let expected = -2.0 * PI * 252.0 / 3600.0;
        assert!(
            (peak.azimuth_from_planet - expected).abs() < 1e-12,
            "{peak:?}"
        );
        assert_eq!(peak.excluded, 0.0);
    }

    #[test]
    fn the_planet_envelope_is_left_out() {
        // A tall spike at the planet (its bound gas) and a bump 1.3 rad ahead: with the
        // spike's samples left out, the bump is the peak and the mean is the rest's.
        let phi = circle(720);
        let sigma: Vec<f64> = phi
            .iter()
            .map(|&p| {
                let d = azimuth_difference(p, 0.0);
                1.0 + 50.0 * (-(d / 0.02).powi(2)).exp() + (-((d - 1.3) / 0.05).powi(2)).exp()
            })
            .collect();
        let near: Vec<bool> = phi
            .iter()
            .map(|&p| azimuth_difference(p, 0.0).abs() < 0.1)
            .collect();
        let peak = circle_peak(&phi, &sigma, &near, 0.0).unwrap();
        assert!(
            (peak.azimuth_from_planet - 1.3).abs() < 2.0 * PI / 720.0,
            "{peak:?}"
        );
        assert!(peak.contrast > 1.9 && peak.contrast < 2.0, "{peak:?}");
        assert!((peak.excluded - 0.2 / (2.0 * PI)).abs() < 0.01);
        assert_eq!(circle_peak(&phi, &sigma, &vec![true; 720], 0.0), None);
        // Not left out, the spike is the peak.
        let all = circle_peak(&phi, &sigma, &vec![false; 720], 0.0).unwrap();
        assert_eq!(all.azimuth_from_planet, 0.0);
    }
}
