//! The force loop's tests: the batched loop against a plain one, and the pair forms.

use super::*;
use crate::particles::{PairFactors, Particles, pair_factors};
use crate::test_support::uniform;

/// The force loop as a plain loop over the list, one pair at a time: the batched loop
/// must give the same bits (same operations, same order of the sums).
fn plain_loop<const D: usize>(
    kernel: Kernel,
    visc: &Viscosity,
    domain: &Domain<D>,
    view: &NeighbourView<'_, D>,
    i: usize,
    neighbours: &[u32],
) -> HydroForce<D> {
    let (p, velocity) = (view.particles, view.velocity);
    let (xi, vi, hi, rho_i, ci) = (
        p.position[i],
        velocity[i],
        p.smoothing_length[i],
        p.density[i],
        p.sound_speed[i],
    );
    let (pi_term, fi) = (view.factors[i].pressure_term, p.av_multiplier[i]);
    let kernel_i = ScaledKernel::<D>::with_inverse_h(kernel, view.factors[i].inverse_h);
    let (mut acc, mut heat, mut vsig) = (Vector::<D>::zeros(), 0.0, 2.0 * ci);
    let mut fastest_approach: f64 = 0.0;
    for &jj in neighbours {
        let j = jj as usize;
        let rij = domain.separation(&xi, &p.position[j]);
        let r2 = rij.norm_squared();
        if r2 == 0.0 {
            continue;
        }
        let r = r2.sqrt();
        let inv_r = 1.0 / r;
        let fj = view.factors[j];
        let dwi = kernel_i.derivative(r);
        let dwj = ScaledKernel::<D>::with_inverse_h(kernel, fj.inverse_h).derivative(r);
        let mut scalar = pi_term * dwi + fj.pressure_term * dwj;
        let vr = (vi - velocity[j]).dot(&rij);
        let approach = vr * inv_r;
        vsig = vsig.max(ci + fj.sound_speed - 3.0 * approach.min(0.0));
        fastest_approach = fastest_approach.max(-approach);
        let vr_av = match visc.form.reconstruction {
            Some(rec) => vr - reconstruction_correction(&rec, view, i, j, &rij),
            None => vr,
        };
        let alpha_ij = visc.alpha * 0.5 * (fi + fj.av_multiplier);
        let beta_ij = if visc.form.linear_term_only {
            visc.beta
        } else {
            visc.beta * 0.5 * (fi + fj.av_multiplier)
        };
        let hbar = 0.5 * (hi + fj.smoothing_length);
        let mu = hbar * vr_av / (r2 + 0.01 * hbar * hbar);
        let cbar = 0.5 * (ci + fj.sound_speed);
        let rhobar = 0.5 * (rho_i + fj.density);
        let quadratic = if vr_av < 0.0 { beta_ij * mu * mu } else { 0.0 };
        let pi_ij = (-alpha_ij * cbar * mu + quadratic) / rhobar;
        let dw_bar = 0.5 * (dwi + dwj);
        let applies = vr_av < 0.0 || visc.form.receding_pairs;
        if applies && (alpha_ij > 0.0 || beta_ij > 0.0) {
            if visc.form.terms == ViscosityTerms::SignalSpeed {
                // Phantom's force.F90, written out: qrho2 = −½ v_sig (h/r) v·r̂ / ρ per side.
                let projv = vr_av * inv_r;
                let side = |f: f64, c: f64, h: f64, rho: f64| {
                    let beta = if visc.form.linear_term_only {
                        visc.beta
                    } else {
                        visc.beta * f
                    };
                    let reach = if visc.form.receding_pairs {
                        h * inv_r
                    } else {
                        1.0
                    };
                    if projv < 0.0 {
                        -0.5 * (visc.alpha * f * c - beta * projv) * reach * projv / rho
                    } else if visc.form.receding_pairs {
                        -0.5 * visc.alpha * f * c * reach * projv / rho
                    } else {
                        0.0
                    }
                };
                let qi = side(fi, ci, hi, rho_i);
                let qj = side(
                    fj.av_multiplier,
                    fj.sound_speed,
                    fj.smoothing_length,
                    fj.density,
                );
                let (gi, gj) = (dwi / p.omega[i], dwj / p.omega[j]);
                scalar += qi * gi + qj * gj;
                heat += fj.mass * qi * gi * approach;
            } else {
                scalar += pi_ij * dw_bar;
                heat += 0.5 * fj.mass * pi_ij * dw_bar * approach;
            }
        }
        acc -= (fj.mass * scalar * inv_r) * rij;
    }
    HydroForce {
        acceleration: acc,
        av_heating: heat,
        signal_speed: vsig,
        approach_speed: fastest_approach,
    }
}

fn random_particles<const D: usize>(n: usize, seed: u64) -> (Particles<D>, Vec<Vector<D>>) {
    let mut s = seed;
    let vector = |s: &mut u64| Vector::<D>::from_fn(|_, _| uniform(s) - 0.5);
    let position: Vec<_> = (0..n).map(|_| vector(&mut s)).collect();
    let velocity: Vec<_> = (0..n).map(|_| vector(&mut s)).collect();
    let mass = (0..n).map(|_| 0.5 + uniform(&mut s)).collect();
    let mut p = Particles::new(position, velocity.clone(), mass, 0.3).unwrap();
    for i in 0..n {
        p.smoothing_length[i] = 0.2 + 0.3 * uniform(&mut s);
        p.density[i] = 0.5 + uniform(&mut s);
        p.omega[i] = 0.8 + 0.4 * uniform(&mut s);
        p.sound_speed[i] = 0.1 + uniform(&mut s);
        p.pressure[i] = p.sound_speed[i].powi(2) * p.density[i];
        // Some particles with the AV switched off, so both branches of the AV select run.
        p.av_multiplier[i] = if i % 3 == 0 { 0.0 } else { uniform(&mut s) };
        p.velocity_gradient_exact[i] = crate::Matrix::<D>::from_fn(|_, _| uniform(&mut s) - 0.5);
    }
    // Two particles on the same spot: a pair at zero distance exerts no force.
    p.position[1] = p.position[0];
    (p, velocity)
}

/// α and β in both regimes, each with every pair form.
fn test_viscosities() -> Vec<Viscosity> {
    let forms = [
        PairForm::default(),
        PairForm {
            receding_pairs: true,
            ..PairForm::default()
        },
        PairForm {
            linear_term_only: true,
            ..PairForm::default()
        },
        PairForm {
            reconstruction: Some(Reconstruction {
                eta_crit: 0.8,
                eta_fold: 0.2,
            }),
            ..PairForm::default()
        },
        PairForm {
            terms: ViscosityTerms::SignalSpeed,
            ..PairForm::default()
        },
        PairForm {
            terms: ViscosityTerms::SignalSpeed,
            receding_pairs: true,
            ..PairForm::default()
        },
        PairForm {
            terms: ViscosityTerms::SignalSpeed,
            linear_term_only: true,
            ..PairForm::default()
        },
    ];
    let mut out = Vec::new();
    for (alpha, beta) in [(1.0, 2.0), (0.1, 0.0)] {
        for form in forms {
            out.push(Viscosity { alpha, beta, form });
        }
    }
    out
}

fn assert_same_bits<const D: usize>(a: &HydroForce<D>, b: &HydroForce<D>) {
    for k in 0..D {
        assert_eq!(a.acceleration[k].to_bits(), b.acceleration[k].to_bits());
    }
    assert_eq!(a.av_heating.to_bits(), b.av_heating.to_bits());
    assert_eq!(a.signal_speed.to_bits(), b.signal_speed.to_bits());
    assert_eq!(a.approach_speed.to_bits(), b.approach_speed.to_bits());
}

fn assert_close<const D: usize>(a: &HydroForce<D>, b: &HydroForce<D>, tolerance: f64) {
    let scale = a.acceleration.norm();
    assert!(
        (a.acceleration - b.acceleration).norm() <= tolerance * scale,
        "{:?} against {:?}",
        a.acceleration,
        b.acceleration
    );
    assert!((a.av_heating - b.av_heating).abs() <= tolerance * a.av_heating.abs());
    assert_eq!(a.signal_speed.to_bits(), b.signal_speed.to_bits());
    assert_eq!(a.approach_speed.to_bits(), b.approach_speed.to_bits());
}

fn batched_equals_plain<const D: usize>() {
    // 37 particles: two full batches and a partial one.
    let (p, velocity) = random_particles::<D>(37, 7 + D as u64);
    let factors: Vec<_> = (0..p.len()).map(|i| pair_factors(&p, i)).collect();
    let view = NeighbourView {
        particles: &p,
        velocity: &velocity,
        factors: &factors,
    };
    let list: Vec<u32> = (0..p.len() as u32).collect();
    let mut side = Vector::<D>::zeros();
    side.fill(1.5);
    let periodic = Domain::periodic(-side * 0.5, side * 0.5).unwrap();
    for kernel in [Kernel::CubicSpline, Kernel::WendlandC2, Kernel::WendlandC4] {
        for domain in [Domain::open(), periodic] {
            for visc in test_viscosities() {
                for i in [0, 1, 5, 36] {
                    let plain = plain_loop(kernel, &visc, &domain, &view, i, &list);
                    // In the signal-speed terms a particle is heated by its own half alone,
                    // none where its multiplier is zero.
                    let own_half_off =
                        visc.form.terms == ViscosityTerms::SignalSpeed && p.av_multiplier[i] == 0.0;
                    assert!(plain.av_heating != 0.0 || own_half_off);
                    assert!(plain.acceleration.norm() > 0.0);
                    // The portable build of the loop and the one the processor gets.
                    let portable = hydro_force_for_kernel(kernel, &visc, &domain, &view, i, &list);
                    let dispatched = hydro_force(kernel, &visc, &domain, &view, i, &list);
                    assert_same_bits(&portable, &dispatched);
                    if visc.form.terms == ViscosityTerms::SignalSpeed {
                        // The plain loop writes Phantom's expressions as Phantom does, in
                        // another order of operations: the same to round-off.
                        assert_close(&plain, &portable, 1e-13);
                    } else {
                        assert_same_bits(&plain, &portable);
                    }
                }
            }
        }
    }
}

#[test]
fn batched_force_loop_gives_the_plain_loops_bits_in_2d() {
    batched_equals_plain::<2>();
}

#[test]
fn batched_force_loop_gives_the_plain_loops_bits_in_3d() {
    batched_equals_plain::<3>();
}

/// A particle and its neighbours in a linear velocity field v = V x, no pressure, with
/// every exact gradient set to V; returns the viscous acceleration of particle 0 under
/// `form` and without it.
fn linear_field_force(form: PairForm) -> (Vector<2>, Vector<2>) {
    let (mut p, _) = random_particles::<2>(30, 11);
    let v_grad = crate::Matrix::<2>::new(-0.3, 0.2, -0.5, 0.1);
    p.position[1] = p.position[0] + Vector::<2>::new(0.05, 0.0);
    for i in 0..p.len() {
        p.pressure[i] = 0.0;
        p.av_multiplier[i] = 1.0;
        p.velocity_gradient_exact[i] = v_grad;
    }
    let velocity: Vec<_> = p.position.iter().map(|x| v_grad * x).collect();
    let factors: Vec<_> = (0..p.len()).map(|i| pair_factors(&p, i)).collect();
    let view = NeighbourView {
        particles: &p,
        velocity: &velocity,
        factors: &factors,
    };
    let list: Vec<u32> = (1..p.len() as u32).collect();
    let run = |form| {
        let visc = Viscosity {
            alpha: 1.0,
            beta: 2.0,
            form,
        };
        hydro_force(Kernel::CubicSpline, &visc, &Domain::open(), &view, 0, &list).acceleration
    };
    (run(form), run(PairForm::default()))
}

#[test]
fn reconstruction_removes_the_viscosity_of_a_linear_velocity_field() {
    // With V exact, v_ij·r_ij = r_ij·V r_ij = a_i = a_j, so Φ = 1 and ṽ_ij·r_ij = 0 up
    // to round-off: no AV at all (damping of close pairs off).
    let form = PairForm {
        reconstruction: Some(Reconstruction {
            eta_crit: 0.0,
            eta_fold: 0.2,
        }),
        ..PairForm::default()
    };
    let (reconstructed, plain) = linear_field_force(form);
    assert!(
        plain.norm() > 1e-3,
        "the field must give AV without it: {plain}"
    );
    assert!(
        reconstructed.norm() < 1e-12 * plain.norm(),
        "{reconstructed} against {plain}"
    );
}

#[test]
fn the_limiter_is_van_leers_and_symmetric() {
    let rec = Reconstruction {
        eta_crit: 0.0,
        eta_fold: 0.2,
    };
    // A = 1: Φ = 1, the whole ½(a_i + a_j); A = 3: Φ = 12/16; opposite signs: Φ = 0.
    assert_eq!(rec.correction(2.0, 2.0, 1.0, 1.0, 1.0), 2.0);
    assert!((rec.correction(3.0, 1.0, 1.0, 1.0, 1.0) - 0.75 * 2.0).abs() < 1e-15);
    assert_eq!(
        rec.correction(3.0, 1.0, 1.0, 1.0, 1.0),
        rec.correction(1.0, 3.0, 1.0, 1.0, 1.0)
    );
    assert_eq!(rec.correction(-1.0, 2.0, 1.0, 1.0, 1.0), 0.0);
    // MAGMA2's damping: at η = η_crit − η_fold the limiter falls by e^-1.
    let damped = Reconstruction {
        eta_crit: 0.5,
        eta_fold: 0.2,
    };
    let ratio =
        damped.correction(2.0, 2.0, 0.3, 1.0, 1.0) / rec.correction(2.0, 2.0, 0.3, 1.0, 1.0);
    assert!((ratio - (-1.0f64).exp()).abs() < 1e-14, "{ratio}");
}

#[test]
fn the_disc_form_acts_on_receding_pairs() {
    // Two particles receding: no AV in the default form; in the disc form the linear term
    // −ᾱ c̄ μ/ρ̄ with μ > 0, which pulls them together (a brake on the separation).
    let mut p = Particles::<2>::new(
        vec![Vector::<2>::zeros(), Vector::<2>::new(0.1, 0.0)],
        vec![Vector::<2>::zeros(), Vector::<2>::new(0.05, 0.0)],
        vec![1.0, 1.0],
        0.1,
    )
    .unwrap();
    for i in 0..2 {
        p.density[i] = 1.0;
        p.omega[i] = 1.0;
        p.sound_speed[i] = 1.0;
        p.pressure[i] = 0.0;
    }
    let velocity = p.velocity.clone();
    let factors: Vec<_> = (0..2).map(|i| pair_factors(&p, i)).collect();
    let view = NeighbourView {
        particles: &p,
        velocity: &velocity,
        factors: &factors,
    };
    let force = |form| {
        let visc = Viscosity {
            alpha: 1.0,
            beta: 2.0,
            form,
        };
        hydro_force(Kernel::CubicSpline, &visc, &Domain::open(), &view, 0, &[1])
    };
    assert_eq!(
        force(PairForm::default()).acceleration,
        Vector::<2>::zeros()
    );
    let disc = force(PairForm {
        receding_pairs: true,
        ..PairForm::default()
    });
    assert!(disc.acceleration[0] > 0.0, "{}", disc.acceleration);
    assert!(disc.av_heating > 0.0);
}

/// Random particles with no pressure and every multiplier `f`, viewed with their own
/// velocities; `run` gives the hydro force of particle 0 over the rest for α, β and a form.
fn pressureless_with_multiplier(f: f64) -> (Particles<2>, Vec<Vector<2>>, Vec<PairFactors>) {
    let (mut q, velocity) = random_particles::<2>(40, 5);
    for i in 0..q.len() {
        q.pressure[i] = 0.0;
        q.av_multiplier[i] = f;
    }
    let factors: Vec<_> = (0..q.len()).map(|i| pair_factors(&q, i)).collect();
    (q, velocity, factors)
}

fn force_of_0(
    q: &Particles<2>,
    velocity: &[Vector<2>],
    factors: &[PairFactors],
    alpha: f64,
    beta: f64,
    form: PairForm,
) -> HydroForce<2> {
    let view = NeighbourView {
        particles: q,
        velocity,
        factors,
    };
    let list: Vec<u32> = (1..q.len() as u32).collect();
    let visc = Viscosity { alpha, beta, form };
    hydro_force(Kernel::CubicSpline, &visc, &Domain::open(), &view, 0, &list)
}

#[test]
fn a_multiplier_of_one_half_halves_the_whole_viscous_term() {
    // Eq. (2): Π_ij → f̄_ij Π_ij. With no pressure the acceleration is Σ of Π_ij terms
    // alone, and halving every term (a power of two) halves the sum to the last bit.
    let (q, v, fac) = pressureless_with_multiplier(0.5);
    let (q1, v1, fac1) = pressureless_with_multiplier(1.0);
    let form = PairForm::default();
    let half = force_of_0(&q, &v, &fac, 1.0, 2.0, form);
    let full = force_of_0(&q1, &v1, &fac1, 1.0, 2.0, form);
    assert!(full.acceleration.norm() > 0.0 && full.av_heating > 0.0);
    for k in 0..2 {
        assert_eq!(
            half.acceleration[k].to_bits(),
            (0.5 * full.acceleration[k]).to_bits()
        );
    }
    assert_eq!(half.av_heating.to_bits(), (0.5 * full.av_heating).to_bits());
}

#[test]
fn the_linear_only_form_halves_the_linear_term_and_keeps_the_quadratic_one() {
    let (q, v, fac) = pressureless_with_multiplier(0.5);
    let (q1, v1, fac1) = pressureless_with_multiplier(1.0);
    let linear_only = PairForm {
        linear_term_only: true,
        ..PairForm::default()
    };
    let switched = force_of_0(&q, &v, &fac, 1.0, 2.0, linear_only);
    // ᾱ = ½ and β = 2 exactly: the unswitched pair term with α = ½, β = 2, bit for bit.
    assert_same_bits(
        &switched,
        &force_of_0(&q1, &v1, &fac1, 0.5, 2.0, PairForm::default()),
    );
    // And the sum of half the unswitched linear term and the whole quadratic one.
    let linear = force_of_0(&q1, &v1, &fac1, 1.0, 0.0, PairForm::default());
    let quadratic = force_of_0(&q1, &v1, &fac1, 0.0, 2.0, PairForm::default());
    let expected = 0.5 * linear.acceleration + quadratic.acceleration;
    assert!(quadratic.acceleration.norm() > 0.1 * linear.acceleration.norm());
    assert!(
        (switched.acceleration - expected).norm() < 1e-12 * expected.norm(),
        "{} against {expected}",
        switched.acceleration
    );
}

#[test]
fn the_heating_split_adds_up_to_the_heating_and_scales_with_the_switch() {
    for f in [0.5, 1.0] {
        let (q, v, fac) = pressureless_with_multiplier(f);
        let view = NeighbourView {
            particles: &q,
            velocity: &v,
            factors: &fac,
        };
        let list: Vec<u32> = (1..q.len() as u32).collect();
        for visc in test_viscosities() {
            let total = force_of_0(&q, &v, &fac, visc.alpha, visc.beta, visc.form).av_heating;
            let split =
                viscous_heating_terms(Kernel::CubicSpline, &visc, &Domain::open(), &view, 0, &list);
            let sum = split.linear + split.quadratic;
            assert!(
                (sum - total).abs() <= 1e-12 * total.abs(),
                "{visc:?}, f = {f}: {sum} against {total}"
            );
            if visc.beta == 0.0 {
                assert_eq!(split.quadratic, 0.0);
                assert_eq!(split.quadratic_unswitched, 0.0);
            } else if visc.form.linear_term_only || f == 1.0 {
                assert_eq!(split.quadratic, split.quadratic_unswitched);
            } else {
                // β f̄ μ² against β μ² on the same pairs: f̄ = ½.
                assert!(split.quadratic > 0.0);
                let ratio = split.quadratic / split.quadratic_unswitched;
                assert!((ratio - 0.5).abs() < 1e-14, "{visc:?}: {ratio}");
            }
        }
    }
}

/// Two particles alike (h, ρ, c, Ω, f = 1, no pressure) at distance r, receding at speed u
/// along the line between them.
fn receding_pair(omega: f64) -> (Particles<3>, Vec<Vector<3>>, Vec<PairFactors>) {
    let r = 0.37;
    let position = vec![Vector::<3>::zeros(), Vector::<3>::new(r, 0.0, 0.0)];
    let velocity = vec![
        Vector::<3>::new(-0.1, 0.0, 0.0),
        Vector::<3>::new(0.1, 0.0, 0.0),
    ];
    let mut p = Particles::new(position, velocity.clone(), vec![0.7, 0.7], 0.3).unwrap();
    for i in 0..2 {
        p.smoothing_length[i] = 0.3;
        p.density[i] = 1.3;
        p.omega[i] = omega;
        p.sound_speed[i] = 0.2;
    }
    let factors = (0..2).map(|i| pair_factors(&p, i)).collect();
    (p, velocity, factors)
}

#[test]
fn phantoms_disc_form_is_ours_over_omega_without_the_softening_of_mu() {
    // On a pair alike, Phantom's disc form gives −α c (h/r) (v·r̂) ∂W/∂r /(Ω ρ) and ours
    // −α c h (v·r)/(r² + 0.01 h²) ∂W/∂r / ρ: in the ratio (r² + 0.01 h²)/(Ω r²), exactly.
    let (r, h) = (0.37_f64, 0.3_f64);
    for omega in [1.0, 0.85] {
        let (p, v, factors) = receding_pair(omega);
        let view = NeighbourView {
            particles: &p,
            velocity: &v,
            factors: &factors,
        };
        let force = |terms: ViscosityTerms| {
            let visc = Viscosity {
                alpha: 1.0,
                beta: 2.0,
                form: PairForm {
                    receding_pairs: true,
                    terms,
                    ..PairForm::default()
                },
            };
            hydro_force(Kernel::CubicSpline, &visc, &Domain::open(), &view, 0, &[1]).acceleration
        };
        let ours = force(ViscosityTerms::MonaghanGingold);
        let phantom = force(ViscosityTerms::SignalSpeed);
        // Receding, the pair is pulled together (x-acceleration of the particle at 0 > 0).
        assert!(
            ours[0] > 0.0 && ours[1] == 0.0 && ours[2] == 0.0,
            "{ours:?}"
        );
        let expected = (r * r + 0.01 * h * h) / (omega * r * r);
        assert!(
            (phantom[0] / ours[0] - expected).abs() < 1e-14,
            "Ω = {omega}: {} against {expected}",
            phantom[0] / ours[0]
        );
        // Phantom's standard form leaves receding pairs alone.
        assert_eq!(
            hydro_force(
                Kernel::CubicSpline,
                &Viscosity {
                    alpha: 1.0,
                    beta: 2.0,
                    form: PairForm {
                        terms: ViscosityTerms::SignalSpeed,
                        ..PairForm::default()
                    },
                },
                &Domain::open(),
                &view,
                0,
                &[1],
            )
            .acceleration
            .norm(),
            0.0
        );
    }
}

#[test]
fn phantoms_standard_form_on_an_approaching_pair_is_its_signal_speed() {
    // Approaching at u = v·r̂ < 0: a_i = −2 m (−½ (α c − β u) u / ρ) ∂W/∂r /Ω r̂, each side
    // alike, the signal speed α c − β u.
    let (mut p, mut v, _) = receding_pair(0.9);
    v.swap(0, 1);
    p.velocity.clone_from(&v);
    let factors: Vec<_> = (0..2).map(|i| pair_factors(&p, i)).collect();
    let view = NeighbourView {
        particles: &p,
        velocity: &v,
        factors: &factors,
    };
    let (alpha, beta, c, rho, m, omega, u) = (0.7, 2.0, 0.2, 1.3, 0.7, 0.9, -0.2);
    let dw = Kernel::CubicSpline.derivative::<3>(0.37, 0.3);
    let visc = Viscosity {
        alpha,
        beta,
        form: PairForm {
            terms: ViscosityTerms::SignalSpeed,
            ..PairForm::default()
        },
    };
    let a = hydro_force(Kernel::CubicSpline, &visc, &Domain::open(), &view, 0, &[1]).acceleration;
    // r̂ points from j to i: −x.
    let expected = -(m * 2.0 * (-0.5 * (alpha * c - beta * u) * u / rho) * dw / omega) * -1.0;
    assert!(
        (a[0] - expected).abs() < 1e-14 * expected.abs(),
        "{} against {expected}",
        a[0]
    );
}

/// The AV's work on the gas is its heating: Σ_i m_i (v_i·a_i^AV + du_i/dt) = 0, for the
/// signal-speed terms (whose heating is each particle's own half) in both forms.
#[test]
fn the_signal_speed_terms_heat_what_they_take_from_the_motion() {
    let (p, velocity) = random_particles::<3>(30, 11);
    let factors: Vec<_> = (0..p.len()).map(|i| pair_factors(&p, i)).collect();
    let view = NeighbourView {
        particles: &p,
        velocity: &velocity,
        factors: &factors,
    };
    for receding_pairs in [false, true] {
        let form = PairForm {
            terms: ViscosityTerms::SignalSpeed,
            receding_pairs,
            ..PairForm::default()
        };
        let (mut work, mut heat, mut scale) = (0.0, 0.0, 0.0);
        for (i, v_i) in velocity.iter().enumerate() {
            let list: Vec<u32> = (0..p.len() as u32).filter(|&j| j as usize != i).collect();
            let with = |alpha: f64, beta: f64| {
                hydro_force(
                    Kernel::CubicSpline,
                    &Viscosity { alpha, beta, form },
                    &Domain::open(),
                    &view,
                    i,
                    &list,
                )
            };
            let (viscous, inviscid) = (with(1.0, 2.0), with(0.0, 0.0));
            let a_av = viscous.acceleration - inviscid.acceleration;
            work += p.mass[i] * v_i.dot(&a_av);
            heat += p.mass[i] * viscous.av_heating;
            scale += p.mass[i] * viscous.av_heating.abs();
        }
        assert!(heat > 0.0, "{heat}");
        assert!((work + heat).abs() < 1e-12 * scale, "{work} + {heat}");
    }
}
