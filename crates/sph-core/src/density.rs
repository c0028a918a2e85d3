//! Density by summation and the smoothing length that gives a fixed neighbour number.
//!
//! For particle i we solve f(h) = ρ(h) − m_i (η/h)^D = 0 with ρ(h) = Σ_j m_j W(r_ij, h),
//! η = ½ (N_neib/V_D)^{1/D} (so that the support 2h holds N_neib particles on average), by
//! Newton-Raphson safeguarded by bisection, f'(h) = Σ_j m_j ∂W/∂h + D m_i η^D / h^{D+1}.
//! The grad-h term (Springel & Hernquist 2002; Price & Monaghan 2007) is
//! Ω_i = 1 − (∂h/∂ρ) Σ_j m_j ∂W_ij/∂h = 1 + h/(Dρ) Σ_j m_j ∂W_ij/∂h.

use crate::Vector;
use crate::boundary::Domain;
use crate::error::SphError;
use crate::kernel::Kernel;
use crate::neighbours::Tree;

/// The converged SPH state of one particle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DensityState {
    pub smoothing_length: f64,
    pub density: f64,
    pub omega: f64,
    /// Neighbours inside 2h, the particle itself excluded.
    pub neighbour_count: u32,
    /// Radius of the last gather: every particle closer than this was a candidate.
    pub search_radius: f64,
}

/// Parameters of the smoothing-length solve.
#[derive(Debug, Clone, Copy)]
pub struct DensityParams {
    pub kernel: Kernel,
    /// η in h = η (m/ρ)^{1/D}.
    pub eta: f64,
    /// Relative tolerance on h.
    pub tolerance: f64,
    pub max_iterations: usize,
}

/// Search radius as a multiple of the current 2h: candidates are gathered once inside it,
/// and gathered again only if h grows past it.
const SEARCH_MARGIN: f64 = 1.1;

/// The radius of the first gather for a particle whose smoothing length is `h`.
pub fn search_radius(h: f64) -> f64 {
    2.0 * SEARCH_MARGIN * h
}

/// Leaves of the tree found once for a group of neighbouring particles
/// ([`Tree::leaves_near`]), complete for gathers of radius up to `radius` about any of
/// them in open space.
#[derive(Debug, Clone, Copy)]
pub struct NearLeaves<'a> {
    pub leaves: &'a [u32],
    pub radius: f64,
}

/// Solves for h_i, ρ_i and Ω_i of particle `i`, starting from `h_guess`. On return
/// `scratch` holds the last gather: the candidates' indices (i included) and their
/// (distance, mass). A gather that `near` covers is served from it (the same candidates
/// in the same order as a walk of the tree).
#[allow(clippy::too_many_arguments)]
pub fn solve<const D: usize>(
    tree: &Tree<D>,
    domain: &Domain<D>,
    position: &[Vector<D>],
    mass: &[f64],
    i: usize,
    h_guess: f64,
    params: &DensityParams,
    near: Option<NearLeaves<'_>>,
    scratch: &mut (Vec<u32>, Vec<(f64, f64)>),
) -> Result<DensityState, SphError> {
    let x = position[i];
    let m_i = mass[i];
    let eta_d = params.eta.powi(D as i32);
    let mut h = h_guess;
    let (mut lo, mut hi) = (0.0_f64, f64::INFINITY);
    let mut iterations = 0;
    let (indices, candidates) = scratch;
    'search: loop {
        let radius = search_radius(h);
        indices.clear();
        match near {
            Some(near) if domain.period.is_none() && radius <= near.radius => {
                tree.gather_among(near.leaves, &x, radius, indices)
            }
            _ => domain.for_images(&x, radius, |image| tree.gather(image, radius, indices))?,
        }
        candidates.clear();
        candidates.extend(indices.iter().map(|&p| {
            let j = p as usize;
            (domain.separation(&position[j], &x).norm(), mass[j])
        }));
        loop {
            iterations += 1;
            if iterations > params.max_iterations {
                return Err(SphError::SmoothingLengthNotConverged {
                    particle: i,
                    iterations: params.max_iterations,
                    h,
                });
            }
            let (mut rho, mut drho_dh, mut count) = (0.0, 0.0, 0u32);
            let kernel = crate::kernel::ScaledKernel::<D>::new(params.kernel, h);
            for &(r, m) in candidates.iter() {
                let (w, _, dw_dh) = kernel.all(r);
                rho += m * w;
                drho_dh += m * dw_dh;
                count += u32::from(r < 2.0 * h);
            }
            let target = m_i * eta_d / h.powi(D as i32);
            let f = rho - target;
            if f < 0.0 {
                lo = lo.max(h);
            } else {
                hi = hi.min(h);
            }
            let df = drho_dh + D as f64 * target / h;
            let mut h_new = h - f / df;
            if ((h_new - h) / h).abs() < params.tolerance {
                // The sums at h are those of the converged solution (to the tolerance).
                let omega = 1.0 + h / (D as f64 * rho) * drho_dh;
                return Ok(DensityState {
                    smoothing_length: h,
                    density: rho,
                    omega,
                    neighbour_count: count - 1, // the particle itself is among the candidates
                    search_radius: radius,
                });
            }
            if !(h_new > lo && h_new < hi && h_new.is_finite()) {
                h_new = if hi.is_finite() {
                    0.5 * (lo + hi)
                } else {
                    2.0 * h
                };
            }
            h = h_new;
            if 2.0 * h >= radius {
                continue 'search;
            }
        }
    }
}
