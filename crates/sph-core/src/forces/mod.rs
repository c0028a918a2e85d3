//! Hydrodynamic accelerations: pressure (grad-h form) and artificial viscosity.
//!
//! a_i = −Σ_j m_j [ P_i/(Ω_i ρ_i²) ∇_i W_ij(h_i) + P_j/(Ω_j ρ_j²) ∇_i W_ij(h_j) + Π_ij ∇_i W̄_ij ]
//! with ∇W̄_ij = ½ [∇W_ij(h_i) + ∇W_ij(h_j)] and, for approaching pairs (v_ij·r_ij < 0),
//! Π_ij = (−ᾱ_ij c̄_ij μ_ij + β μ_ij²)/ρ̄_ij, μ_ij = h̄_ij v_ij·r_ij/(r_ij² + 0.01 h̄_ij²)
//! (Monaghan & Gingold 1983; Monaghan 1992). The switch's multipliers f_i scale the whole
//! pair term, Π_ij → ((f_i + f_j)/2) Π_ij (Cartwright & Stamatellos 2010, Eq. 2; Balsara 1995;
//! Morris & Monaghan 1997 and Cullen & Dehnen 2010 with β = 2α_i): ᾱ_ij = α f̄_ij and
//! β_ij = β f̄_ij, f̄_ij = (f_i + f_j)/2.
//! A switch may change the pair term's form ([`PairForm`]): the linear term on receding pairs
//! too (the disc form of Lodato & Price 2010), the multiplier on the linear term only (β μ²
//! at full strength whatever the switch says, as in Phantom), or v_ij replaced in Π_ij by the
//! difference of velocities reconstructed to the pair's midpoint with a slope limiter
//! (Frontiere, Raskin & Owen 2017; Rosswog 2020). The default form is the one above; the
//! engine's configuration may write the pair's AV instead as Phantom does, each particle's
//! own signal-speed half on its own kernel gradient with its grad-h factor
//! ([`ViscosityTerms::SignalSpeed`]).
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

//! By idea: this module holds the force loop; [`pair_form`] the forms of the pair's AV,
//! `heating` the AV heating split by term, `tests` the loop's tests.

mod heating;
pub mod pair_form;
#[cfg(test)]
mod tests;

pub use heating::{ViscousHeating, viscous_heating_terms};
pub use pair_form::{PairForm, Reconstruction, ViscosityTerms};

use crate::Vector;
use crate::boundary::Domain;
use crate::kernel::{Kernel, ScaledKernel};
use crate::particles::NeighbourView;
use pair_form::{SignalSpeedHalves, reconstruction_correction};

/// AV parameters.
#[derive(Debug, Clone, Copy)]
pub struct Viscosity {
    pub alpha: f64,
    pub beta: f64,
    /// The form of the pair term, chosen by the switch.
    pub form: PairForm,
}

/// Result of the force loop for one particle.
#[derive(Debug, Clone, Copy)]
pub struct HydroForce<const D: usize> {
    pub acceleration: Vector<D>,
    pub av_heating: f64,
    /// max_j [c_i + c_j − 3 min(0, v_ij·r̂_ij)] (Monaghan 1997), for the Courant condition.
    pub signal_speed: f64,
    /// max(0, max_j (−v_ij·r̂_ij)): the fastest approach of a neighbour, for Phantom's
    /// signal speed c_i + β (this) ([`crate::integrator::CourantSignal::Phantom`]).
    pub approach_speed: f64,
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
    if visc.form != PairForm::default() {
        return match kernel {
            Kernel::CubicSpline => hydro_force_batched::<D, true>(
                Kernel::CubicSpline,
                visc,
                domain,
                view,
                i,
                neighbours,
            ),
            Kernel::WendlandC2 => hydro_force_batched::<D, true>(
                Kernel::WendlandC2,
                visc,
                domain,
                view,
                i,
                neighbours,
            ),
            Kernel::WendlandC4 => hydro_force_batched::<D, true>(
                Kernel::WendlandC4,
                visc,
                domain,
                view,
                i,
                neighbours,
            ),
        };
    }
    match kernel {
        Kernel::CubicSpline => {
            hydro_force_batched::<D, false>(Kernel::CubicSpline, visc, domain, view, i, neighbours)
        }
        Kernel::WendlandC2 => {
            hydro_force_batched::<D, false>(Kernel::WendlandC2, visc, domain, view, i, neighbours)
        }
        Kernel::WendlandC4 => {
            hydro_force_batched::<D, false>(Kernel::WendlandC4, visc, domain, view, i, neighbours)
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
    /// What reconstruction takes off v_ij·r_ij in Π_ij ([`Reconstruction::correction`]);
    /// zero without reconstruction.
    reconstruction: [f64; BATCH],
    /// 1/Ω_j, for the signal-speed terms (one otherwise).
    inverse_omega: [f64; BATCH],
    /// m_j S_ij / r_ij, the pair's acceleration being −(this) r_ij.
    coefficient: [f64; BATCH],
    /// ½ m_j Π_ij v_ij·∇_i W̄_ij (zero for a pair without AV).
    heating: [f64; BATCH],
    /// The largest c_i + c_j − 3 min(0, v_ij·r̂_ij) so far of the pairs in each slot
    /// (−∞ before the first).
    signal_speed: [f64; BATCH],
    /// The largest −v_ij·r̂_ij so far of the pairs in each slot (0 before the first).
    approach_speed: [f64; BATCH],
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
            reconstruction: [0.0; BATCH],
            inverse_omega: one,
            coefficient: [0.0; BATCH],
            heating: [0.0; BATCH],
            signal_speed: [f64::NEG_INFINITY; BATCH],
            approach_speed: [0.0; BATCH],
        }
    }
}

/// The force loop, for a kernel known at compile time (see [`hydro_force_for_kernel`]);
/// `GENERAL` is whether `visc.form` is other than the default: a separate copy of the loop
/// reads the form's options at run time, so that the default form's loop is the plain
/// Monaghan-Gingold one, instruction for instruction.
#[inline(always)]
fn hydro_force_batched<const D: usize, const GENERAL: bool>(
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
    let signal_terms = GENERAL && visc.form.terms == ViscosityTerms::SignalSpeed;
    let inverse_omega_i = if signal_terms { 1.0 / p.omega[i] } else { 1.0 };
    let halves = SignalSpeedHalves {
        alpha: visc.alpha,
        beta: visc.beta,
        linear_term_only: visc.form.linear_term_only,
        disc_form: visc.form.receding_pairs,
    };
    let rec = visc.form.reconstruction.unwrap_or(Reconstruction {
        eta_crit: 0.0,
        eta_fold: 1.0,
    });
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
            if GENERAL && visc.form.reconstruction.is_some() {
                b.reconstruction[k] = reconstruction_correction(&rec, view, i, j, &rij);
            }
            if signal_terms {
                b.inverse_omega[k] = 1.0 / p.omega[j];
            }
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
            // Π_ij is evaluated for every pair and kept only for approaching ones (for every
            // one in the disc form), on the reconstructed v_ij·r_ij where the form asks.
            let vr_av = if GENERAL {
                vr - b.reconstruction[k]
            } else {
                vr
            };
            let alpha_ij = visc.alpha * 0.5 * (fi + b.av_multiplier[k]);
            let beta_switched = visc.beta * 0.5 * (fi + b.av_multiplier[k]);
            let beta_ij = if GENERAL {
                select(visc.form.linear_term_only, visc.beta, beta_switched)
            } else {
                beta_switched
            };
            let hbar = 0.5 * (hi + hj);
            let mu = hbar * vr_av / (r2 + 0.01 * hbar * hbar);
            let cbar = 0.5 * (ci + cj);
            let rhobar = 0.5 * (rho_i + rho_j);
            let approaching = vr_av < 0.0;
            let quadratic = if GENERAL {
                select(approaching, beta_ij * mu * mu, 0.0)
            } else {
                beta_ij * mu * mu
            };
            let pi_ij = (-alpha_ij * cbar * mu + quadratic) / rhobar;
            let dw_bar = 0.5 * (dwi + dwj);
            let applies = if GENERAL {
                approaching | visc.form.receding_pairs
            } else {
                approaching
            };
            let viscous = applies && (alpha_ij > 0.0 || beta_ij > 0.0);
            let m_j = b.mass[k];
            // The pair's AV: Π_ij ∇W̄_ij, or the two signal-speed halves.
            let (av_scalar, av_heating) = if signal_terms {
                let approach_av = vr_av * inv_r;
                let q_i = halves.q_over_rho2(fi, ci, hi, rho_i, approach_av, inv_r);
                let q_j = halves.q_over_rho2(b.av_multiplier[k], cj, hj, rho_j, approach_av, inv_r);
                let g_i = dwi * inverse_omega_i;
                let g_j = dwj * b.inverse_omega[k];
                (q_i * g_i + q_j * g_j, m_j * q_i * g_i * approach)
            } else {
                (pi_ij * dw_bar, 0.5 * m_j * pi_ij * dw_bar * approach)
            };
            scalar = select(viscous, scalar + av_scalar, scalar);
            b.heating[k] = select(viscous, av_heating, 0.0);
            b.coefficient[k] = m_j * scalar * inv_r;
            b.distance_sq[k] = r2;
            // The largest signal speed needs no order (a maximum is exact), so it is taken
            // here, slot by slot, over the pairs that count: not past the list's end, not
            // at zero distance.
            // (A compare and a select, not `f64::max`'s NaN handling: the slot never holds a
            // NaN, and a NaN signal is skipped either way.)
            let higher = (k < len) & (r2 != 0.0) & (signal > b.signal_speed[k]);
            b.signal_speed[k] = select(higher, signal, b.signal_speed[k]);
            let faster = (k < len) & (r2 != 0.0) & (-approach > b.approach_speed[k]);
            b.approach_speed[k] = select(faster, -approach, b.approach_speed[k]);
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
        approach_speed: b.approach_speed.iter().fold(0.0, |v, &s| v.max(s)),
    }
}

/// `if take_first { a } else { b }` for values already computed: a select, not a jump.
#[inline(always)]
pub(crate) fn select(take_first: bool, a: f64, b: f64) -> f64 {
    f64::from_bits(if take_first { a.to_bits() } else { b.to_bits() })
}
