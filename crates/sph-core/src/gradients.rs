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
