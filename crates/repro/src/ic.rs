//! Initial conditions: Gaussian rings of particles on circular Keplerian orbits, in 2D and
//! (in vertical hydrostatic equilibrium) in 3D, and power-law discs.

use crate::config::RingSetup;
use crate::rng::Rng;
use sph_core::Vector;

/// Positions, velocities and masses of the ring. Radii are drawn from the distribution of
/// mass, Σ(R) 2πR dR, by rejection (a Gaussian proposal accepted with probability
/// R/(R₀ + truncation·w)); azimuths are uniform; velocities are exactly circular,
/// v = sqrt(G M/R) anticlockwise. Particles are returned in a spatial (kd-tree) order.
pub fn gaussian_ring(ic: &RingSetup, seed: u64) -> (Vec<Vector<2>>, Vec<Vector<2>>, Vec<f64>) {
    let mut rng = Rng::new(seed);
    let r_top = ic.radius + ic.truncation * ic.width;
    let mut radius = Vec::with_capacity(ic.particles);
    let mut azimuth = Vec::with_capacity(ic.particles);
    while radius.len() < ic.particles {
        let x = rng.normal();
        let accept = rng.uniform();
        let phi = 2.0 * std::f64::consts::PI * rng.uniform();
        if x.abs() > ic.truncation {
            continue;
        }
        let r = ic.radius + ic.width * x;
        if r <= 0.0 || accept * r_top > r {
            continue;
        }
        radius.push(r);
        azimuth.push(phi);
    }
    circular_orbits(&radius, &azimuth, ic.star_mass, ic.total_mass)
}

/// A 3D Gaussian ring in vertical hydrostatic equilibrium in locally isothermal gas: the
/// radii and azimuths of [`gaussian_ring`] (the same draws for the same seed), then each
/// particle's height from ρ ∝ exp(−z²/2H²) with H = c(R)/Ω(R), Ω = sqrt(GM/R³), and its
/// velocity circular with the pressure correction of the midplane,
///
///   v_φ² = GM R²/(R² + z²)^{3/2} + c² dlnP/dlnR,  dlnP/dlnR = −R(R − R₀)/w² − q − 3/2,
///
/// for Σ ∝ exp(−(R − R₀)²/2w²), c ∝ R^(−q) and P = c² Σ/(√(2π) H) at z = 0. Equal masses, in
/// spatial order.
pub fn gaussian_ring_3d(
    ic: &RingSetup,
    sound_speed: &sph_core::eos::SoundSpeed,
    seed: u64,
) -> (Vec<Vector<3>>, Vec<Vector<3>>, Vec<f64>) {
    let (flat, _, mass) = gaussian_ring(ic, seed);
    let q = match *sound_speed {
        sph_core::eos::SoundSpeed::PowerLaw { power, .. } => power,
        sph_core::eos::SoundSpeed::Uniform { .. } => 0.0,
    };
    // The heights come from a stream of their own (one no realisation uses), so the radii
    // stay those of the 2D ring.
    let mut rng = Rng::new(crate::rng::realisation_seed(seed, usize::MAX));
    let gm = sph_core::units::G * ic.star_mass;
    let (mut pos, mut vel) = (
        Vec::with_capacity(flat.len()),
        Vec::with_capacity(flat.len()),
    );
    for x in &flat {
        let r = x.norm();
        let c = sound_speed.at(x);
        let scale_height = c / (gm / r.powi(3)).sqrt();
        let z = scale_height * rng.normal();
        let log_slope = -r * (r - ic.radius) / (ic.width * ic.width) - q - 1.5;
        let v2 = gm * r * r / (r * r + z * z).powf(1.5) + c * c * log_slope;
        let v = v2.max(0.0).sqrt();
        let (cos, sin) = (x[0] / r, x[1] / r);
        pos.push(Vector::<3>::new(x[0], x[1], z));
        vel.push(Vector::<3>::new(-v * sin, v * cos, 0.0));
    }
    let order = sph_core::particles::spatial_order(&pos);
    let pos = order.iter().map(|&k| pos[k]).collect();
    let vel = order.iter().map(|&k| vel[k]).collect();
    (pos, vel, mass)
}

/// Particles at radii `r` and azimuths `phi` on exactly circular, anticlockwise Keplerian
/// orbits about `star_mass`, equal masses summing to `total_mass`, put in spatial order:
/// particles close in space close in memory (cache locality of the neighbour loops), an
/// order that is a pure function of the drawn positions.
fn circular_orbits(
    r: &[f64],
    phi: &[f64],
    star_mass: f64,
    total_mass: f64,
) -> (Vec<Vector<2>>, Vec<Vector<2>>, Vec<f64>) {
    let (mut pos, mut vel) = (Vec::with_capacity(r.len()), Vec::with_capacity(r.len()));
    for (&r, &phi) in r.iter().zip(phi) {
        let v = (sph_core::units::G * star_mass / r).sqrt();
        let (s, c) = phi.sin_cos();
        pos.push(Vector::<2>::new(r * c, r * s));
        vel.push(Vector::<2>::new(-v * s, v * c));
    }
    let order = sph_core::particles::spatial_order(&pos);
    let pos = order.iter().map(|&k| pos[k]).collect();
    let vel = order.iter().map(|&k| vel[k]).collect();
    let m = total_mass / r.len() as f64;
    (pos, vel, vec![m; r.len()])
}

/// First guess of the smoothing length on the ring, from its peak surface density
/// Σ_peak = M / ((2π)^{3/2} R₀ w): h = η (m/Σ_peak)^{1/2}. The solver refines it per particle.
pub fn ring_initial_h(ring: &RingSetup, neighbours: f64, particle_mass: f64) -> f64 {
    let sigma_peak =
        ring.total_mass / ((2.0 * std::f64::consts::PI).powf(1.5) * ring.radius * ring.width);
    sph_core::kernel::eta_for_neighbours(neighbours, 2) * (particle_mass / sigma_peak).sqrt()
}

/// Positions, velocities and masses of a power-law disc Σ ∝ R^(−p) between `inner_radius`
/// and `outer_radius`: radii from the inverse of the mass distribution
/// M(<R) ∝ R^(2−p) (∝ ln R for p = 2), uniform azimuths, exactly circular Keplerian
/// velocities about the star (the pressure correction to v_φ, of order (c/v_K)² ≈ 4e-4 at
/// 10 K and 10 au, is left out), equal masses, in spatial order.
pub fn power_law_disc(
    disc: &crate::config::DiscSetup,
    seed: u64,
) -> (Vec<Vector<2>>, Vec<Vector<2>>, Vec<f64>) {
    let mut rng = Rng::new(seed);
    let (a, b, p) = (
        disc.inner_radius,
        disc.outer_radius,
        disc.surface_density_exponent,
    );
    let mut radius = Vec::with_capacity(disc.particles);
    let mut azimuth = Vec::with_capacity(disc.particles);
    for _ in 0..disc.particles {
        let u = rng.uniform();
        let phi = 2.0 * std::f64::consts::PI * rng.uniform();
        let r = if (p - 2.0).abs() < 1e-12 {
            a * (b / a).powf(u)
        } else {
            let q = 2.0 - p;
            (a.powf(q) + u * (b.powf(q) - a.powf(q))).powf(1.0 / q)
        };
        radius.push(r);
        azimuth.push(phi);
    }
    circular_orbits(&radius, &azimuth, disc.star_mass, disc.total_mass)
}

/// First guess of h on a power-law disc, from its mean surface density.
pub fn disc_initial_h(disc: &crate::config::DiscSetup, neighbours: f64) -> f64 {
    let area = std::f64::consts::PI * (disc.outer_radius.powi(2) - disc.inner_radius.powi(2));
    let per_area = disc.particles as f64 / area;
    sph_core::kernel::eta_for_neighbours(neighbours, 2) / per_area.sqrt()
}
