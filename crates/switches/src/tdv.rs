//! Time-dependent viscosity (Morris & Monaghan 1997), Cartwright & Stamatellos (2010)
//! Eqs. (8)-(10): dα_i/dt = −(α_i − α*)/τ_i + S_i, S_i = max(−∇·v_i, 0) [× (α_max − α_i),
//! Rosswog et al. 2000], τ_i = h_i/(C₁ c_i).
//!
//! Over a step of length Δt the source is held fixed and the linear equation is integrated
//! exactly: with k = 1/τ (+ S with the Rosswog factor) and the equilibrium α_eq,
//! α(t+Δt) = α_eq + (α(t) − α_eq) e^{−kΔt}. The multiplier is f_i = α_i/α_max, α_max being
//! the experiment's α. It scales the whole Π_ij, so β_ij = β f̄_ij = 2ᾱ_ij for α = 1, β = 2
//! (Morris & Monaghan's β = 2α_i; the paper's Eq. 2).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sph_core::error::{SphError, check_range};
use sph_core::particles::divergence;
use sph_core::particles::reindex_by;
use sph_core::switch::{SwitchContext, ViscositySwitch};

/// Parameters of TDV.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TdvParams {
    /// Floor α* (the paper does not give it).
    pub alpha_floor: f64,
    /// C₁ in τ = h/(C₁ c).
    pub decay_constant: f64,
    /// Multiply the source by (α_max − α_i) (Rosswog et al. 2000).
    pub rosswog_factor: bool,
    /// α_i at t = 0; `None` starts at the floor.
    pub initial_alpha: Option<f64>,
}

impl Default for TdvParams {
    fn default() -> Self {
        Self {
            alpha_floor: 0.1,
            decay_constant: 0.2,
            rosswog_factor: false,
            initial_alpha: None,
        }
    }
}

impl TdvParams {
    pub fn validate(&self) -> Result<(), SphError> {
        let f = self.alpha_floor;
        check_range("alpha_floor", f, (0.0..=10.0).contains(&f), "[0, 10]")?;
        let c = self.decay_constant;
        check_range("decay_constant", c, c > 0.0 && c <= 10.0, "(0, 10]")?;
        if let Some(a) = self.initial_alpha {
            check_range("initial_alpha", a, (0.0..=10.0).contains(&a), "[0, 10]")?;
        }
        Ok(())
    }
}

/// One exact step of Eq. (8) with the source held fixed.
pub fn tdv_step(
    alpha: f64,
    source: f64,
    tau: f64,
    dt: f64,
    params: &TdvParams,
    alpha_max: f64,
) -> f64 {
    let (rate, equilibrium) = if params.rosswog_factor {
        let k = 1.0 / tau + source;
        (k, (params.alpha_floor / tau + source * alpha_max) / k)
    } else {
        (1.0 / tau, params.alpha_floor + source * tau)
    };
    let a = equilibrium + (alpha - equilibrium) * (-rate * dt).exp();
    a.min(alpha_max.max(params.alpha_floor))
}

/// The switch, holding α_i for every particle.
#[derive(Debug, Clone)]
pub struct Tdv {
    params: TdvParams,
    alpha_max: f64,
    alpha: Vec<f64>,
}

impl Tdv {
    pub fn new(params: TdvParams, alpha_max: f64) -> Self {
        Self {
            params,
            alpha_max,
            alpha: Vec::new(),
        }
    }

    /// Current α_i.
    pub fn alphas(&self) -> &[f64] {
        &self.alpha
    }
}

impl<const D: usize> ViscositySwitch<D> for Tdv {
    fn name(&self) -> &str {
        "TDV"
    }
    fn init(&mut self, n: usize) {
        self.alpha = vec![self.params.initial_alpha.unwrap_or(self.params.alpha_floor); n];
    }
    fn reindex(&mut self, indices: &[usize]) {
        reindex_by(&mut self.alpha, indices);
    }
    fn state(&self) -> Vec<f64> {
        self.alpha.clone()
    }
    fn restore(&mut self, state: &[f64]) -> Result<(), String> {
        if state.len() != self.alpha.len() {
            return Err(format!(
                "TDV holds {} α values, the checkpoint {}",
                self.alpha.len(),
                state.len()
            ));
        }
        self.alpha = state.to_vec();
        Ok(())
    }
    fn update(&mut self, ctx: &SwitchContext<'_, D>, active: &[u32], dt: &[f64]) -> Vec<f64> {
        let p = ctx.particles;
        let params = self.params;
        let alpha_max = self.alpha_max;
        let new: Vec<f64> = active
            .par_iter()
            .zip(dt.par_iter())
            .map(|(&i, &dt)| {
                let i = i as usize;
                let source = (-divergence(&p.velocity_gradient[i])).max(0.0);
                let c = p.sound_speed[i].max(1e-300);
                let tau = p.smoothing_length[i] / (params.decay_constant * c);
                tdv_step(self.alpha[i], source, tau, dt, &params, alpha_max)
            })
            .collect();
        for (&i, &a) in active.iter().zip(&new) {
            self.alpha[i as usize] = a;
        }
        let scale = if alpha_max > 0.0 {
            1.0 / alpha_max
        } else {
            0.0
        };
        new.into_iter().map(|a| a * scale).collect()
    }
}
