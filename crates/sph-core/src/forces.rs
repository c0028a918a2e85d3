//! Hydrodynamic accelerations: pressure (grad-h form) and Monaghan-Gingold artificial viscosity.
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
//! (Frontiere, Raskin & Owen 2017; Rosswog 2020). The default form is the one above.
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
    /// The form of the pair term, chosen by the switch.
    pub form: PairForm,
}

/// How Π_ij is formed. The default is Monaghan-Gingold on approaching pairs, the switch
/// multiplying both terms (Eq. 2 of Cartwright & Stamatellos 2010).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PairForm {
    /// Apply the linear term −ᾱ c̄ μ_ij to receding pairs as well (the quadratic term stays on
    /// approaching pairs): the disc form of Lodato & Price (2010; Phantom's disc
    /// viscosity). μ_ij already carries their factor h/|r_ij|.
    pub receding_pairs: bool,
    /// The switch multiplies the linear term only: β_ij = β on every approaching pair,
    /// whatever f_i and f_j (Phantom's form, which Chen & Nixon 2025 set against β ∝ α).
    pub linear_term_only: bool,
    /// Π_ij from velocities reconstructed to the pair's midpoint (see [`Reconstruction`]).
    pub reconstruction: Option<Reconstruction>,
}

/// Linear reconstruction of the velocities to the midpoint of a pair, with a slope limiter
/// (Frontiere, Raskin & Owen 2017; Rosswog 2020, MAGMA2):
/// with r_ij = x_i − x_j and V the linearly exact velocity gradient (∂v_a/∂x_b),
/// ṽ_ij = v_ij − ½ Φ_ij (V_i + V_j) r_ij, so in Π_ij
/// ṽ_ij·r_ij = v_ij·r_ij − ½ Φ_ij (a_i + a_j), a_k = r_ij·V_k r_ij.
/// The van Leer limiter of A_ij = a_i/a_j, Φ_ij = max(0, min(1, 4A/(1 + A)²)), is
/// 4 a_i a_j/(a_i + a_j)² where a_i a_j > 0 and 0 otherwise (symmetric in i and j, so the pair
/// force stays antisymmetric). MAGMA2's damping for close pairs multiplies Φ_ij by
/// exp(−((η_ij − η_crit)/η_fold)²) where η_ij = min(r_ij/h_i, r_ij/h_j) < η_crit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reconstruction {
    /// η_crit (0: no damping).
    pub eta_crit: f64,
    /// η_fold.
    pub eta_fold: f64,
}

impl Reconstruction {
    /// Φ_ij ½ (a_i + a_j): what reconstruction takes off v_ij·r_ij, for a pair at distance
    /// `r` with smoothing lengths `hi`, `hj`.
    #[inline(always)]
    pub fn correction(&self, a_i: f64, a_j: f64, r: f64, hi: f64, hj: f64) -> f64 {
        let sum = a_i + a_j;
        let mut phi = if a_i * a_j > 0.0 {
            4.0 * a_i * a_j / (sum * sum)
        } else {
            0.0
        };
        let eta = (r / hi).min(r / hj);
        if eta < self.eta_crit {
            let x = (eta - self.eta_crit) / self.eta_fold;
            phi *= (-x * x).exp();
        }
        0.5 * phi * sum
    }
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

/// Particle i's AV heating rate du_i/dt = ½ Σ_j m_j Π_ij v_ij·∇_i W̄_ij split by the term of
/// Π_ij it comes from, to show which term does the work.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ViscousHeating {
    /// From −ᾱ_ij c̄_ij μ_ij/ρ̄_ij.
    pub linear: f64,
    /// From β_ij μ_ij²/ρ̄_ij, as the run's form sets β_ij.
    pub quadratic: f64,
    /// From β μ_ij²/ρ̄_ij with the switch off that term (f̄_ij = 1, the linear-only form):
    /// what the quadratic term would dissipate on the same pairs without Eq. (2).
    pub quadratic_unswitched: f64,
}

/// [`ViscousHeating`] of particle `i`: the pair terms of [`hydro_force`], one at a time (a
/// diagnostic, not the force loop, which sums the two terms in one Π_ij; the parts add up to
/// its `av_heating` to round-off).
pub fn viscous_heating_terms<const D: usize>(
    kernel: Kernel,
    visc: &Viscosity,
    domain: &Domain<D>,
    view: &NeighbourView<'_, D>,
    i: usize,
    neighbours: &[u32],
) -> ViscousHeating {
    let (p, velocity) = (view.particles, view.velocity);
    let (xi, vi, hi, rho_i, ci, fi) = (
        p.position[i],
        velocity[i],
        p.smoothing_length[i],
        p.density[i],
        p.sound_speed[i],
        p.av_multiplier[i],
    );
    let kernel_i = ScaledKernel::<D>::with_inverse_h(kernel, view.factors[i].inverse_h);
    let mut out = ViscousHeating::default();
    for &jj in neighbours {
        let j = jj as usize;
        let rij = domain.separation(&xi, &p.position[j]);
        let r2 = rij.norm_squared();
        if r2 == 0.0 {
            continue;
        }
        let r = r2.sqrt();
        let fj = view.factors[j];
        let dw_bar = 0.5
            * (kernel_i.derivative(r)
                + ScaledKernel::<D>::with_inverse_h(kernel, fj.inverse_h).derivative(r));
        let vr = (vi - velocity[j]).dot(&rij);
        let vr_av = match visc.form.reconstruction {
            Some(rec) => vr - reconstruction_correction(&rec, view, i, j, &rij),
            None => vr,
        };
        let approaching = vr_av < 0.0;
        if !(approaching || visc.form.receding_pairs) {
            continue;
        }
        let f_ij = 0.5 * (fi + fj.av_multiplier);
        let beta_ij = if visc.form.linear_term_only {
            visc.beta
        } else {
            visc.beta * f_ij
        };
        let hbar = 0.5 * (hi + fj.smoothing_length);
        let mu = hbar * vr_av / (r2 + 0.01 * hbar * hbar);
        let rhobar = 0.5 * (rho_i + fj.density);
        // ½ m_j (Π term) ∇_i W̄_ij·v_ij, with ∇_i W̄_ij·v_ij = dW̄/dr v_ij·r_ij/r.
        let weight = 0.5 * fj.mass * dw_bar * vr / r / rhobar;
        out.linear += weight * (-visc.alpha * f_ij * 0.5 * (ci + fj.sound_speed) * mu);
        if approaching {
            out.quadratic += weight * beta_ij * mu * mu;
            out.quadratic_unswitched += weight * visc.beta * mu * mu;
        }
    }
    out
}

/// [`Reconstruction::correction`] of the pair (i, j) at separation `rij` = x_i − x_j.
#[inline(always)]
fn reconstruction_correction<const D: usize>(
    rec: &Reconstruction,
    view: &NeighbourView<'_, D>,
    i: usize,
    j: usize,
    rij: &Vector<D>,
) -> f64 {
    let p = view.particles;
    let a_i = rij.dot(&(p.velocity_gradient_exact[i] * rij));
    let a_j = rij.dot(&(p.velocity_gradient_exact[j] * rij));
    rec.correction(
        a_i,
        a_j,
        rij.norm(),
        p.smoothing_length[i],
        p.smoothing_length[j],
    )
}

/// `if take_first { a } else { b }` for values already computed: a select, not a jump.
#[inline(always)]
fn select(take_first: bool, a: f64, b: f64) -> f64 {
    f64::from_bits(if take_first { a.to_bits() } else { b.to_bits() })
}

#[cfg(test)]
mod tests {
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
                scalar += pi_ij * dw_bar;
                heat += 0.5 * fj.mass * pi_ij * dw_bar * approach;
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
            p.velocity_gradient_exact[i] =
                crate::Matrix::<D>::from_fn(|_, _| uniform(&mut s) - 0.5);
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
                let split = viscous_heating_terms(
                    Kernel::CubicSpline,
                    &visc,
                    &Domain::open(),
                    &view,
                    0,
                    &list,
                );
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
}
