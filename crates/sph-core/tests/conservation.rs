//! Momentum conservation of the pairwise forces, and a Kepler orbit for 100 orbits.
mod common;
use sph_core::eos::SoundSpeed;
use sph_core::gravity::PointMass;
use sph_core::switch::NoSwitch;
use sph_core::{Particles, PointMassForces, Simulation, SimulationConfig, TimeStepping, Vector};
use std::f64::consts::PI;

/// 3000 random particles of random masses and velocities in the unit cube, pressure and AV
/// on, in open space or in the periodic cube; returns the state after the first force
/// evaluation and |Σ m a| / Σ m|a|.
fn random_gas_momentum_residual(periodic: bool, seed: u64) -> (Simulation<3>, f64) {
    let mut rng = common::Rng(seed);
    let pos = common::random_box::<3>(3000, 1.0, seed + 1);
    let n = pos.len();
    let vel: Vec<Vector<3>> = (0..n)
        .map(|_| Vector::<3>::from_fn(|_, _| rng.uniform() - 0.5))
        .collect();
    let mass: Vec<f64> = (0..n).map(|_| 0.5 + rng.uniform()).collect();
    let p = Particles::new(pos, vel, mass, 0.1).unwrap();
    let cfg = SimulationConfig {
        neighbours: 58.0,
        pressure: true,
        sound_speed: SoundSpeed::Uniform { sound_speed: 1.0 },
        alpha: 1.0,
        beta: 2.0,
        periodic_box: periodic.then(|| (vec![0.0; 3], vec![1.0; 3])),
        ..Default::default()
    };
    let sim = Simulation::new(p, vec![], cfg, Box::new(NoSwitch)).unwrap();
    let p = &sim.particles;
    let total: Vector<3> = (0..n).map(|i| p.acceleration[i] * p.mass[i]).sum();
    let scale: f64 = (0..n).map(|i| p.acceleration[i].norm() * p.mass[i]).sum();
    let residual = total.norm() / scale;
    (sim, residual)
}

#[test]
fn total_momentum_is_conserved_to_round_off_with_pressure_and_av() {
    let (sim, residual) = random_gas_momentum_residual(false, 11);
    eprintln!("|Σ m a| / Σ m|a| = {residual:.2e}");
    // Round-off: each of ~N·N_neib pair terms carries a relative error ~1e-16.
    assert!(residual < 1e-12, "|Σ m a| / Σ m|a| = {residual}");
    // Every list (built in this all-active step from the gathers alone, the pairs reaching in
    // from beyond a gather read off the other gathers) is the set of all j with
    // r_ij < 2 max(h_i, h_j), and many hold pairs farther than 2.2 h_i (reaching in from
    // beyond the gather).
    let p = &sim.particles;
    let n = p.len();
    let mut one_way = 0;
    for i in 0..n {
        let mut list = sim.neighbour_lists()[i].clone();
        list.sort_unstable();
        let brute: Vec<u32> = (0..n as u32)
            .filter(|&j| {
                let reach = 2.0 * p.smoothing_length[i].max(p.smoothing_length[j as usize]);
                j as usize != i
                    && (p.position[i] - p.position[j as usize]).norm_squared() < reach * reach
            })
            .collect();
        assert_eq!(list, brute, "neighbour list of particle {i}");
        one_way += list
            .iter()
            .filter(|&&j| {
                let r = (p.position[i] - p.position[j as usize]).norm();
                r >= 2.2 * p.smoothing_length[i]
            })
            .count();
    }
    eprintln!("{one_way} pairs farther than 2.2 h_i");
    assert!(one_way > n / 10, "{one_way} pairs farther than 2.2 h_i");
}

/// The same in a periodic box: pairs that interact across a face (through the minimum image)
/// must be in both lists with opposite forces, or Σ m a would not vanish.
#[test]
fn total_momentum_is_conserved_in_a_periodic_box() {
    let (sim, residual) = random_gas_momentum_residual(true, 12);
    eprintln!("periodic: |Σ m a| / Σ m|a| = {residual:.2e}");
    assert!(residual < 1e-12, "|Σ m a| / Σ m|a| = {residual}");
    // Some pairs do interact across the faces (else the test would prove nothing).
    let p = &sim.particles;
    let n = p.len();
    let across = (0..n)
        .filter(|&i| {
            sim.neighbour_lists()[i]
                .iter()
                .any(|&j| (p.position[i] - p.position[j as usize]).norm() > 0.5)
        })
        .count();
    assert!(
        across > n / 10,
        "{across} particles have a neighbour across a face"
    );
}

/// A square lattice in a periodic box has no edge: every particle, at the faces and corners
/// too, has the same density (to round-off), equal to the lattice's m/d².
#[test]
fn a_lattice_in_a_periodic_box_has_one_density_everywhere() {
    let side = 20;
    let d = 1.0 / side as f64;
    let mut pos = Vec::new();
    for a in 0..side {
        for b in 0..side {
            pos.push(Vector::<2>::new((a as f64 + 0.5) * d, (b as f64 + 0.5) * d));
        }
    }
    let n = pos.len();
    let p = Particles::new(pos, vec![Vector::<2>::zeros(); n], vec![d * d; n], 1.3 * d).unwrap();
    let cfg = SimulationConfig {
        neighbours: 20.0,
        pressure: true,
        sound_speed: SoundSpeed::Uniform { sound_speed: 1.0 },
        periodic_box: Some((vec![0.0; 2], vec![1.0; 2])),
        ..Default::default()
    };
    let sim = Simulation::new(p, vec![], cfg, Box::new(NoSwitch)).unwrap();
    let rho = &sim.particles.density;
    let (lo, hi) = rho
        .iter()
        .fold((f64::INFINITY, 0.0_f64), |(l, h), &r| (l.min(r), h.max(r)));
    eprintln!("periodic lattice: ρ in [{lo:.12}, {hi:.12}]");
    assert!(hi - lo < 1e-10 * hi, "density varies: {lo} .. {hi}");
    // The cubic spline's summation density on a lattice is within 1 % of m/d² = 1 (the
    // open-lattice test's bound); and no particle moves (forces balance exactly).
    assert!((hi - 1.0).abs() < 0.01, "{hi}");
    let a_max = sim
        .particles
        .acceleration
        .iter()
        .map(|a| a.norm())
        .fold(0.0, f64::max);
    assert!(a_max < 1e-9, "largest acceleration {a_max}");
}

/// A periodic box narrower than twice a search radius is refused with a typed error.
#[test]
fn a_periodic_box_too_small_for_the_neighbours_is_refused() {
    let pos: Vec<Vector<2>> = (0..16)
        .map(|k| Vector::<2>::new((k % 4) as f64 * 0.25 + 0.1, (k / 4) as f64 * 0.25 + 0.1))
        .collect();
    let p = Particles::new(pos, vec![Vector::<2>::zeros(); 16], vec![1.0; 16], 0.3).unwrap();
    let cfg = SimulationConfig {
        neighbours: 12.0,
        periodic_box: Some((vec![0.0; 2], vec![1.0; 2])),
        sound_speed: SoundSpeed::Uniform { sound_speed: 1.0 },
        ..Default::default()
    };
    let err = Simulation::new(p, vec![], cfg, Box::new(NoSwitch))
        .err()
        .expect("12 neighbours need h ≈ 0.5 in a box of 16");
    assert!(
        matches!(err, sph_core::SphError::PeriodicBoxTooSmall { .. }),
        "{err}"
    );
}

/// What 100 inner orbits of [`kepler`] end with.
struct KeplerDrift {
    /// Largest |r − r₀|/r₀ over the run, sampled 16 times per inner orbit.
    radius: f64,
    /// |ΔE/E| of the synchronised mechanical energy.
    energy: f64,
    /// |ΔL/L| of the total angular momentum.
    angular_momentum: f64,
    /// The inner ring's mean phase error after 100 orbits (radians, against Ω = 1).
    phase: f64,
}

/// Two rings of test particles (no pressure, no AV) on circular orbits at r = 1 and r = 4
/// about a unit mass: the outer ring's period is 8 times longer, so block steps (or, with
/// the pull substepped, substeps) put the rings three levels apart.
fn kepler(stepping: TimeStepping, forces: PointMassForces) -> KeplerDrift {
    let (mut pos, mut vel) = common::kepler_ring(1.0, 64, 1.0);
    let (outer_pos, outer_vel) = common::kepler_ring(4.0, 64, 1.0);
    pos.extend(outer_pos);
    vel.extend(outer_vel);
    let n = pos.len();
    let p = Particles::new(pos, vel, vec![1e-10; n], 0.2).unwrap();
    let period = 2.0 * PI; // at r = 1
    // Synchronise 16 times per inner orbit: sampling once per orbit would see the leapfrog's
    // radius oscillation (period = the orbit's) always at the same phase.
    let cfg = SimulationConfig {
        neighbours: 8.0,
        pressure: false,
        alpha: 0.0,
        beta: 0.0,
        orbit_fraction: 1.0 / 200.0,
        dt_max: period / 16.0,
        max_levels: 10,
        stepping,
        point_mass_forces: forces,
        ..Default::default()
    };
    let mut sim = Simulation::new(p, vec![PointMass::star(1.0)], cfg, Box::new(NoSwitch)).unwrap();
    let angular_momentum = |sim: &Simulation<2>| -> f64 {
        let p = &sim.particles;
        (0..p.len())
            .map(|i| {
                p.mass[i]
                    * (p.position[i][0] * p.velocity[i][1] - p.position[i][1] * p.velocity[i][0])
            })
            .sum()
    };
    let (e0, l0) = (sim.mechanical_energy(), angular_momentum(&sim));
    let inner_of = |id: u32| id < 64;
    {
        let (levels, id) = (sim.levels(), &sim.particles.id);
        let steps = if forces == PointMassForces::Substepped {
            sim.substep_levels()
        } else {
            levels
        };
        let level_of = |inner: bool| {
            (0..id.len())
                .find(|&i| inner_of(id[i]) == inner)
                .map(|i| steps[i])
                .unwrap()
        };
        if stepping == TimeStepping::Block || forces == PointMassForces::Substepped {
            assert!(
                level_of(true) >= level_of(false) + 3,
                "levels {} and {}",
                level_of(true),
                level_of(false)
            );
        }
    }
    let mut radius_err: f64 = 0.0;
    for _ in 0..100 * 16 {
        sim.advance_block().unwrap();
        // The engine renumbers particles in spatial order; `id` is the initial index.
        let p = &sim.particles;
        for (x, &id) in p.position.iter().zip(&p.id) {
            let r0 = if inner_of(id) { 1.0 } else { 4.0 };
            radius_err = radius_err.max((x.norm() - r0).abs() / r0);
        }
    }
    // After 100 orbits of Ω = 1 each inner particle is back at its start, φ₀ = 2π id/64.
    let p = &sim.particles;
    let phase = (0..p.len())
        .filter(|&i| inner_of(p.id[i]))
        .map(|i| {
            let phi0 = 2.0 * PI * p.id[i] as f64 / 64.0;
            let phi = p.position[i][1].atan2(p.position[i][0]);
            (phi - phi0 + PI).rem_euclid(2.0 * PI) - PI
        })
        .sum::<f64>()
        / 64.0;
    KeplerDrift {
        radius: radius_err,
        energy: ((sim.mechanical_energy() - e0) / e0).abs(),
        angular_momentum: ((angular_momentum(&sim) - l0) / l0).abs(),
        phase,
    }
}

#[test]
fn circular_kepler_orbits_for_100_orbits() {
    // Leapfrog (KDK) started on the exact circle oscillates in radius with relative amplitude
    // ≈ (Ω dt)²/2: the steps are 2π/256 of an orbit on either ring (the orbit criterion asks
    // for 1/200 and levels are powers of two), so ≈ 3.0e-4, the value a three-line leapfrog
    // gives too (measured: 3.01e-4 in both modes). The synchronised energy of a circular
    // leapfrog orbit errs far less (measured 2e-11 global, 2e-8 block), and a central force
    // kicks no angular momentum: |ΔL/L| is round-off. The leapfrog's orbit lags Kepler's by
    // a phase of order (Ω dt)² per orbit (measured: −0.126 rad after 100 orbits, i.e.
    // 2π · 100 · (Ω dt)²/3 with Ω dt = 2π/256). We assert the radius and energy below
    // 1e-3 (2e-3 block) in every mode, |ΔL/L| below 1e-12, and the phase within
    // 2π · 100 · (Ω dt)²/2 = 0.19 rad (a step twice as long would lag 0.5): a
    // wrong kick or a misaligned step breaks that at once. With the pull substepped, a test
    // particle feels no SPH force, so its SPH step is dt_max and its substeps are the
    // leapfrog's of the step without substeps: the same orbit, to round-off (1e-9 in
    // radius error and phase).
    let mut in_step = Vec::new();
    for stepping in [TimeStepping::Global, TimeStepping::Block] {
        for forces in [PointMassForces::InStep, PointMassForces::Substepped] {
            let d = kepler(stepping, forces);
            eprintln!(
                "{stepping:?}, {forces:?}: max radius error {:.3e}, energy drift {:.2e}, |ΔL/L| {:.1e}, phase error after 100 orbits {:.4e} rad",
                d.radius, d.energy, d.angular_momentum, d.phase
            );
            let bound = if stepping == TimeStepping::Global {
                1e-3
            } else {
                2e-3
            };
            assert!(
                d.radius < bound && d.energy < bound,
                "{stepping:?} {forces:?}"
            );
            assert!(d.angular_momentum < 1e-12, "{}", d.angular_momentum);
            assert!(d.phase.abs() < 0.19, "{}", d.phase);
            if forces == PointMassForces::InStep {
                in_step.push(d);
            } else {
                let reference = in_step.last().unwrap();
                assert!((d.radius - reference.radius).abs() < 1e-9, "{stepping:?}");
                assert!((d.phase - reference.phase).abs() < 1e-9, "{stepping:?}");
            }
        }
    }
}

#[test]
fn bad_parameters_are_typed_errors() {
    let pos = vec![Vector::<2>::zeros(); 3];
    let vel = pos.clone();
    assert!(Particles::new(pos.clone(), vel.clone(), vec![1.0, -1.0, 1.0], 0.1).is_err());
    let p = Particles::new(pos, vel, vec![1.0; 3], 0.1).unwrap();
    let cfg = SimulationConfig {
        neighbours: 0.0,
        ..Default::default()
    };
    let err = Simulation::new(p, vec![], cfg, Box::new(NoSwitch))
        .err()
        .unwrap();
    assert!(err.to_string().contains("neighbours"), "{err}");
}

/// A test particle released at rest at r = 3 falls radially into a unit mass with an
/// accretion radius of 0.5, while a ring of test particles orbits at r = 1.5 (outside it).
/// Free fall from r₀ reaches r = 0.5 at t = sqrt(r₀³/2) (√(x(1−x)) + arccos √x), x = r/r₀,
/// ≈ 3.66 code units. After 6 code units the faller must be gone, booked with its mass and
/// a momentum pointing at the star with the free-fall speed √(2(1/r − 1/r₀)) of a radius
/// between 0.45 and 0.5: it is booked at the end of its first step that ends inside, a
/// step chosen outside (at most 1/200 of the local orbit, in which it covers about 0.02 of
/// radius at this speed). The block (dt_max = 1) is far longer than that step: a particle that lived
/// on inside the sink until the block's end would fall through the unsoftened star
/// first. The ring particles keep their ids 0..63 in order, and their orbits: the faller
/// is removed in the middle of the ring's steps (it was alone on the deeper levels), and
/// the ring must still be kicked at the end of its own steps (radius within 1e-3 after
/// half an orbit, as without the faller; a missed kick lets the ring drift on straight
/// lines and leaves 4e-2).
#[test]
fn a_falling_particle_is_accreted_with_its_mass_and_momentum() {
    let r_ring: f64 = 1.5;
    let (mut pos, mut vel) = common::kepler_ring(r_ring, 64, 1.0);
    pos.push(Vector::<2>::new(3.0, 0.0));
    vel.push(Vector::<2>::zeros());
    let mut mass = vec![1e-10; 64];
    mass.push(3e-10);
    let p = Particles::new(pos, vel, mass, 0.2).unwrap();
    let cfg = SimulationConfig {
        neighbours: 8.0,
        pressure: false,
        alpha: 0.0,
        beta: 0.0,
        dt_max: 1.0,
        max_levels: 12,
        ..Default::default()
    };
    let star = PointMass::star(1.0).with_accretion_radius(0.5);
    let mut sim = Simulation::new(p, vec![star], cfg, Box::new(NoSwitch)).unwrap();
    for _ in 0..6 {
        sim.advance_block().unwrap();
    }
    let acc = sim.accreted()[0];
    assert_eq!(acc.particles, 1);
    assert_eq!(acc.mass, 3e-10);
    let free_fall = |r: f64| (2.0 * (1.0 / r - 1.0 / 3.0)).sqrt();
    let p_acc = acc.momentum / acc.mass;
    eprintln!(
        "accreted with velocity ({:.4}, {:.4}), free-fall speed at 0.5 {:.4}, at 0.45 {:.4}",
        p_acc[0],
        p_acc[1],
        free_fall(0.5),
        free_fall(0.45)
    );
    assert!(p_acc[0] < -free_fall(0.5) && p_acc[0] > -free_fall(0.45));
    assert!(p_acc[1].abs() < 1e-9 * p_acc[0].abs());
    assert_eq!(sim.particles.len(), 64);
    // The falling particle (id 64) went; the ring's 64 are all there (in spatial order).
    let mut ids = sim.particles.id.clone();
    ids.sort_unstable();
    assert_eq!(ids, (0..64).collect::<Vec<u32>>());
    let worst = sim
        .particles
        .position
        .iter()
        .map(|x| (x.norm() - r_ring).abs())
        .fold(0.0, f64::max);
    eprintln!("ring radius error {worst:.3e}");
    for x in &sim.particles.position {
        assert!((x.norm() - r_ring).abs() < 1e-3 * r_ring);
    }
}

/// A particle that needs a step below the deepest level allowed (`level_cap`) stops the run
/// with an error that names it and gives its state, so the user can see why (here: 1e-3 au
/// from the star, whose orbit there lasts 2e-4 code units, against a smallest step of 1/4).
/// Without the cap the grid deepens to the step the particle needs (the orbit fraction
/// 1/200 of 2e-4: level 20).
#[test]
fn a_too_small_time_step_names_the_particle_and_its_state() {
    // A 6 × 6 patch of particles (spacing 2e-5) about (1e-3, 0), on circular velocities.
    let (mut pos, mut vel) = (Vec::new(), Vec::new());
    for a in 0..6 {
        for b in 0..6 {
            let x = Vector::<2>::new(1e-3 + 2e-5 * (a as f64 - 2.5), 2e-5 * (b as f64 - 2.5));
            let v = (1.0 / x.norm()).sqrt();
            pos.push(x);
            vel.push(Vector::<2>::new(-x[1], x[0]) * (v / x.norm()));
        }
    }
    let p = Particles::new(pos, vel, vec![1e-10; 36], 2e-5).unwrap();
    let cfg = SimulationConfig {
        neighbours: 12.0,
        pressure: false,
        alpha: 0.0,
        beta: 0.0,
        dt_max: 1.0,
        max_levels: 2,
        level_cap: Some(2),
        ..Default::default()
    };
    let uncapped = SimulationConfig {
        level_cap: None,
        ..cfg.clone()
    };
    let sim = Simulation::new(
        p.clone(),
        vec![PointMass::star(1.0)],
        uncapped,
        Box::new(NoSwitch),
    )
    .expect("the grid deepens");
    let orbit = 2.0 * std::f64::consts::PI * 9.5131e-4_f64.powf(1.5);
    let level = (200.0 / orbit).log2().ceil() as u32;
    assert_eq!(sim.tick_grid_depth(), level, "orbit {orbit:.3e}");
    let err = Simulation::new(p, vec![PointMass::star(1.0)], cfg, Box::new(NoSwitch))
        .err()
        .expect("the step is far too small");
    let text = err.to_string();
    assert!(
        matches!(
            err,
            sph_core::SphError::TimeStepTooSmall { particle: 0, .. }
        ),
        "{text}"
    );
    assert!(
        text.contains("id 0") && text.contains("|r| = 9.5131e-4"),
        "{text}"
    );
}
