//! Shared helpers for the engine's tests: small deterministic particle sets.
#![allow(dead_code)]

use sph_core::Vector;

/// SplitMix64: a tiny deterministic generator for test particle sets.
pub struct Rng(pub u64);
impl Rng {
    pub fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A cubic lattice of `n`^D points with spacing 1, starting at the origin.
pub fn lattice<const D: usize>(n: usize) -> Vec<Vector<D>> {
    let total = n.pow(D as u32);
    (0..total)
        .map(|k| {
            let mut x = Vector::<D>::zeros();
            let mut r = k;
            for a in 0..D {
                x[a] = (r % n) as f64;
                r /= n;
            }
            x
        })
        .collect()
}

/// `count` uniform random points in [0, side]^D.
pub fn random_box<const D: usize>(count: usize, side: f64, seed: u64) -> Vec<Vector<D>> {
    let mut rng = Rng(seed);
    (0..count)
        .map(|_| Vector::<D>::from_fn(|_, _| side * rng.uniform()))
        .collect()
}

/// `count` particles evenly spaced on a circle of `radius` about the origin, on the circular
/// orbit about a central `mass` (G = 1): speed sqrt(M/r), anticlockwise. Positions and
/// velocities.
pub fn kepler_ring(radius: f64, count: usize, mass: f64) -> (Vec<Vector<2>>, Vec<Vector<2>>) {
    let v = (mass / radius).sqrt();
    (0..count)
        .map(|k| {
            let phi = 2.0 * std::f64::consts::PI * k as f64 / count as f64;
            (
                Vector::<2>::new(radius * phi.cos(), radius * phi.sin()),
                Vector::<2>::new(-v * phi.sin(), v * phi.cos()),
            )
        })
        .unzip()
}
