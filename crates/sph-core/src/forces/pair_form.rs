//! The forms of a pair's artificial viscosity: which pairs it acts on, which terms the
//! switch multiplies, reconstructed velocities, and the two ways of writing the pair's AV
//! (the paper's Monaghan-Gingold Π_ij, Phantom's signal-speed halves).

use super::select;
use crate::Vector;
use crate::particles::NeighbourView;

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
    /// How the pair's AV is built from the two particles (the engine's configuration sets
    /// it, not the switch: [`crate::SimulationConfig::viscosity_terms`]).
    pub terms: ViscosityTerms,
}

/// The two ways the AV of a pair is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ViscosityTerms {
    /// One Π_ij of the pair's means (h̄, c̄, ρ̄, f̄) on the mean kernel gradient ∇W̄_ij,
    /// Π_ij = (−ᾱ_ij c̄_ij μ_ij + β_ij μ_ij²)/ρ̄_ij, μ_ij = h̄ v_ij·r_ij/(r_ij² + 0.01 h̄²)
    /// (Monaghan & Gingold 1983; Monaghan 1992): the paper's Eq. (1) and SEREN's.
    #[default]
    MonaghanGingold,
    /// Each particle's own half on its own kernel gradient with its grad-h factor, as
    /// Phantom writes it (Price et al. 2018, Eqs. 40-42; `force.F90`):
    /// a_i = −Σ_j m_j [q_i/(Ω_i ρ_i²) ∇_i W_ij(h_i) + q_j/(Ω_j ρ_j²) ∇_i W_ij(h_j)],
    /// q_i/ρ_i² = −½ v_sig,i (v_ij·r̂_ij)/ρ_i on approaching pairs,
    /// v_sig,i = α_i c_i − β_i v_ij·r̂_ij (α_i = α f_i; β_i = β f_i, or β with
    /// `linear_term_only`, which is Phantom's own). In the disc form (`receding_pairs`)
    /// q_i carries the factor h_i/r_ij and its linear term −½ α_i c_i (h_i/r_ij)
    /// (v_ij·r̂_ij)/ρ_i acts on receding pairs too (Lodato & Price 2010, Eq. 5).
    SignalSpeed,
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

/// The parameters of one particle's half of the signal-speed AV
/// ([`ViscosityTerms::SignalSpeed`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct SignalSpeedHalves {
    pub(crate) alpha: f64,
    pub(crate) beta: f64,
    pub(crate) linear_term_only: bool,
    pub(crate) disc_form: bool,
}

impl SignalSpeedHalves {
    /// q_i/ρ_i² of the particle with AV multiplier `f`, sound speed `c`, smoothing length
    /// `h` and density `rho`, for a pair approaching at `approach` = v_ij·r̂_ij (negative
    /// when approaching) at inverse distance `inv_r`: Phantom's `qrho2i`. Zero for a
    /// receding pair outside the disc form.
    #[inline(always)]
    pub(crate) fn q_over_rho2(
        &self,
        f: f64,
        c: f64,
        h: f64,
        rho: f64,
        approach: f64,
        inv_r: f64,
    ) -> f64 {
        let approaching = approach < 0.0;
        let beta = select(self.linear_term_only, self.beta, self.beta * f);
        let linear = self.alpha * f * c;
        let signal = select(approaching, linear - beta * approach, linear);
        let reach = select(self.disc_form, h * inv_r, 1.0);
        let acts = approaching | self.disc_form;
        select(acts, -0.5 * signal * reach * approach / rho, 0.0)
    }
}

/// [`Reconstruction::correction`] of the pair (i, j) at separation `rij` = x_i − x_j.
#[inline(always)]
pub(crate) fn reconstruction_correction<const D: usize>(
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
