//! Hydrodynamic accelerations: pressure (grad-h form) and Monaghan-Gingold artificial viscosity.
//!
//! a_i = −Σ_j m_j [ P_i/(Ω_i ρ_i²) ∇_i W_ij(h_i) + P_j/(Ω_j ρ_j²) ∇_i W_ij(h_j) + Π_ij ∇_i W̄_ij ]
//! with ∇W̄_ij = ½ [∇W_ij(h_i) + ∇W_ij(h_j)] and, for approaching pairs (v_ij·r_ij < 0),
//! Π_ij = (−ᾱ_ij c̄_ij μ_ij + β μ_ij²)/ρ̄_ij, μ_ij = h̄_ij v_ij·r_ij/(r_ij² + 0.01 h̄_ij²)
//! (Monaghan & Gingold 1983; Monaghan 1992), ᾱ_ij = α (f_i + f_j)/2 from the switch.
//! The AV heating rate du_i/dt = ½ Σ_j m_j Π_ij v_ij·∇_i W̄_ij is returned even for an
//! isothermal gas, so the energy AV dissipates can be reported.
//! Each pair term is antisymmetric in i and j, so Σ m_i a_i = 0 to round-off.
//!
//! The loop over neighbours runs in batches of [`BATCH`]: j's data are copied into arrays,
//! every pair term of the batch is computed by one straight-line loop over them (which the
//! compiler turns into vector instructions, four pairs at a time where the processor has
//! AVX2), and the terms are then summed one by one in list order. Each pair's arithmetic,
//! and the order of the sums, are those of a plain loop over the list, so the result is the
//! same to the last bit whatever the vector width.

use crate::Vector;
use crate::boundary::Domain;
use crate::kernel::{Kernel, ScaledKernel};
use crate::particles::NeighbourView;

/// AV parameters.
#[derive(Debug, Clone, Copy)]
pub struct Viscosity {
    pub alpha: f64,
    pub beta: f64,
}

/// Result of the force loop for one particle.
#[derive(Debug, Clone, Copy)]
pub struct HydroForce<const D: usize> {
    pub acceleration: Vector<D>,
    pub av_heating: f64,
    /// max_j [c_i + c_j − 3 min(0, v_ij·r̂_ij)] (Monaghan 1997), for the Courant condition.
    pub signal_speed: f64,
}

/// Neighbours per batch of pair terms.
const BATCH: usize = 16;

/// Hydro acceleration of particle `i` over its symmetric neighbour list.
pub fn hydro_force<const D: usize>(
    kernel: Kernel,
    visc: &Viscosity,
    domain: &Domain<D>,
    view: &NeighbourView<'_, D>,
    i: usize,
    neighbours: &[u32],
) -> HydroForce<D> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has just been found to support AVX2.
        return unsafe { hydro_force_avx2(kernel, visc, domain, view, i, neighbours) };
    }
    hydro_force_for_kernel(kernel, visc, domain, view, i, neighbours)
}

/// [`hydro_force`] compiled for AVX2 (the same operations, four lanes wide).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn hydro_force_avx2<const D: usize>(
    kernel: Kernel,
    visc: &Viscosity,
    domain: &Domain<D>,
    view: &NeighbourView<'_, D>,
    i: usize,
    neighbours: &[u32],
) -> HydroForce<D> {
    hydro_force_for_kernel(kernel, visc, domain, view, i, neighbours)
}

/// One copy of the loop per kernel, so that the kernel's shape is known inside it.
#[inline(always)]
fn hydro_force_for_kernel<const D: usize>(
    kernel: Kernel,
    visc: &Viscosity,
    domain: &Domain<D>,
    view: &NeighbourView<'_, D>,
    i: usize,
    neighbours: &[u32],
) -> HydroForce<D> {
    match kernel {
        Kernel::CubicSpline => {
            hydro_force_batched(Kernel::CubicSpline, visc, domain, view, i, neighbours)
        }
        Kernel::WendlandC2 => {
            hydro_force_batched(Kernel::WendlandC2, visc, domain, view, i, neighbours)
        }
        Kernel::WendlandC4 => {
            hydro_force_batched(Kernel::WendlandC4, visc, domain, view, i, neighbours)
        }
    }
}

/// A batch of neighbours j of particle i: what the pair terms read (r_ij, v_ij and j's
/// [`crate::particles::PairFactors`]) and what they give (one array per output).
struct PairBatch<const D: usize> {
    separation: [[f64; BATCH]; D],
    relative_velocity: [[f64; BATCH]; D],
    inverse_h: [f64; BATCH],
    pressure_term: [f64; BATCH],
    smoothing_length: [f64; BATCH],
    density: [f64; BATCH],
    sound_speed: [f64; BATCH],
    mass: [f64; BATCH],
    av_multiplier: [f64; BATCH],
    /// r_ij²; a pair at zero distance exerts no force.
    distance_sq: [f64; BATCH],
    /// m_j S_ij / r_ij, the pair's acceleration being −(this) r_ij.
    coefficient: [f64; BATCH],
    /// ½ m_j Π_ij v_ij·∇_i W̄_ij (zero for a pair without AV).
    heating: [f64; BATCH],
    /// The largest c_i + c_j − 3 min(0, v_ij·r̂_ij) so far of the pairs in each slot
    /// (−∞ before the first).
    signal_speed: [f64; BATCH],
}

impl<const D: usize> PairBatch<D> {
    /// A batch whose every slot holds a harmless pair (unit distance, unit h, ρ, c and m),
    /// so that the slots past a short list's end compute finite numbers nobody reads.
    fn new() -> Self {
        let one = [1.0; BATCH];
        let mut separation = [[0.0; BATCH]; D];
        separation[0] = one;
        Self {
            separation,
            relative_velocity: [[0.0; BATCH]; D],
            inverse_h: one,
            pressure_term: [0.0; BATCH],
            smoothing_length: one,
            density: one,
            sound_speed: one,
            mass: one,
            av_multiplier: one,
            distance_sq: one,
            coefficient: [0.0; BATCH],
            heating: [0.0; BATCH],
            signal_speed: [f64::NEG_INFINITY; BATCH],
        }
    }
}

/// The force loop, for a kernel known at compile time (see [`hydro_force_for_kernel`]).
#[inline(always)]
fn hydro_force_batched<const D: usize>(
    kernel: Kernel,
    visc: &Viscosity,
    domain: &Domain<D>,
    view: &NeighbourView<'_, D>,
    i: usize,
    neighbours: &[u32],
) -> HydroForce<D> {
    let (p, velocity) = (view.particles, view.velocity);
    let xi = p.position[i];
    let vi = velocity[i];
    let hi = p.smoothing_length[i];
    let rho_i = p.density[i];
    let ci = p.sound_speed[i];
    let pi_term = view.factors[i].pressure_term;
    let fi = p.av_multiplier[i];
    let kernel_i = ScaledKernel::<D>::with_inverse_h(kernel, view.factors[i].inverse_h);
    let mut acc = Vector::<D>::zeros();
    let mut heat = 0.0;
    let mut b = PairBatch::<D>::new();
    for batch in neighbours.chunks(BATCH) {
        let len = batch.len();
        // 1. Copy j's data into the batch.
        for (k, &jj) in batch.iter().enumerate() {
            let j = jj as usize;
            let rij = domain.separation(&xi, &p.position[j]);
            let vij = vi - velocity[j];
            for a in 0..D {
                b.separation[a][k] = rij[a];
                b.relative_velocity[a][k] = vij[a];
            }
            let factors_j = &view.factors[j];
            b.inverse_h[k] = factors_j.inverse_h;
            b.pressure_term[k] = factors_j.pressure_term;
            b.smoothing_length[k] = factors_j.smoothing_length;
            b.density[k] = factors_j.density;
            b.sound_speed[k] = factors_j.sound_speed;
            b.mass[k] = factors_j.mass;
            b.av_multiplier[k] = factors_j.av_multiplier;
        }
        // 2. Every pair term of the batch: no branches, no sums across pairs.
        for k in 0..BATCH {
            // r_ij² and v_ij·r_ij summed over axes in order, as nalgebra's dot product does.
            let mut r2 = b.separation[0][k] * b.separation[0][k];
            let mut vr = b.relative_velocity[0][k] * b.separation[0][k];
            for a in 1..D {
                r2 += b.separation[a][k] * b.separation[a][k];
                vr += b.relative_velocity[a][k] * b.separation[a][k];
            }
            let r = r2.sqrt();
            let inv_r = 1.0 / r;
            let hj = b.smoothing_length[k];
            let dwi = kernel_i.derivative(r);
            let dwj = ScaledKernel::<D>::with_inverse_h(kernel, b.inverse_h[k]).derivative(r);
            let rho_j = b.density[k];
            let mut scalar = pi_term * dwi + b.pressure_term[k] * dwj;
            let cj = b.sound_speed[k];
            let approach = vr * inv_r;
            let signal = ci + cj - 3.0 * approach.min(0.0);
            // Π_ij is evaluated for every pair and kept only for approaching ones.
            let alpha_ij = visc.alpha * 0.5 * (fi + b.av_multiplier[k]);
            let hbar = 0.5 * (hi + hj);
            let mu = hbar * vr / (r2 + 0.01 * hbar * hbar);
            let cbar = 0.5 * (ci + cj);
            let rhobar = 0.5 * (rho_i + rho_j);
            let pi_ij = (-alpha_ij * cbar * mu + visc.beta * mu * mu) / rhobar;
            let dw_bar = 0.5 * (dwi + dwj);
            let viscous = vr < 0.0 && (alpha_ij > 0.0 || visc.beta > 0.0);
            let m_j = b.mass[k];
            scalar = select(viscous, scalar + pi_ij * dw_bar, scalar);
            b.heating[k] = select(viscous, 0.5 * m_j * pi_ij * dw_bar * approach, 0.0);
            b.coefficient[k] = m_j * scalar * inv_r;
            b.distance_sq[k] = r2;
            // The largest signal speed needs no order (a maximum is exact), so it is taken
            // here, slot by slot, over the pairs that count: not past the list's end, not
            // at zero distance.
            // (A compare and a select, not `f64::max`'s NaN handling: the slot never holds a
            // NaN, and a NaN signal is skipped either way.)
            let higher = (k < len) & (r2 != 0.0) & (signal > b.signal_speed[k]);
            b.signal_speed[k] = select(higher, signal, b.signal_speed[k]);
        }
        // 3. The sums, in list order. (Adding the +0 heating of a pair without AV leaves
        // the sum as it was: it starts at +0 and never becomes −0.)
        for k in 0..len {
            if b.distance_sq[k] == 0.0 {
                continue;
            }
            heat += b.heating[k];
            for a in 0..D {
                acc[a] -= b.coefficient[k] * b.separation[a][k];
            }
        }
    }
    HydroForce {
        acceleration: acc,
        av_heating: heat,
        signal_speed: b.signal_speed.iter().fold(2.0 * ci, |v, &s| v.max(s)),
    }
}

/// `if take_first { a } else { b }` for values already computed: a select, not a jump.
#[inline(always)]
fn select(take_first: bool, a: f64, b: f64) -> f64 {
    f64::from_bits(if take_first { a.to_bits() } else { b.to_bits() })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::{Particles, pair_factors};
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
            let alpha_ij = visc.alpha * 0.5 * (fi + fj.av_multiplier);
            let hbar = 0.5 * (hi + fj.smoothing_length);
            let mu = hbar * vr / (r2 + 0.01 * hbar * hbar);
            let cbar = 0.5 * (ci + fj.sound_speed);
            let rhobar = 0.5 * (rho_i + fj.density);
            let pi_ij = (-alpha_ij * cbar * mu + visc.beta * mu * mu) / rhobar;
            let dw_bar = 0.5 * (dwi + dwj);
            if vr < 0.0 && (alpha_ij > 0.0 || visc.beta > 0.0) {
                scalar += pi_ij * dw_bar;
                heat += 0.5 * fj.mass * pi_ij * dw_bar * approach;
            }
            acc -= (fj.mass * scalar * inv_r) * rij;
        }
        HydroForce {
            acceleration: acc,
            av_heating: heat,
            signal_speed: vsig,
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
        }
        // Two particles on the same spot: a pair at zero distance exerts no force.
        p.position[1] = p.position[0];
        (p, velocity)
    }

    fn assert_same_bits<const D: usize>(a: &HydroForce<D>, b: &HydroForce<D>) {
        for k in 0..D {
            assert_eq!(a.acceleration[k].to_bits(), b.acceleration[k].to_bits());
        }
        assert_eq!(a.av_heating.to_bits(), b.av_heating.to_bits());
        assert_eq!(a.signal_speed.to_bits(), b.signal_speed.to_bits());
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
                for visc in [
                    Viscosity {
                        alpha: 1.0,
                        beta: 2.0,
                    },
                    Viscosity {
                        alpha: 0.1,
                        beta: 0.0,
                    },
                ] {
                    for i in [0, 1, 5, 36] {
                        let plain = plain_loop(kernel, &visc, &domain, &view, i, &list);
                        assert!(plain.av_heating != 0.0 && plain.acceleration.norm() > 0.0);
                        // The portable build of the loop and the one the processor gets.
                        let portable =
                            hydro_force_for_kernel(kernel, &visc, &domain, &view, i, &list);
                        let dispatched = hydro_force(kernel, &visc, &domain, &view, i, &list);
                        assert_same_bits(&plain, &portable);
                        assert_same_bits(&plain, &dispatched);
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
}
