//! The 3D Gaussian ring of `ic::gaussian_ring_3d` against the analytic vertical equilibrium
//! and against Phantom's setup of the same ring (`fixtures/phantom/ring_t0`).

use repro::config::RingSetup;
use repro::ic::gaussian_ring_3d;
use repro::readers::phantom_dump::PhantomDump;
use sph_core::eos::SoundSpeed;
use sph_core::gravity::PointMass;
use sph_core::{Particles, Simulation, SimulationConfig, Vector};
use std::path::Path;
use switches::none::NoSwitch;

/// Phantom's ring drawn by us: 20 000 particles, R₀ = 10 au, w = 1 au within ±4w, H/R =
/// 0.05 at R₀, c ∝ R^(−1/4) (`fixtures/phantom/disc.setup`).
fn ring() -> (RingSetup, SoundSpeed) {
    let ring = RingSetup {
        particles: 20_000,
        total_mass: 0.1,
        radius: 10.0,
        width: 1.0,
        truncation: 4.0,
        star_mass: 1.0,
    };
    let c = SoundSpeed::PowerLaw {
        sound_speed: 0.05 * (1.0f64 / 10.0).sqrt(),
        reference_radius: 10.0,
        power: 0.25,
        radius: sph_core::eos::Radius::Cylindrical,
    };
    (ring, c)
}

/// The rms of z/H(R) and of v_R/c(R), H = c/Ω, over the particles within 1 au of R₀.
fn vertical_and_radial(x: &[Vector<3>], v: &[Vector<3>], c: &SoundSpeed) -> (f64, f64) {
    let (mut n, mut z2, mut vr2) = (0.0, 0.0, 0.0);
    for (x, v) in x.iter().zip(v) {
        let r = x[0].hypot(x[1]);
        if (r - 10.0).abs() > 1.0 {
            continue;
        }
        n += 1.0;
        let cs = c.at(x);
        z2 += (x[2] / (cs * r.powf(1.5))).powi(2);
        vr2 += ((x[0] * v[0] + x[1] * v[1]) / r / cs).powi(2);
    }
    ((z2 / n).sqrt(), (vr2 / n).sqrt())
}

/// The state after a tenth of an orbit at R₀ under pressure and the star alone (no AV).
fn evolved(p: Particles<3>, c: SoundSpeed, star: f64) -> (f64, f64) {
    let config = SimulationConfig {
        neighbours: sph_core::kernel::neighbours_for_eta(1.2, 3),
        pressure: true,
        sound_speed: c,
        alpha: 0.0,
        beta: 0.0,
        dt_max: 0.1 * 2.0 * std::f64::consts::PI * 10f64.powf(1.5),
        h_tolerance: 1e-4,
        ..Default::default()
    };
    let mut sim =
        Simulation::new(p, vec![PointMass::star(star)], config, Box::new(NoSwitch)).unwrap();
    sim.advance_block().unwrap();
    vertical_and_radial(&sim.particles.position, &sim.particles.velocity, &c)
}

#[test]
fn the_3d_ring_is_in_vertical_equilibrium_and_as_quiet_as_phantom_s() {
    let (ring, c) = ring();
    let (x, v, m) = gaussian_ring_3d(&ring, &c, 7);
    let (z0, vr0) = vertical_and_radial(&x, &v, &c);
    // About 13 600 draws of a unit normal in the core (68 % of the ring within ±w): the rms
    // is 1 within 1/sqrt(2N) ≈ 0.6 % (4σ: 2.4 %); the velocities are circular.
    assert!((z0 - 1.0).abs() < 0.025, "rms z/H {z0}");
    assert!(vr0 < 1e-12, "rms v_R/c {vr0}");
    let rho_mid = ring.total_mass
        / ((2.0 * std::f64::consts::PI).powf(1.5) * ring.radius * ring.width)
        / ((2.0 * std::f64::consts::PI).sqrt() * 0.5);
    let p = Particles::new(x, v, m.clone(), 1.2 * (m[0] / rho_mid).cbrt()).unwrap();
    let (z1, vr1) = evolved(p, c, 1.0);
    // Hydrostatic: the vertical spread holds over a tenth of an orbit (a ring out of
    // equilibrium by δ in H² oscillates vertically by about δ within a quarter period).
    assert!((z1 / z0 - 1.0).abs() < 0.05, "rms z/H {z0} -> {z1}");
    // Randomly placed particles without AV relax at the sound speed, in any code's setup:
    // Phantom's own initial state of this ring, evolved the same way, is the yardstick. Ours
    // may exceed it by 10 %: the two setups place their particles differently (ours at
    // random, Phantom's its own way), and the rms over the core's particles scatters by a
    // few per cent from one draw to the next.
    let d = PhantomDump::read(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/phantom/ring_t0"),
    )
    .unwrap()
    .particles(true)
    .unwrap();
    let mut p = Particles::new(
        d.position.clone(),
        d.velocity.clone().unwrap(),
        d.mass.clone(),
        d.smoothing_length[0],
    )
    .unwrap();
    p.smoothing_length = d.smoothing_length.clone();
    let star = 1.9891e30 / sph_core::units::MSUN_KG;
    let (zp, vrp) = evolved(p, d.sound_speed.unwrap(), star);
    eprintln!(
        "ours: rms z/H {z0:.4} -> {z1:.4}, v_R/c -> {vr1:.4}; Phantom's: z/H -> {zp:.4}, v_R/c -> {vrp:.4}"
    );
    assert!(
        vr1 < 1.1 * vrp,
        "rms v_R/c {vr1} against Phantom's setup's {vrp}"
    );
}
