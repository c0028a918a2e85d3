//! Density by summation on a uniform lattice: ρ = m/Δ^D far from the edges.
mod common;
use sph_core::switch::NoSwitch;
use sph_core::{Particles, Simulation, SimulationConfig};

fn lattice_density<const D: usize>(n: usize, neighbours: f64) -> f64 {
    let pos = common::lattice::<D>(n);
    let count = pos.len();
    let vel = vec![sph_core::Vector::<D>::zeros(); count];
    let p = Particles::new(pos.clone(), vel, vec![1.0; count], 1.0).unwrap();
    let cfg = SimulationConfig {
        neighbours,
        pressure: false,
        alpha: 0.0,
        beta: 0.0,
        ..Default::default()
    };
    let sim = Simulation::new(p, vec![], cfg, Box::new(NoSwitch)).unwrap();
    // Worst relative error over particles at least 3 spacings from every edge.
    let centre = (n as f64 - 1.0) / 2.0;
    let mut worst: f64 = 0.0;
    for (i, x) in pos.iter().enumerate() {
        if x.iter().all(|&c| (c - centre).abs() <= centre - 4.0) {
            worst = worst.max((sim.particles.density[i] - 1.0).abs());
        }
    }
    worst
}

#[test]
fn uniform_lattice_density_within_one_percent() {
    let e2 = lattice_density::<2>(30, 50.0);
    assert!(e2 < 0.01, "2D lattice density error {e2}");
    let e3 = lattice_density::<3>(14, 58.0);
    assert!(e3 < 0.01, "3D lattice density error {e3}");
}

#[test]
fn random_particles_reach_the_target_neighbour_number() {
    // h is solved so that the *expected* count in 2h is N_neib; the actual count of a
    // random set scatters about it by Poisson noise, so check the mean within 10 %.
    let pos = common::random_box::<2>(3000, 1.0, 7);
    let n = pos.len();
    let p = Particles::new(
        pos.clone(),
        vec![sph_core::Vector::<2>::zeros(); n],
        vec![1.0; n],
        0.05,
    )
    .unwrap();
    let cfg = SimulationConfig {
        neighbours: 50.0,
        pressure: false,
        alpha: 0.0,
        beta: 0.0,
        ..Default::default()
    };
    let sim = Simulation::new(p, vec![], cfg, Box::new(NoSwitch)).unwrap();
    let inner: Vec<f64> = (0..n)
        .filter(|&i| pos[i].iter().all(|&c| c > 0.2 && c < 0.8))
        .map(|i| sim.particles.neighbour_count[i] as f64)
        .collect();
    let mean = inner.iter().sum::<f64>() / inner.len() as f64;
    assert!((mean - 50.0).abs() < 5.0, "mean neighbour count {mean}");
}

/// Relaxes `count` random particles of equal mass in the periodic unit box into a glass:
/// isothermal pressure (c = 1) with AV, and every `interval` the velocities are removed (the
/// run restarted from rest), for `rounds` rounds. Returns the largest and the rms relative
/// deviation of the particles' densities from the box's mean density N m / V.
fn glass_density_error<const D: usize>(
    count: usize,
    neighbours: f64,
    rounds: usize,
    interval: f64,
) -> (f64, f64) {
    let mut pos = common::random_box::<D>(count, 1.0, 5);
    let mass = 1.0 / count as f64;
    let cfg = SimulationConfig {
        neighbours,
        pressure: true,
        sound_speed: sph_core::eos::SoundSpeed::Uniform { sound_speed: 1.0 },
        alpha: 1.0,
        beta: 2.0,
        dt_max: interval,
        stepping: sph_core::TimeStepping::Global,
        periodic_box: Some((vec![0.0; D], vec![1.0; D])),
        ..Default::default()
    };
    let h0 = 0.5 * (neighbours / count as f64).powf(1.0 / D as f64);
    let mut h = vec![h0; count];
    let mut density = Vec::new();
    for _ in 0..rounds {
        let vel = vec![sph_core::Vector::<D>::zeros(); count];
        let mut p = Particles::new(pos, vel, vec![mass; count], h0).unwrap();
        p.smoothing_length = h;
        let mut sim = Simulation::new(p, vec![], cfg.clone(), Box::new(NoSwitch)).unwrap();
        sim.advance_block().unwrap();
        // Densities at rest in the final positions.
        sim.refresh().unwrap();
        pos = sim.particles.position.clone();
        h = sim.particles.smoothing_length.clone();
        density = sim.particles.density.clone();
    }
    let dev: Vec<f64> = density.iter().map(|&r| r - 1.0).collect();
    let worst = dev.iter().fold(0.0_f64, |w, d| w.max(d.abs()));
    let rms = (dev.iter().map(|d| d * d).sum::<f64>() / count as f64).sqrt();
    (worst, rms)
}

/// A glass (random particles relaxed under pressure in a periodic box, 20 rounds of 0.1
/// sound-crossing times of the box, restarted from rest each round) has the box's mean
/// density to within 1 % rms, in 2D and 3D; after the first round it still deviates by
/// 5-7 % rms. The relaxation levels off by round 15 (we measure rms 0.18 % in 2D and 0.36 %
/// in 3D, the largest single deviation 0.56 % and 1.6 %): the remaining scatter is the glass's own
/// disorder seen through the cubic spline's summation error, not slow convergence. So every
/// particle is also held within 2 %, which the 3D glass needs (its worst particle is over
/// the 1 % the issue names for the mean).
#[test]
fn glass_density_within_one_percent() {
    for (d, (worst, rms)) in [
        (2, glass_density_error::<2>(1600, 50.0, 20, 0.1)),
        (3, glass_density_error::<3>(4096, 58.0, 20, 0.1)),
    ] {
        eprintln!("{d}D glass: worst {worst:.4}, rms {rms:.4}");
        assert!(rms < 0.01, "{d}D glass rms density error {rms}");
        assert!(worst < 0.02, "{d}D glass worst density error {worst}");
    }
}
