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

/// Buffers of one thread's density solves: the last gather's candidates (their indices, i
/// included, distances and masses) and the per-candidate terms of the sums.
#[derive(Debug, Default)]
pub struct Scratch {
    pub indices: Vec<u32>,
    distance: Vec<f64>,
    mass: Vec<f64>,
    /// m_j W(r_ij, h)
    weighted_kernel: Vec<f64>,
    /// m_j ∂W(r_ij, h)/∂h
    weighted_dh: Vec<f64>,
}

/// Solves for h_i, ρ_i and Ω_i of particle `i`, starting from `h_guess`. On return
/// `scratch.indices` holds the last gather: the candidates' indices (i included). A gather
/// that `near` covers is served from it (the same candidates in the same order as a walk
/// of the tree).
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
    scratch: &mut Scratch,
) -> Result<DensityState, SphError> {
    let x = position[i];
    let m_i = mass[i];
    let eta_d = params.eta.powi(D as i32);
    let mut h = h_guess;
    let (mut lo, mut hi) = (0.0_f64, f64::INFINITY);
    let mut iterations = 0;
    'search: loop {
        let radius = search_radius(h);
        let indices = &mut scratch.indices;
        indices.clear();
        match near {
            Some(near) if domain.period.is_none() && radius <= near.radius => {
                tree.gather_among(near.leaves, &x, radius, indices)
            }
            _ => domain.for_images(&x, radius, |image| tree.gather(image, radius, indices))?,
        }
        let n = indices.len();
        scratch.distance.clear();
        scratch.distance.extend(
            indices
                .iter()
                .map(|&p| domain.separation(&position[p as usize], &x).norm_squared()),
        );
        for r in scratch.distance.iter_mut() {
            *r = r.sqrt();
        }
        scratch.mass.clear();
        scratch
            .mass
            .extend(indices.iter().map(|&p| mass[p as usize]));
        scratch.weighted_kernel.resize(n, 0.0);
        scratch.weighted_dh.resize(n, 0.0);
        loop {
            iterations += 1;
            if iterations > params.max_iterations {
                return Err(SphError::SmoothingLengthNotConverged {
                    particle: i,
                    iterations: params.max_iterations,
                    h,
                });
            }
            kernel_terms::<D>(params.kernel, h, scratch);
            let (mut rho, mut drho_dh, mut count) = (0.0, 0.0, 0u32);
            for k in 0..n {
                rho += scratch.weighted_kernel[k];
                drho_dh += scratch.weighted_dh[k];
                count += u32::from(scratch.distance[k] < 2.0 * h);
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

/// Fills `scratch.weighted_kernel` and `scratch.weighted_dh` with m_j W(r_ij, h) and
/// m_j ∂W/∂h for every candidate: one straight-line loop over arrays, which the compiler
/// turns into vector instructions (four candidates at a time where the processor has
/// AVX2). Each term's arithmetic is that of a scalar loop, so the sums that follow, taken
/// in candidate order, are the same to the last bit whatever the vector width.
fn kernel_terms<const D: usize>(kernel: Kernel, h: f64, scratch: &mut Scratch) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has just been found to support AVX2.
        return unsafe { kernel_terms_avx2::<D>(kernel, h, scratch) };
    }
    kernel_terms_for_kernel::<D>(kernel, h, scratch)
}

/// [`kernel_terms`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn kernel_terms_avx2<const D: usize>(kernel: Kernel, h: f64, scratch: &mut Scratch) {
    kernel_terms_for_kernel::<D>(kernel, h, scratch)
}

/// One copy of the loop per kernel, so that the kernel's shape is known inside it.
#[inline(always)]
fn kernel_terms_for_kernel<const D: usize>(kernel: Kernel, h: f64, scratch: &mut Scratch) {
    match kernel {
        Kernel::CubicSpline => kernel_terms_with::<D>(Kernel::CubicSpline, h, scratch),
        Kernel::WendlandC2 => kernel_terms_with::<D>(Kernel::WendlandC2, h, scratch),
        Kernel::WendlandC4 => kernel_terms_with::<D>(Kernel::WendlandC4, h, scratch),
    }
}

#[inline(always)]
fn kernel_terms_with<const D: usize>(kernel: Kernel, h: f64, scratch: &mut Scratch) {
    let kernel = crate::kernel::ScaledKernel::<D>::new(kernel, h);
    let n = scratch.distance.len();
    let (r, m) = (&scratch.distance[..n], &scratch.mass[..n]);
    let (w_out, dh_out) = (
        &mut scratch.weighted_kernel[..n],
        &mut scratch.weighted_dh[..n],
    );
    for k in 0..n {
        let (w, _, dw_dh) = kernel.all(r[k]);
        w_out[k] = m[k] * w;
        dh_out[k] = m[k] * dw_dh;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::ScaledKernel;

    /// The density sums' terms as a plain loop: the array loop (portable and as dispatched
    /// to this processor) must give the same bits.
    fn terms_equal_plain_loop<const D: usize>() {
        let mut state = 3u64;
        let mut uniform = || crate::test_support::uniform(&mut state);
        let h = 0.7;
        // 61 candidates (not a multiple of any vector width), some beyond the support 2h.
        let distance: Vec<f64> = (0..61).map(|_| 1.6 * uniform()).collect();
        let mass: Vec<f64> = (0..61).map(|_| 0.5 + uniform()).collect();
        for kernel in [Kernel::CubicSpline, Kernel::WendlandC2, Kernel::WendlandC4] {
            let scaled = ScaledKernel::<D>::new(kernel, h);
            let plain: Vec<(f64, f64)> = distance
                .iter()
                .zip(&mass)
                .map(|(&r, &m)| {
                    let (w, _, dw_dh) = scaled.all(r);
                    (m * w, m * dw_dh)
                })
                .collect();
            assert!(plain.iter().any(|t| t.0 == 0.0) && plain.iter().any(|t| t.0 > 0.0));
            for dispatched in [false, true] {
                let mut scratch = Scratch {
                    distance: distance.clone(),
                    mass: mass.clone(),
                    weighted_kernel: vec![0.0; distance.len()],
                    weighted_dh: vec![0.0; distance.len()],
                    ..Scratch::default()
                };
                if dispatched {
                    kernel_terms::<D>(kernel, h, &mut scratch);
                } else {
                    kernel_terms_for_kernel::<D>(kernel, h, &mut scratch);
                }
                for (k, &(w, dh)) in plain.iter().enumerate() {
                    assert_eq!(scratch.weighted_kernel[k].to_bits(), w.to_bits());
                    assert_eq!(scratch.weighted_dh[k].to_bits(), dh.to_bits());
                }
            }
        }
    }

    #[test]
    fn density_terms_give_the_plain_loops_bits_in_2d() {
        terms_equal_plain_loop::<2>();
    }

    #[test]
    fn density_terms_give_the_plain_loops_bits_in_3d() {
        terms_equal_plain_loop::<3>();
    }
}
