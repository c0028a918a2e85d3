//! A linear velocity field v = A x: the linearly exact estimator recovers A to round-off on
//! random particles; the kernel estimate of the paper's Eqs. (4)-(5) recovers ∇·v and ∇×v
//! on a lattice (where its zeroth-order error vanishes by symmetry) to 1 %.
mod common;
use sph_core::particles::{curl_magnitude, divergence};
use sph_core::switch::NoSwitch;
use sph_core::{Matrix, Particles, Simulation, SimulationConfig, Vector};

fn run<const D: usize>(pos: Vec<Vector<D>>, a: Matrix<D>, h0: f64) -> Simulation<D> {
    let n = pos.len();
    let vel: Vec<Vector<D>> = pos.iter().map(|x| a * x).collect();
    let p = Particles::new(pos, vel, vec![1.0; n], h0).unwrap();
    let cfg = SimulationConfig {
        neighbours: if D == 2 { 50.0 } else { 58.0 },
        pressure: false,
        alpha: 0.0,
        beta: 0.0,
        ..Default::default()
    };
    let mut sim = Simulation::new(p, vec![], cfg, Box::new(NoSwitch)).unwrap();
    // NoSwitch does not read the linearly exact estimates; a refresh computes them all.
    sim.refresh().unwrap();
    sim
}

fn interior<const D: usize>(x: &Vector<D>, lo: f64, hi: f64) -> bool {
    x.iter().all(|&c| c > lo && c < hi)
}

#[test]
fn exact_estimator_recovers_a_linear_field_2d_and_3d() {
    let a2 = Matrix::<2>::new(0.3, -1.1, 0.7, -0.4);
    let sim = run(common::random_box::<2>(2000, 1.0, 3), a2, 0.05);
    let mut checked = 0;
    for i in 0..sim.particles.len() {
        if interior(&sim.particles.position[i], 0.2, 0.8) {
            let err = (sim.particles.velocity_gradient_exact[i] - a2).norm();
            assert!(err < 1e-10 * a2.norm(), "particle {i}: error {err}");
            checked += 1;
        }
    }
    assert!(checked > 500);
    let a3 = Matrix::<3>::new(0.1, 0.5, -0.2, -0.5, 0.3, 0.9, 0.4, -0.6, -0.25);
    let sim = run(common::random_box::<3>(4000, 1.0, 5), a3, 0.1);
    for i in 0..sim.particles.len() {
        if interior(&sim.particles.position[i], 0.3, 0.7) {
            let err = (sim.particles.velocity_gradient_exact[i] - a3).norm();
            assert!(err < 1e-10 * a3.norm(), "3D particle {i}: error {err}");
        }
    }
}

#[test]
fn kernel_estimate_of_div_and_curl_on_a_lattice() {
    // ∇·v = tr A = −0.1, |∇×v| = |A_yx − A_xy| = 1.8.
    let a = Matrix::<2>::new(0.3, -1.1, 0.7, -0.4);
    let sim = run(common::lattice::<2>(30), a, 1.0);
    for i in 0..sim.particles.len() {
        if interior(&sim.particles.position[i], 5.0, 24.0) {
            let g = &sim.particles.velocity_gradient[i];
            assert!(
                (divergence(g) - a.trace()).abs() < 0.01 * a.norm(),
                "div {}",
                divergence(g)
            );
            assert!(
                (curl_magnitude(g) - 1.8).abs() < 0.01 * 1.8,
                "curl {}",
                curl_magnitude(g)
            );
        }
    }
}

#[test]
fn kernel_estimate_is_summed_only_where_something_reads_it() {
    // NoSwitch reads no gradient, so a step leaves the kernel estimate at zero; with AV
    // gated on ∇·v < 0 the step needs it and sums it (the lattice field of the test above).
    let a = Matrix::<2>::new(0.3, -1.1, 0.7, -0.4);
    let pos = common::lattice::<2>(30);
    let n = pos.len();
    let vel: Vec<Vector<2>> = pos.iter().map(|x| a * x).collect();
    let start = |gated: bool| {
        let p = Particles::new(pos.clone(), vel.clone(), vec![1.0; n], 1.0).unwrap();
        let cfg = SimulationConfig {
            pressure: false,
            av_only_where_converging: gated,
            ..Default::default()
        };
        Simulation::new(p, vec![], cfg, Box::new(NoSwitch)).unwrap()
    };
    let ungated = start(false);
    assert!(
        ungated
            .particles
            .velocity_gradient
            .iter()
            .all(|g| g.norm() == 0.0)
    );
    let gated = start(true);
    let mut checked = 0;
    for i in 0..n {
        if interior(&gated.particles.position[i], 5.0, 24.0) {
            let div = divergence(&gated.particles.velocity_gradient[i]);
            assert!((div - a.trace()).abs() < 0.01 * a.norm(), "div {div}");
            checked += 1;
        }
    }
    assert!(checked > 300);
}
