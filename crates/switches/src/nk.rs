//! The Keplerian recognition switch NK of Cartwright & Stamatellos (2010), Sect. 7.
//!
//! For particle i, each of its N_NEIB neighbours j (inside 2h_i, i excluded) is anomalous if
//! (a) its velocity is not perpendicular to its position about the centre of rotation,
//!     r_j·v_j/(|r_j||v_j|) > ε (as printed; the `absolute` reading uses |r_j·v_j|), or
//! (b) v_i² r_i / (v_j² r_j) > 1 + ε or < 1 − ε (v² r is constant in a Keplerian disc).
//! NK_i = N_A/N_NEIB. In 3D, positions and velocities are projected onto the disc plane
//! perpendicular to `axis`. The pair uses (NK_i + NK_j)/2 on the whole Π_ij (the paper's
//! Eq. 2 with NK in place of B).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sph_core::Vector;
use sph_core::error::{SphError, check_range};
use sph_core::switch::{SwitchContext, ViscositySwitch};

/// How the perpendicularity test (a) reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Perpendicularity {
    /// r·v/|r v| > ε, exactly as printed: only outward-moving neighbours fail.
    AsWritten,
    /// |r·v|/|r v| > ε: any non-perpendicular velocity fails, as the prose describes.
    Absolute,
}

/// Parameters of NK.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NkParams {
    /// Tolerance ε (the paper: 0.03).
    pub epsilon: f64,
    /// Centre of rotation (au); components beyond the dimension are ignored.
    pub centre: [f64; 3],
    /// Rotation axis, used to project onto the disc plane in 3D.
    pub axis: [f64; 3],
    pub perpendicularity: Perpendicularity,
}

impl Default for NkParams {
    fn default() -> Self {
        Self {
            epsilon: 0.03,
            centre: [0.0; 3],
            axis: [0.0, 0.0, 1.0],
            perpendicularity: Perpendicularity::AsWritten,
        }
    }
}

impl NkParams {
    pub fn validate(&self) -> Result<(), SphError> {
        let e = self.epsilon;
        check_range("epsilon", e, e > 0.0 && e < 1.0, "(0, 1)")?;
        let a = self.axis;
        let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        check_range("axis", n, n > 0.0, "a non-zero vector")
    }
}

/// The NK switch.
#[derive(Debug, Clone)]
pub struct Nk {
    params: NkParams,
}

impl Nk {
    pub fn new(params: NkParams) -> Self {
        Self { params }
    }

    fn project<const D: usize>(&self, x: &Vector<D>, is_position: bool) -> Vector<D> {
        let mut y = *x;
        if is_position {
            for a in 0..D {
                y[a] -= self.params.centre[a.min(2)];
            }
        }
        if D == 3 {
            let ax = self.params.axis;
            let n = (ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]).sqrt();
            let along = (y[0] * ax[0] + y[1] * ax[1] + y[2] * ax[2]) / n;
            for a in 0..3 {
                y[a] -= along * ax[a] / n;
            }
        }
        y
    }

    /// NK of one particle given its position, velocity and its neighbours' (r_j, v_j).
    pub fn indicator<const D: usize>(
        &self,
        xi: &Vector<D>,
        vi: &Vector<D>,
        neighbours: impl Iterator<Item = (Vector<D>, Vector<D>)>,
    ) -> f64 {
        let eps = self.params.epsilon;
        let ri = self.project(xi, true);
        let vi = self.project(vi, false);
        let kepler_i = vi.norm_squared() * ri.norm();
        let (mut anomalous, mut total) = (0u32, 0u32);
        for (xj, vj) in neighbours {
            total += 1;
            let rj = self.project(&xj, true);
            let vj = self.project(&vj, false);
            let denom = rj.norm() * vj.norm();
            let cosine = if denom > 0.0 {
                rj.dot(&vj) / denom
            } else {
                0.0
            };
            let not_perpendicular = match self.params.perpendicularity {
                Perpendicularity::AsWritten => cosine > eps,
                Perpendicularity::Absolute => cosine.abs() > eps,
            };
            let kepler_j = vj.norm_squared() * rj.norm();
            let ratio = kepler_i / kepler_j;
            let not_kepler = !(ratio <= 1.0 + eps && ratio >= 1.0 - eps);
            if not_perpendicular || not_kepler {
                anomalous += 1;
            }
        }
        if total == 0 {
            0.0
        } else {
            anomalous as f64 / total as f64
        }
    }
}

impl Nk {
    /// NK of particle `i` over its N_NEIB neighbours (inside 2h_i) in a switch context.
    pub fn particle_indicator<const D: usize>(&self, ctx: &SwitchContext<'_, D>, i: usize) -> f64 {
        let p = ctx.particles;
        let xi = p.position[i];
        let two_h = 2.0 * p.smoothing_length[i];
        let neigh = ctx.neighbours[i]
            .iter()
            .map(|&j| j as usize)
            .map(|j| (ctx.domain.nearest_image(&p.position[j], &xi), j))
            .filter(|(xj, _)| (xj - xi).norm() < two_h)
            .map(|(xj, j)| (xj, ctx.velocity[j]));
        self.indicator(&xi, &ctx.velocity[i], neigh)
    }
}

impl<const D: usize> ViscositySwitch<D> for Nk {
    fn needs_kernel_gradients(&self) -> bool {
        false
    }
    fn name(&self) -> &str {
        "NK"
    }
    fn update(&mut self, ctx: &SwitchContext<'_, D>, active: &[u32], _dt: &[f64]) -> Vec<f64> {
        active
            .par_iter()
            .map(|&i| self.particle_indicator(ctx, i as usize))
            .collect()
    }
}
