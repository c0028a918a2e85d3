//! Point masses integrated as bodies (`Motion::Integrated`): a star and a planet on their
//! Kepler orbit about the barycentre; momentum and mass exchanged with the gas pairwise;
//! the bodies' state survives a checkpoint bit for bit.
mod common;
use sph_core::checkpoint::CheckpointKey;
use sph_core::eos::SoundSpeed;
use sph_core::gravity::{Motion, PointMass};
use sph_core::switch::NoSwitch;
use sph_core::{
    Particles, PointMassForces, Simulation, SimulationConfig, SphError, TimeStepping, Vector,
};
use std::f64::consts::PI;

fn body(mass: f64, softening: f64, x: [f64; 2], v: [f64; 2], feels_gas: bool) -> PointMass {
    PointMass {
        mass,
        softening,
        motion: Motion::Integrated {
            position: [x[0], x[1], 0.0],
            velocity: [v[0], v[1], 0.0],
            feels_gas,
        },
        accretion_radius: 0.0,
    }
}

/// Total momentum and mass of the gas and the bodies.
fn momentum_and_mass(sim: &Simulation<2>) -> (Vector<2>, f64, f64) {
    let p = &sim.particles;
    let mut momentum: Vector<2> = (0..p.len()).map(|i| p.velocity[i] * p.mass[i]).sum();
    let mut scale: f64 = (0..p.len()).map(|i| p.velocity[i].norm() * p.mass[i]).sum();
    let mut mass: f64 = p.mass.iter().sum();
    for (m, b) in sim.point_masses.iter().zip(sim.bodies()) {
        let b = b.as_ref().unwrap();
        momentum += b.velocity * m.mass;
        scale += b.velocity.norm() * m.mass;
        mass += m.mass;
    }
    (momentum, scale, mass)
}

/// A star (1) and a planet (1e-3) a unit distance apart, both integrated, started on the
/// circular orbit about their barycentre (relative speed sqrt(G (M + m)/a)); a ring of test
/// particles far out (r = 20, masses 1e-12, not felt) is the gas the engine needs.
/// The bodies' steps: 1/200 of the orbit asked, 2π/256 taken (levels are powers of two of
/// dt_max = P/16). Both bodies take the same kicks, so their separation follows leapfrog
/// on the relative Kepler problem (μ = G (M + m)) exactly but for round-off: a three-line
/// leapfrog of that problem here is the reference, to 1e-9 in position after 25 600 steps.
/// Against Kepler's exact circle: the separation oscillates by ≈ (Ω dt)²/2 = 3.0e-4 (bound:
/// (Ω dt)²), and leapfrog's orbit leads in phase by O((Ω dt)²) per radian (the reference
/// gives 0.126 rad after 100 orbits, 0.33 (Ω dt)² per radian; bound: (Ω dt)²/2 per radian,
/// 0.19 rad). The barycentre stays at rest: the two kicks are equal and opposite but for
/// round-off (|Σ M V| below 1e-12 of the planet's momentum over 25 600 steps).
#[test]
fn a_star_and_a_planet_integrated_as_bodies_keep_their_kepler_orbit_for_100_orbits() {
    let (m_star, m_planet, a): (f64, f64, f64) = (1.0, 1e-3, 1.0);
    let total = m_star + m_planet;
    let v_rel = (total / a).sqrt();
    let star = body(
        m_star,
        0.0,
        [-m_planet / total * a, 0.0],
        [0.0, -m_planet / total * v_rel],
        false,
    );
    let planet = body(
        m_planet,
        0.0,
        [m_star / total * a, 0.0],
        [0.0, m_star / total * v_rel],
        false,
    );
    let (pos, vel) = common::kepler_ring(20.0, 64, total);
    let p = Particles::new(pos, vel, vec![1e-12; 64], 2.0).unwrap();
    let period = 2.0 * PI * (a.powi(3) / total).sqrt();
    let cfg = SimulationConfig {
        neighbours: 8.0,
        pressure: false,
        alpha: 0.0,
        beta: 0.0,
        orbit_fraction: 1.0 / 200.0,
        dt_max: period / 16.0,
        max_levels: 10,
        ..Default::default()
    };
    let mut sim = Simulation::new(p, vec![star, planet], cfg, Box::new(NoSwitch)).unwrap();
    let energy = |sim: &Simulation<2>| {
        let b: Vec<_> = sim.bodies().iter().map(|b| b.unwrap()).collect();
        0.5 * m_star * b[0].velocity.norm_squared() + 0.5 * m_planet * b[1].velocity.norm_squared()
            - m_star * m_planet / (b[1].position - b[0].position).norm()
    };
    let e0 = energy(&sim);
    let (mut separation_err, mut momentum_err): (f64, f64) = (0.0, 0.0);
    for _ in 0..100 * 16 {
        sim.advance_block().unwrap();
        let b: Vec<_> = sim.bodies().iter().map(|b| b.unwrap()).collect();
        separation_err = separation_err.max(((b[1].position - b[0].position).norm() - a).abs());
        let p_total = b[0].velocity * m_star + b[1].velocity * m_planet;
        momentum_err = momentum_err.max(p_total.norm() / (m_planet * v_rel));
    }
    let b: Vec<_> = sim.bodies().iter().map(|b| b.unwrap()).collect();
    let d = b[1].position - b[0].position;
    let phase_err = d[1].atan2(d[0]).abs();
    let energy_err = ((energy(&sim) - e0) / e0).abs();
    let omega_dt: f64 = 2.0 * PI / 256.0;
    // The reference: kick-drift-kick on the relative orbit with the same step.
    let (mut x, mut v) = (Vector::<2>::new(a, 0.0), Vector::<2>::new(0.0, v_rel));
    let acc = |x: &Vector<2>| -total / x.norm().powi(3) * x;
    let dt = period / 256.0;
    for _ in 0..25_600 {
        v += acc(&x) * (0.5 * dt);
        x += v * dt;
        v += acc(&x) * (0.5 * dt);
    }
    let phase_bound = 0.5 * omega_dt.powi(2) * 2.0 * PI * 100.0;
    eprintln!(
        "separation error {separation_err:.2e} (bound {:.2e}), phase error {phase_err:.4e} rad (bound {phase_bound:.3e}), from the reference leapfrog {:.2e}, energy {energy_err:.2e}, |ΣMV| {momentum_err:.2e}",
        omega_dt.powi(2),
        (d - x).norm()
    );
    assert!((d - x).norm() < 1e-9, "{}", (d - x).norm());
    assert!(separation_err < omega_dt.powi(2), "{separation_err}");
    assert!(phase_err < phase_bound, "{phase_err}");
    // The synchronised energy of a circular leapfrog orbit errs less than its radius.
    assert!(energy_err < omega_dt.powi(2), "{energy_err}");
    assert!(momentum_err < 1e-12, "{momentum_err}");
}

/// 600 gas particles with random velocities in the unit square, pressure and AV on, and two
/// bodies in it that feel the gas, softened by 0.03; the first accretes within
/// `accretion_radius`.
fn gas_and_bodies(
    stepping: TimeStepping,
    accretion_radius: f64,
) -> (Simulation<2>, SimulationConfig, Vec<PointMass>) {
    let mut rng = common::Rng(5);
    let pos = common::random_box::<2>(600, 1.0, 6);
    let vel: Vec<Vector<2>> = (0..600)
        .map(|_| Vector::<2>::from_fn(|_, _| 0.3 * (rng.uniform() - 0.5)))
        .collect();
    let p = Particles::new(pos, vel, vec![1.0 / 600.0; 600], 0.05).unwrap();
    let cfg = SimulationConfig {
        neighbours: 20.0,
        pressure: true,
        sound_speed: SoundSpeed::Uniform { sound_speed: 0.5 },
        dt_max: 0.02,
        max_levels: 12,
        stepping,
        // The pull in the SPH kicks, where global steps kick every pull with its reaction
        // (with substeps the gas takes the bodies' pull at its own substeps, while a body
        // samples the gas at its own steps, as in block steps).
        point_mass_forces: PointMassForces::InStep,
        ..Default::default()
    };
    let mut sink = body(0.05, 0.03, [0.35, 0.5], [0.0, 0.2], true);
    sink.accretion_radius = accretion_radius;
    let masses = vec![sink, body(0.05, 0.03, [0.65, 0.5], [0.0, -0.2], true)];
    let sim = Simulation::new(p, masses.clone(), cfg.clone(), Box::new(NoSwitch)).unwrap();
    (sim, cfg, masses)
}

/// In global steps every kick is the same for all, and every pull has its reaction: gas and
/// bodies together keep their momentum to round-off (relative to Σ m|v|, over 10 blocks of
/// some hundred steps) while the bodies move through the gas.
#[test]
fn gas_and_integrated_bodies_exchange_momentum_pairwise() {
    let (mut sim, ..) = gas_and_bodies(TimeStepping::Global, 0.0);
    let (p0, scale, _) = momentum_and_mass(&sim);
    let start: Vec<Vector<2>> = sim.point_mass_positions();
    for _ in 0..10 {
        sim.advance_block().unwrap();
    }
    let (p1, ..) = momentum_and_mass(&sim);
    let moved = (sim.point_mass_positions()[1] - start[1]).norm();
    let residual = (p1 - p0).norm() / scale;
    eprintln!(
        "|ΔΣ mv| / Σ m|v| = {residual:.2e} over {} steps; body moved {moved:.3}",
        sim.stats().substeps
    );
    assert!(moved > 0.01, "the body did not move: {moved}");
    assert!(residual < 1e-12, "{residual}");
}

/// A particle of mass 1e-3 released at rest at r = 3 falls onto an integrated body of mass 1
/// at rest (accretion radius 0.5) that feels it; a ring of 64 particles of the same mass
/// (no pressure or AV: test particles, which the body feels too) orbits outside at r = 1.5.
/// Global steps. The fall attracts the body towards the particle; when the particle is
/// accreted the body takes its mass and momentum: the total momentum
/// stays 0 to round-off (below 1e-12 of the momentum the particle had when taken) and the
/// body's mass becomes 1 + 1e-3.
#[test]
fn an_integrated_body_accretes_with_mass_and_momentum_conserved() {
    let r_ring: f64 = 1.5;
    let (mut pos, mut vel) = common::kepler_ring(r_ring, 64, 1.0);
    pos.push(Vector::<2>::new(3.0, 0.0));
    vel.push(Vector::<2>::zeros());
    let mass = vec![1e-3; 65];
    let p = Particles::new(pos, vel, mass, 0.2).unwrap();
    let cfg = SimulationConfig {
        neighbours: 8.0,
        pressure: false,
        alpha: 0.0,
        beta: 0.0,
        dt_max: 1.0,
        max_levels: 12,
        stepping: TimeStepping::Global,
        // Exact exchange needs every pull kicked with its reaction (see `gas_and_bodies`).
        point_mass_forces: PointMassForces::InStep,
        ..Default::default()
    };
    let mut star = body(1.0, 0.0, [0.0, 0.0], [0.0, 0.0], true);
    star.accretion_radius = 0.5;
    let mut sim = Simulation::new(p, vec![star], cfg, Box::new(NoSwitch)).unwrap();
    let (p0, ..) = momentum_and_mass(&sim);
    for _ in 0..6 {
        sim.advance_block().unwrap();
    }
    let (p1, _, m1) = momentum_and_mass(&sim);
    let acc = sim.accreted()[0];
    let b = sim.bodies()[0].unwrap();
    eprintln!(
        "accreted {} (momentum {:.4e}); body mass {}, velocity ({:.3e}, {:.3e}); |ΔΣ mv| {:.2e}",
        acc.particles,
        acc.momentum.norm(),
        sim.point_masses[0].mass,
        b.velocity[0],
        b.velocity[1],
        (p1 - p0).norm()
    );
    assert_eq!(acc.particles, 1);
    assert_eq!(sim.point_masses[0].mass, 1.0 + 1e-3);
    assert!((m1 - (1.0 + 65e-3)).abs() < 1e-15);
    assert!((p1 - p0).norm() < 1e-12 * acc.momentum.norm());
    assert!(
        b.position[0] > 0.0,
        "the body was not pulled towards the faller"
    );
}

/// With block steps the bodies' state (mass, position, velocity, level) is in the
/// checkpoint: two blocks, a checkpoint, two more from it equal four straight, bit for bit.
#[test]
fn integrated_bodies_resume_bit_identically_from_a_checkpoint() {
    let (mut whole, cfg, masses) = gas_and_bodies(TimeStepping::Block, 0.08);
    let (mut first, ..) = gas_and_bodies(TimeStepping::Block, 0.08);
    for _ in 0..2 {
        whole.advance_block().unwrap();
        first.advance_block().unwrap();
    }
    let dir = std::env::temp_dir().join(format!("sph-bodies-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bodies.ckpt");
    let key = CheckpointKey {
        parameters: "bodies",
        code: 1,
    };
    first.write_checkpoint(&path, &key).unwrap();
    let mut resumed = Simulation::resume(&path, &key, masses, cfg, Box::new(NoSwitch)).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    for _ in 0..2 {
        whole.advance_block().unwrap();
        resumed.advance_block().unwrap();
    }
    assert!(whole.accreted()[0].particles > 0);
    assert_eq!(whole.bodies(), resumed.bodies());
    assert_eq!(whole.point_masses, resumed.point_masses);
    assert_eq!(whole.particles.position, resumed.particles.position);
    assert_eq!(whole.particles.velocity, resumed.particles.velocity);
}

#[test]
fn an_integrated_body_with_a_third_component_in_2d_is_refused() {
    let p = Particles::new(
        common::random_box::<2>(50, 1.0, 1),
        vec![Vector::<2>::zeros(); 50],
        vec![1.0; 50],
        0.1,
    )
    .unwrap();
    let mut planet = body(1e-3, 0.0, [1.0, 0.0], [0.0, 1.0], false);
    planet.motion = Motion::Integrated {
        position: [1.0, 0.0, 0.5],
        velocity: [0.0, 1.0, 0.0],
        feels_gas: false,
    };
    let cfg = SimulationConfig {
        neighbours: 8.0,
        ..Default::default()
    };
    let err = Simulation::new(p, vec![planet], cfg, Box::new(NoSwitch))
        .err()
        .unwrap();
    assert!(matches!(err, SphError::InvalidParameter { .. }), "{err}");
    assert!(err.to_string().contains("beyond the dimension"), "{err}");
}

/// The same in 3D, on an orbit inclined by 45° (in the plane of x and (y + z)/√2), for 10
/// orbits: every component of the body code is dimension-generic. The separation vector
/// equals a three-line leapfrog of the relative orbit (to 1e-10) and stays in the orbital
/// plane (its component along the plane's normal (0, 1, −1)/√2 below 1e-12).
#[test]
fn an_inclined_two_body_orbit_in_3d_equals_the_reference_leapfrog() {
    let (m_star, m_planet, a): (f64, f64, f64) = (1.0, 1e-3, 1.0);
    let total = m_star + m_planet;
    let v_rel = (total / a).sqrt();
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let body3 = |mass: f64, f: f64| PointMass {
        mass,
        softening: 0.0,
        motion: Motion::Integrated {
            position: [f * a, 0.0, 0.0],
            velocity: [0.0, f * v_rel * s, f * v_rel * s],
            feels_gas: false,
        },
        accretion_radius: 0.0,
    };
    let masses = vec![
        body3(m_star, -m_planet / total),
        body3(m_planet, m_star / total),
    ];
    // The gas the engine needs: test particles far out on a lattice.
    let pos: Vec<Vector<3>> = common::lattice::<3>(4)
        .into_iter()
        .map(|x| x + Vector::<3>::repeat(30.0))
        .collect();
    let n = pos.len();
    let p = Particles::new(pos, vec![Vector::<3>::zeros(); n], vec![1e-12; n], 1.0).unwrap();
    let period = 2.0 * PI * (a.powi(3) / total).sqrt();
    let cfg = SimulationConfig {
        neighbours: 20.0,
        pressure: false,
        alpha: 0.0,
        beta: 0.0,
        orbit_fraction: 1.0 / 200.0,
        dt_max: period / 16.0,
        max_levels: 12,
        ..Default::default()
    };
    let mut sim = Simulation::new(p, masses, cfg, Box::new(NoSwitch)).unwrap();
    for _ in 0..10 * 16 {
        sim.advance_block().unwrap();
    }
    let b: Vec<_> = sim.bodies().iter().map(|b| b.unwrap()).collect();
    let d = b[1].position - b[0].position;
    let (mut x, mut v) = (
        Vector::<3>::new(a, 0.0, 0.0),
        Vector::<3>::new(0.0, v_rel * s, v_rel * s),
    );
    let acc = |x: &Vector<3>| -total / x.norm().powi(3) * x;
    let dt = period / 256.0;
    for _ in 0..10 * 256 {
        v += acc(&x) * (0.5 * dt);
        x += v * dt;
        v += acc(&x) * (0.5 * dt);
    }
    let normal = Vector::<3>::new(0.0, s, -s);
    eprintln!(
        "3D: from the reference {:.2e}, out of the plane {:.2e}",
        (d - x).norm(),
        d.dot(&normal).abs()
    );
    assert!((d - x).norm() < 1e-10, "{}", (d - x).norm());
    assert!(d.dot(&normal).abs() < 1e-12);
}
