//! Gravity of point masses (a star, a planet) on the gas; no self-gravity.
//!
//! a = −G M (r − r_p) / (|r − r_p|² + ε²)^{3/2} (Plummer softening ε).

use crate::Vector;
use crate::units::G;
use serde::{Deserialize, Serialize};

/// How a point mass moves.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Motion {
    /// At rest at the origin.
    FixedAtOrigin,
    /// On a prescribed circular orbit about the origin in the plane of the first two axes,
    /// anticlockwise: φ(t) = φ_0 + Ω t.
    Circular {
        radius: f64,
        angular_velocity: f64,
        phase: f64,
    },
}

/// A point mass acting on the gas.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PointMass {
    /// Mass (M_sun).
    pub mass: f64,
    /// Plummer softening length ε (au).
    pub softening: f64,
    pub motion: Motion,
    /// Gas particles closer than this (au) are accreted: removed from the gas at the end of
    /// the first of their own steps that ends inside, their mass and momentum counted
    /// (0 = no accretion).
    #[serde(default)]
    pub accretion_radius: f64,
}

impl PointMass {
    /// A star of mass `mass` fixed at the origin with no softening.
    pub fn star(mass: f64) -> Self {
        Self {
            mass,
            softening: 0.0,
            motion: Motion::FixedAtOrigin,
            accretion_radius: 0.0,
        }
    }

    /// The same mass, accreting gas within `radius`.
    pub fn with_accretion_radius(self, radius: f64) -> Self {
        Self {
            accretion_radius: radius,
            ..self
        }
    }

    /// Position at time t.
    pub fn position<const D: usize>(&self, t: f64) -> Vector<D> {
        let mut x = Vector::<D>::zeros();
        if let Motion::Circular {
            radius,
            angular_velocity,
            phase,
        } = self.motion
        {
            let phi = phase + angular_velocity * t;
            x[0] = radius * phi.cos();
            if D > 1 {
                x[1] = radius * phi.sin();
            }
        }
        x
    }

    /// Acceleration at `x` due to this mass, whose position is `at`.
    #[inline]
    pub fn acceleration<const D: usize>(&self, x: &Vector<D>, at: &Vector<D>) -> Vector<D> {
        let d = x - at;
        let r2 = d.norm_squared() + self.softening * self.softening;
        -G * self.mass / (r2 * r2.sqrt()) * d
    }

    /// Potential per unit mass at `x`, −G M / sqrt(r² + ε²).
    pub fn potential<const D: usize>(&self, x: &Vector<D>, at: &Vector<D>) -> f64 {
        let r2 = (x - at).norm_squared() + self.softening * self.softening;
        -G * self.mass / r2.sqrt()
    }

    /// Keplerian angular frequency squared at `x`, G M / (r² + ε²)^{3/2}.
    pub fn omega_squared<const D: usize>(&self, x: &Vector<D>, at: &Vector<D>) -> f64 {
        let r2 = (x - at).norm_squared() + self.softening * self.softening;
        G * self.mass / (r2 * r2.sqrt())
    }
}
