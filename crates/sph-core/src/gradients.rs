//! Velocity-gradient estimates for the switches.
//!
//! - The kernel estimate of Cartwright & Stamatellos (2010), Eqs. (4)-(5), as a tensor:
//!   G_ab = Σ_j (m_j/ρ_j) (v_j − v_i)_a ∂_b W(r_ij, h̄_ij), h̄_ij = (h_i + h_j)/2, with
//!   ∇·v = tr G and |∇×v| from the antisymmetric part. (Eq. 4 as printed has the opposite sign,
//!   so that converging flow would have ∇·v > 0; we use the standard sign, ∇·v < 0 in
//!   convergence. See results/README.md, "notes on the paper".)
//! - The linearly exact estimate of Cullen & Dehnen (2010), Eq. (18): V = D T⁻¹ with
//!   D = Σ_j m_j (v_j − v_i) ⊗ ∇_i W_ij and T = Σ_j m_j (r_j − r_i) ⊗ ∇_i W_ij (kernel at h_i).
//!   It is exact for any linear velocity field. The same operator on the accelerations gives
//!   ∇a, from which d(∇·v)/dt = tr(∇a) − tr(V²).
//!
//! When only the kernel estimate is wanted (the Balsara and TDV switches), its loop runs in
//! batches as the force loop does (see [`crate::forces`]): j's data copied into arrays,
//! every pair's factor computed by one straight-line loop (vector instructions, AVX2 chosen
//! at run time), then summed one pair at a time in list order, so that the result has the
//! plain loop's bits.

use crate::Matrix;
use crate::boundary::Domain;
use crate::kernel::{Kernel, ScaledKernel};
use crate::particles::NeighbourView;

/// Both gradient estimates of one particle, and of its acceleration.
#[derive(Debug, Clone, Copy)]
pub struct Gradients<const D: usize> {
    pub kernel_estimate: Matrix<D>,
    pub exact: Matrix<D>,
    pub acceleration_exact: Matrix<D>,
}

impl<const D: usize> Gradients<D> {
    /// No estimate computed.
    pub fn zeros() -> Self {
        Self {
            kernel_estimate: Matrix::zeros(),
            exact: Matrix::zeros(),
            acceleration_exact: Matrix::zeros(),
        }
    }
}

/// Which estimates a step computes (each costs a pass of kernel derivatives).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Wanted {
    pub kernel_estimate: bool,
    pub exact: bool,
}

impl Wanted {
    /// Whether any estimate is wanted.
    pub fn any(self) -> bool {
        self.kernel_estimate || self.exact
    }
}

/// Computes the gradients of particle `i` over `neighbours` (i excluded): those `wanted`,
/// zeros for the others.
pub fn velocity_gradients<const D: usize>(
    kernel: Kernel,
    domain: &Domain<D>,
    view: &NeighbourView<'_, D>,
    i: usize,
    neighbours: &[u32],
    wanted: Wanted,
) -> Gradients<D> {
    if wanted.kernel_estimate && !wanted.exact {
        return Gradients {
            kernel_estimate: kernel_estimate(kernel, domain, view, i, neighbours),
            ..Gradients::zeros()
        };
    }
    all_gradients(kernel, domain, view, i, neighbours, wanted)
}

/// Neighbours per batch of the kernel estimate's pair factors.
const BATCH: usize = 16;

/// The kernel estimate alone, G_ab = Σ_j (m_j/ρ_j) (v_j − v_i)_a ∂_b W(r_ij, h̄_ij),
/// batched (see the module documentation).
fn kernel_estimate<const D: usize>(
    kernel: Kernel,
    domain: &Domain<D>,
    view: &NeighbourView<'_, D>,
    i: usize,
    neighbours: &[u32],
) -> Matrix<D> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has just been found to support AVX2.
        return unsafe { kernel_estimate_avx2(kernel, domain, view, i, neighbours) };
    }
    kernel_estimate_for_kernel(kernel, domain, view, i, neighbours)
}

/// [`kernel_estimate`] compiled for AVX2 (the same operations, four lanes wide).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn kernel_estimate_avx2<const D: usize>(
    kernel: Kernel,
    domain: &Domain<D>,
    view: &NeighbourView<'_, D>,
    i: usize,
    neighbours: &[u32],
) -> Matrix<D> {
    kernel_estimate_for_kernel(kernel, domain, view, i, neighbours)
}

/// One copy of the loop per kernel, so that the kernel's shape is known inside it.
#[inline(always)]
fn kernel_estimate_for_kernel<const D: usize>(
    kernel: Kernel,
    domain: &Domain<D>,
    view: &NeighbourView<'_, D>,
    i: usize,
    neighbours: &[u32],
) -> Matrix<D> {
    match kernel {
        Kernel::CubicSpline => {
            kernel_estimate_batched(Kernel::CubicSpline, domain, view, i, neighbours)
        }
        Kernel::WendlandC2 => {
            kernel_estimate_batched(Kernel::WendlandC2, domain, view, i, neighbours)
        }
        Kernel::WendlandC4 => {
            kernel_estimate_batched(Kernel::WendlandC4, domain, view, i, neighbours)
        }
    }
}

/// The kernel estimate's loop for a kernel known at compile time.
#[inline(always)]
fn kernel_estimate_batched<const D: usize>(
    kernel: Kernel,
    domain: &Domain<D>,
    view: &NeighbourView<'_, D>,
    i: usize,
    neighbours: &[u32],
) -> Matrix<D> {
    let (p, velocity) = (view.particles, view.velocity);
    let xi = p.position[i];
    let vi = velocity[i];
    let hi = p.smoothing_length[i];
    let mut g = Matrix::<D>::zeros();
    // Slots past a short batch's end keep harmless values (unit distance and h).
    let mut separation = [[0.0; BATCH]; D];
    separation[0] = [1.0; BATCH];
    let mut relative_velocity = [[0.0; BATCH]; D];
    let mut smoothing_length = [1.0; BATCH];
    let mut volume = [0.0; BATCH];
    let mut distance_sq = [1.0; BATCH];
    let mut derivative = [0.0; BATCH];
    let mut coefficient = [0.0; BATCH];
    for batch in neighbours.chunks(BATCH) {
        // 1. Copy j's data into the batch.
        for (k, &jj) in batch.iter().enumerate() {
            let j = jj as usize;
            let rij = domain.separation(&xi, &p.position[j]);
            let vji = velocity[j] - vi;
            for a in 0..D {
                separation[a][k] = rij[a];
                relative_velocity[a][k] = vji[a];
            }
            smoothing_length[k] = view.factors[j].smoothing_length;
            volume[k] = view.factors[j].volume;
        }
        // 2. Every pair's factor (m_j/ρ_j) ∂W(r, h̄)/∂r / r: no branches, no sums.
        for k in 0..BATCH {
            let mut r2 = separation[0][k] * separation[0][k];
            for axis in separation.iter().skip(1) {
                r2 += axis[k] * axis[k];
            }
            let r = r2.sqrt();
            let inv_r = 1.0 / r;
            let hbar = 0.5 * (hi + smoothing_length[k]);
            let dw_bar = ScaledKernel::<D>::new(kernel, hbar).derivative(r);
            distance_sq[k] = r2;
            derivative[k] = dw_bar;
            coefficient[k] = volume[k] * dw_bar * inv_r;
        }
        // 3. The sums, in list order, skipping what the plain loop skips.
        for k in 0..batch.len() {
            if distance_sq[k] == 0.0 || derivative[k] == 0.0 {
                continue;
            }
            for b in 0..D {
                for a in 0..D {
                    g[(a, b)] += (coefficient[k] * relative_velocity[a][k]) * separation[b][k];
                }
            }
        }
    }
    g
}

/// Every estimate `wanted`, one pair at a time.
fn all_gradients<const D: usize>(
    kernel: Kernel,
    domain: &Domain<D>,
    view: &NeighbourView<'_, D>,
    i: usize,
    neighbours: &[u32],
    wanted: Wanted,
) -> Gradients<D> {
    let exact = wanted.exact;
    let (p, velocity) = (view.particles, view.velocity);
    let xi = p.position[i];
    let vi = velocity[i];
    let ai = p.acceleration[i];
    let hi = p.smoothing_length[i];
    let mut g = Matrix::<D>::zeros();
    let mut dv = Matrix::<D>::zeros();
    let mut da = Matrix::<D>::zeros();
    let mut t = Matrix::<D>::zeros();
    let kernel_i = ScaledKernel::<D>::with_inverse_h(kernel, view.factors[i].inverse_h);
    for &jj in neighbours {
        let j = jj as usize;
        let rij = domain.separation(&xi, &p.position[j]);
        let r2 = rij.norm_squared();
        if r2 == 0.0 {
            continue;
        }
        let r = r2.sqrt();
        let inv_r = 1.0 / r;
        let vji = velocity[j] - vi;
        if wanted.kernel_estimate {
            let hbar = 0.5 * (hi + view.factors[j].smoothing_length);
            let dw_bar = ScaledKernel::<D>::new(kernel, hbar).derivative(r);
            if dw_bar != 0.0 {
                g += (view.factors[j].volume * dw_bar * inv_r) * vji * rij.transpose();
            }
        }
        if !exact {
            continue;
        }
        let dw_i = kernel_i.derivative(r);
        if dw_i != 0.0 {
            let grad = (view.factors[j].mass * dw_i * inv_r) * rij;
            dv += vji * grad.transpose();
            da += (p.acceleration[j] - ai) * grad.transpose();
            t += (-rij) * grad.transpose();
        }
    }
    let inverse = if exact { t.try_inverse() } else { None };
    let (exact, acceleration_exact) = match inverse {
        Some(tinv) => (dv * tinv, da * tinv),
        None => (Matrix::zeros(), Matrix::zeros()),
    };
    Gradients {
        kernel_estimate: g,
        exact,
        acceleration_exact,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vector;
    use crate::particles::{Particles, pair_factors};
    use crate::test_support::uniform;

    /// The batched kernel estimate (portable and dispatched builds) gives the bits of the
    /// plain loop (`all_gradients`), on random particles with h varying 2.5x, a pair at zero
    /// distance and neighbours beyond the kernel's support, in open space and a periodic box.
    fn batched_equals_plain<const D: usize>() {
        let mut s = 11 + D as u64;
        let n = 37; // two full batches and a partial one
        let vector = |s: &mut u64| Vector::<D>::from_fn(|_, _| uniform(s) - 0.5);
        let position: Vec<_> = (0..n).map(|_| vector(&mut s)).collect();
        let velocity: Vec<_> = (0..n).map(|_| vector(&mut s)).collect();
        let mass = (0..n).map(|_| 0.5 + uniform(&mut s)).collect();
        let mut p = Particles::new(position, velocity.clone(), mass, 0.3).unwrap();
        for i in 0..n {
            p.smoothing_length[i] = 0.1 + 0.15 * uniform(&mut s);
            p.density[i] = 0.5 + uniform(&mut s);
        }
        p.position[1] = p.position[0];
        let factors: Vec<_> = (0..n).map(|i| pair_factors(&p, i)).collect();
        let view = NeighbourView {
            particles: &p,
            velocity: &velocity,
            factors: &factors,
        };
        let list: Vec<u32> = (0..n as u32).collect();
        let mut side = Vector::<D>::zeros();
        side.fill(1.5);
        let periodic = Domain::periodic(-side * 0.5, side * 0.5).unwrap();
        let wanted = Wanted {
            kernel_estimate: true,
            exact: false,
        };
        for kernel in [Kernel::CubicSpline, Kernel::WendlandC2, Kernel::WendlandC4] {
            for domain in [Domain::open(), periodic] {
                for i in [0, 1, 5, 36] {
                    let plain = all_gradients(kernel, &domain, &view, i, &list, wanted);
                    assert!(plain.kernel_estimate.norm() > 0.0);
                    let portable = kernel_estimate_for_kernel(kernel, &domain, &view, i, &list);
                    let dispatched = velocity_gradients(kernel, &domain, &view, i, &list, wanted);
                    for (a, b) in plain.kernel_estimate.iter().zip(portable.iter()) {
                        assert_eq!(a.to_bits(), b.to_bits());
                    }
                    assert_eq!(dispatched.kernel_estimate, portable);
                    assert_eq!(dispatched.exact, Matrix::<D>::zeros());
                }
            }
        }
    }

    #[test]
    fn batched_kernel_estimate_gives_the_plain_loops_bits_in_2d() {
        batched_equals_plain::<2>();
    }

    #[test]
    fn batched_kernel_estimate_gives_the_plain_loops_bits_in_3d() {
        batched_equals_plain::<3>();
    }
}
