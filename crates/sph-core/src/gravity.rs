//! Gravity of point masses (a star, a planet) on the gas; no self-gravity.
//!
//! a = −G M (r − r_p) / (|r − r_p|² + ε²)^{3/2} (Plummer softening ε).

use crate::Vector;
use crate::error::{SphError, check_range};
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
    /// Integrated as a body: it moves under the gravity of the other point masses (each pair
    /// softened by the larger of the two softenings) and, if `feels_gas`, of the gas (softened
    /// by its own softening, the same law by which the gas feels it, so that momentum is
    /// exchanged pairwise), from this initial position and velocity (code units; the first D
    /// components are used, the others must be zero). Accreted gas adds its mass and momentum.
    /// Kick-drift-kick on its own block level, chosen by the orbit criterion on the two-body
    /// frequencies Ω² = G (M + M_other)/(r² + ε²)^{3/2}. With global steps every pull and
    /// its reaction are kicked together (momentum is conserved to round-off); with block
    /// steps the body samples the gas's pull at its own step ends while the gas near it is
    /// kicked on deeper levels, so the exchange is only as exact as that sampling.
    Integrated {
        position: [f64; 3],
        velocity: [f64; 3],
        #[serde(default)]
        feels_gas: bool,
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

    /// Checks the mass, softening, accretion radius and, for an integrated body, its initial
    /// state (finite; no components beyond D).
    pub fn validate<const D: usize>(&self) -> Result<(), SphError> {
        let m = self.mass;
        check_range("point mass `mass`", m, m > 0.0 && m.is_finite(), "(0, ∞)")?;
        let e = self.softening;
        check_range(
            "point mass `softening`",
            e,
            e >= 0.0 && e.is_finite(),
            "[0, ∞)",
        )?;
        let r = self.accretion_radius;
        check_range(
            "point mass `accretion_radius`",
            r,
            r >= 0.0 && r.is_finite(),
            "[0, ∞)",
        )?;
        if let Motion::Integrated {
            position, velocity, ..
        } = self.motion
        {
            for (name, v) in [("position", position), ("velocity", velocity)] {
                if !v.iter().all(|c| c.is_finite()) || v[D.min(3)..].iter().any(|&c| c != 0.0) {
                    return Err(SphError::InvalidParameter {
                        name: "integrated point mass `position`/`velocity`",
                        value: format!("{name} {v:?}"),
                        allowed: "finite, with zero components beyond the dimension",
                    });
                }
            }
        }
        Ok(())
    }

    /// Whether the mass is integrated as a body (its position is then state, not a formula).
    pub fn is_integrated(&self) -> bool {
        matches!(self.motion, Motion::Integrated { .. })
    }

    /// Position at time t of a prescribed motion; an integrated body's initial position.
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
        if let Motion::Integrated { position, .. } = self.motion {
            x = Vector::<D>::from_fn(|k, _| position[k]);
        }
        x
    }

    /// Velocity at time t of a prescribed motion; an integrated body's initial velocity.
    pub fn velocity<const D: usize>(&self, t: f64) -> Vector<D> {
        let mut v = Vector::<D>::zeros();
        match self.motion {
            Motion::FixedAtOrigin => {}
            Motion::Circular {
                radius,
                angular_velocity,
                phase,
            } => {
                let phi = phase + angular_velocity * t;
                v[0] = -radius * angular_velocity * phi.sin();
                if D > 1 {
                    v[1] = radius * angular_velocity * phi.cos();
                }
            }
            Motion::Integrated { velocity, .. } => v = Vector::<D>::from_fn(|k, _| velocity[k]),
        }
        v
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

/// The state of a point mass integrated as a body (see [`Motion::Integrated`]); its mass is
/// the `PointMass`'s, which grows as it accretes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Body<const D: usize> {
    /// Position at the simulation's current time (drifted with `velocity_half`).
    pub position: Vector<D>,
    /// Velocity at the end of its last step (at a synchronisation point: now).
    pub velocity: Vector<D>,
    pub(crate) velocity_half: Vector<D>,
    pub(crate) acceleration: Vector<D>,
    pub(crate) level: u32,
    pub(crate) step_start: u64,
    /// Whether the gas pulls on it.
    pub(crate) feels_gas: bool,
}

impl<const D: usize> Body<D> {
    /// The body a point mass starts as, or `None` for a prescribed motion.
    pub fn of(mass: &PointMass) -> Option<Self> {
        let Motion::Integrated { feels_gas, .. } = mass.motion else {
            return None;
        };
        Some(Self {
            position: mass.position::<D>(0.0),
            velocity: mass.velocity::<D>(0.0),
            velocity_half: mass.velocity::<D>(0.0),
            acceleration: Vector::<D>::zeros(),
            level: 0,
            step_start: 0,
            feels_gas,
        })
    }
}
