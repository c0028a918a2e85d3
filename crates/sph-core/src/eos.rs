//! Isothermal equation of state, P = c² ρ, with a uniform or locally isothermal sound speed.

use crate::Vector;
use crate::error::{SphError, check_range};
use serde::{Deserialize, Serialize};

/// How the sound speed is set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SoundSpeed {
    /// The same c everywhere (code units).
    Uniform { sound_speed: f64 },
    /// Locally isothermal: c(R) = c_0 (R/R_0)^(−q), R the cylindrical radius about the origin
    /// in the plane of the first two axes.
    PowerLaw {
        sound_speed: f64,
        reference_radius: f64,
        power: f64,
    },
}

impl SoundSpeed {
    /// The uniform sound speed of isothermal gas at `temperature` (K) with mean molecular
    /// weight `mean_molecular_weight`: c = sqrt(k_B T / μ m_H), in code units.
    pub fn isothermal(temperature: f64, mean_molecular_weight: f64) -> SoundSpeed {
        SoundSpeed::Uniform {
            sound_speed: crate::units::isothermal_sound_speed(temperature, mean_molecular_weight),
        }
    }

    /// Sound speed at position `x`.
    #[inline]
    pub fn at<const D: usize>(&self, x: &Vector<D>) -> f64 {
        match *self {
            SoundSpeed::Uniform { sound_speed } => sound_speed,
            SoundSpeed::PowerLaw {
                sound_speed,
                reference_radius,
                power,
            } => {
                let r2 = if D >= 2 {
                    x[0] * x[0] + x[1] * x[1]
                } else {
                    x[0] * x[0]
                };
                sound_speed * (r2.sqrt() / reference_radius).powf(-power)
            }
        }
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), SphError> {
        match *self {
            SoundSpeed::Uniform { sound_speed } => {
                check_range("sound_speed", sound_speed, sound_speed >= 0.0, "[0, ∞)")
            }
            SoundSpeed::PowerLaw {
                sound_speed,
                reference_radius,
                power,
            } => {
                check_range("sound_speed", sound_speed, sound_speed >= 0.0, "[0, ∞)")?;
                check_range(
                    "reference_radius",
                    reference_radius,
                    reference_radius > 0.0,
                    "(0, ∞)",
                )?;
                check_range("power", power, power.abs() <= 2.0, "[-2, 2]")
            }
        }
    }
}
