//! What several test files of the switches share. (Each test binary uses a part of it.)
#![allow(dead_code)]
use sph_core::Vector;
use std::f64::consts::PI;

/// Concentric rings from `inner` au outwards, `rings` of them, spacing 0.1 au in R and
/// (nearly) along each ring, on exact circular Keplerian orbits about 1 M_sun (G = 1).
pub fn kepler_lattice(inner: f64, rings: usize) -> (Vec<Vector<2>>, Vec<Vector<2>>) {
    let (mut pos, mut vel) = (Vec::new(), Vec::new());
    for k in 0..rings {
        let r = inner + 0.1 * k as f64;
        let n = (2.0 * PI * r / 0.1).round() as usize;
        let v = (1.0 / r).sqrt();
        for m in 0..n {
            let phi = 2.0 * PI * m as f64 / n as f64;
            pos.push(Vector::<2>::new(r * phi.cos(), r * phi.sin()));
            vel.push(Vector::<2>::new(-v * phi.sin(), v * phi.cos()));
        }
    }
    (pos, vel)
}

/// A stream of uniform numbers in [0, 1): a 64-bit LCG (Knuth's MMIX constants), top 53 bits.
pub fn uniform_stream(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}
