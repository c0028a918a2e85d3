//! Smoothing kernels with compact support 2h.
//!
//! Every kernel is written W(r, h) = σ_D / h^D · f(q), q = r/h, f(q) = 0 for q ≥ 2, with
//! σ_D chosen so that ∫ W d^D r = 1.
//! - M4 cubic spline (Monaghan & Lattanzio 1985): f = 1 − 3q²/2 + 3q³/4 for q < 1,
//!   (2 − q)³/4 for 1 ≤ q < 2; σ = 2/3, 10/(7π), 1/π in 1D, 2D, 3D.
//! - Wendland C2 and C4 (Wendland 1995; Dehnen & Aly 2012), with u = q/2:
//!   C2: (1−u)³(1+3u) in 1D, (1−u)⁴(1+4u) in 2D/3D; C4: (1−u)⁵(1+5u+8u²) in 1D,
//!   (1−u)⁶(1+6u+35u²/3) in 2D/3D; normalised on support radius 2h.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The smoothing kernel, chosen per experiment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Kernel {
    /// The M4 cubic spline, the paper's (and SEREN's) kernel.
    #[default]
    CubicSpline,
    /// Wendland C2.
    WendlandC2,
    /// Wendland C4.
    WendlandC4,
}

/// Support radius in units of h.
pub const SUPPORT: f64 = 2.0;

impl Kernel {
    /// Normalisation σ_D such that W = σ_D/h^D f(q) integrates to one.
    pub fn normalisation(self, dim: usize) -> f64 {
        match (self, dim) {
            (Kernel::CubicSpline, 1) => 2.0 / 3.0,
            (Kernel::CubicSpline, 2) => 10.0 / (7.0 * PI),
            (Kernel::CubicSpline, _) => 1.0 / PI,
            // Wendland norms are quoted for support radius H = 2h: C/H^D = C/(2^D h^D).
            (Kernel::WendlandC2, 1) => 5.0 / 4.0 / 2.0,
            (Kernel::WendlandC2, 2) => 7.0 / PI / 4.0,
            (Kernel::WendlandC2, _) => 21.0 / (2.0 * PI) / 8.0,
            (Kernel::WendlandC4, 1) => 3.0 / 2.0 / 2.0,
            (Kernel::WendlandC4, 2) => 9.0 / PI / 4.0,
            (Kernel::WendlandC4, _) => 495.0 / (32.0 * PI) / 8.0,
        }
    }

    /// The shape f(q) and its derivative df/dq (unnormalised).
    ///
    /// Every branch is evaluated and the answer selected, not branched to: whether a
    /// neighbour lies inside q = 1 is a coin toss the processor cannot predict, and a
    /// mispredicted branch costs more than the few multiplications of the other piece.
    #[inline]
    pub fn shape(self, q: f64, dim: usize) -> (f64, f64) {
        let (f, df) = match self {
            Kernel::CubicSpline => {
                let inner = (
                    1.0 - 1.5 * q * q + 0.75 * q * q * q,
                    -3.0 * q + 2.25 * q * q,
                );
                let t = 2.0 - q;
                let outer = (0.25 * t * t * t, -0.75 * t * t);
                select(q < 1.0, inner, outer)
            }
            Kernel::WendlandC2 => {
                let u = 0.5 * q;
                let t = 1.0 - u;
                if dim == 1 {
                    (t * t * t * (1.0 + 3.0 * u), 0.5 * (-12.0 * u * t * t))
                } else {
                    let t3 = t * t * t;
                    (t3 * t * (1.0 + 4.0 * u), 0.5 * (-20.0 * u * t3))
                }
            }
            Kernel::WendlandC4 => {
                let u = 0.5 * q;
                let t = 1.0 - u;
                let t2 = t * t;
                let t4 = t2 * t2;
                if dim == 1 {
                    (
                        t4 * t * (1.0 + 5.0 * u + 8.0 * u * u),
                        0.5 * (-14.0 * u * (1.0 + 4.0 * u) * t4),
                    )
                } else {
                    let t5 = t4 * t;
                    (
                        t5 * t * (1.0 + 6.0 * u + 35.0 / 3.0 * u * u),
                        0.5 * (-56.0 / 3.0 * u * (1.0 + 5.0 * u) * t5),
                    )
                }
            }
        };
        select(q >= SUPPORT, (0.0, 0.0), (f, df))
    }

    /// W(r, h) in `D` dimensions.
    #[inline]
    pub fn value<const D: usize>(self, r: f64, h: f64) -> f64 {
        let (f, _) = self.shape(r / h, D);
        self.normalisation(D) * f / h.powi(D as i32)
    }

    /// ∂W/∂r (negative inside the support); ∇_i W_ij = (∂W/∂r) r_ij/|r_ij|.
    #[inline]
    pub fn derivative<const D: usize>(self, r: f64, h: f64) -> f64 {
        let (_, df) = self.shape(r / h, D);
        self.normalisation(D) * df / h.powi(D as i32 + 1)
    }

    /// W, ∂W/∂r and ∂W/∂h together: ∂W/∂h = −σ/h^{D+1} (D f + q f').
    #[inline]
    pub fn all<const D: usize>(self, r: f64, h: f64) -> (f64, f64, f64) {
        let q = r / h;
        let (f, df) = self.shape(q, D);
        let hd = h.powi(D as i32);
        let sigma = self.normalisation(D);
        let w = sigma * f / hd;
        let dw_dr = sigma * df / (hd * h);
        let dw_dh = -sigma * (D as f64 * f + q * df) / (hd * h);
        (w, dw_dr, dw_dh)
    }
}

/// A kernel with its smoothing length fixed, so the powers and divisions of h are taken
/// once for a whole neighbour loop rather than once per pair.
#[derive(Debug, Clone, Copy)]
pub struct ScaledKernel<const D: usize> {
    kernel: Kernel,
    inv_h: f64,
    /// σ_D / h^D
    w_scale: f64,
    /// σ_D / h^{D+1}
    dw_scale: f64,
}

impl<const D: usize> ScaledKernel<D> {
    /// Fixes h.
    #[inline]
    pub fn new(kernel: Kernel, h: f64) -> Self {
        Self::with_inverse_h(kernel, 1.0 / h)
    }

    /// Fixes h by its inverse 1/h (no division).
    #[inline]
    pub fn with_inverse_h(kernel: Kernel, inv_h: f64) -> Self {
        let w_scale = kernel.normalisation(D) * inv_h.powi(D as i32);
        Self {
            kernel,
            inv_h,
            w_scale,
            dw_scale: w_scale * inv_h,
        }
    }

    /// W(r).
    #[inline]
    pub fn value(&self, r: f64) -> f64 {
        self.w_scale * self.kernel.shape(r * self.inv_h, D).0
    }

    /// ∂W/∂r.
    #[inline]
    pub fn derivative(&self, r: f64) -> f64 {
        self.dw_scale * self.kernel.shape(r * self.inv_h, D).1
    }

    /// (W, ∂W/∂r, ∂W/∂h).
    #[inline]
    pub fn all(&self, r: f64) -> (f64, f64, f64) {
        let q = r * self.inv_h;
        let (f, df) = self.kernel.shape(q, D);
        (
            self.w_scale * f,
            self.dw_scale * df,
            -self.dw_scale * (D as f64 * f + q * df),
        )
    }
}

/// `if take_first { a } else { b }` for values already computed: a select, not a jump.
#[inline(always)]
fn select(take_first: bool, a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    let pick = |x: f64, y: f64| f64::from_bits(if take_first { x.to_bits() } else { y.to_bits() });
    (pick(a.0, b.0), pick(a.1, b.1))
}

/// Volume of the unit ball in `dim` dimensions (2, π, 4π/3).
pub fn unit_ball_volume(dim: usize) -> f64 {
    match dim {
        1 => 2.0,
        2 => PI,
        _ => 4.0 * PI / 3.0,
    }
}

/// The factor η in h = η (m/ρ)^{1/D} that gives on average `neighbours` particles inside
/// the support 2h: N = V_D (2h)^D ρ/m, hence η = ½ (N/V_D)^{1/D}.
pub fn eta_for_neighbours(neighbours: f64, dim: usize) -> f64 {
    0.5 * (neighbours / unit_ball_volume(dim)).powf(1.0 / dim as f64)
}

/// The inverse of [`eta_for_neighbours`]: the mean neighbour number inside 2h that
/// h = η (m/ρ)^{1/D} gives, N = V_D (2η)^D (another code's hfact is its η).
pub fn neighbours_for_eta(eta: f64, dim: usize) -> f64 {
    unit_ball_volume(dim) * (2.0 * eta).powi(dim as i32)
}
