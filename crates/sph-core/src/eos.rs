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
    /// Locally isothermal: c(R) = c_0 (R/R_0)^(−q), R the distance from the origin that
    /// `radius` names (the cylindrical radius in the plane of the first two axes unless
    /// told otherwise).
    PowerLaw {
        sound_speed: f64,
        reference_radius: f64,
        power: f64,
        #[serde(default)]
        radius: Radius,
    },
}

/// Which distance from the origin a locally isothermal sound speed is a power of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Radius {
    /// R = sqrt(x² + y²), in the plane of the first two axes (the paper's 2D discs; in
    /// 3D a temperature constant on cylinders).
    #[default]
    Cylindrical,
    /// r = |x|, over every axis: Phantom's locally isothermal disc (`ieos = 3`,
    /// c_s = c_0 r^(−q) with r² = x² + y² + z²; Lodato & Pringle 2007). In 3D it differs
    /// from the cylindrical one by q (z/R)² in c² (6e-4 one scale height above a disc with
    /// H/R = 0.05).
    Spherical,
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
                radius,
            } => {
                let r2 = match radius {
                    Radius::Spherical => x.norm_squared(),
                    Radius::Cylindrical if D >= 2 => x[0] * x[0] + x[1] * x[1],
                    Radius::Cylindrical => x[0] * x[0],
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
                ..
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_power_law_of_the_spherical_or_the_cylindrical_radius() {
        // (3, 4, 12): R = 5, r = 13; c = 2 (R/1)^(−1/2).
        let x = Vector::<3>::new(3.0, 4.0, 12.0);
        let c = |radius| {
            SoundSpeed::PowerLaw {
                sound_speed: 2.0,
                reference_radius: 1.0,
                power: 0.5,
                radius,
            }
            .at(&x)
        };
        assert!((c(Radius::Cylindrical) - 2.0 / 5f64.sqrt()).abs() < 1e-15);
        assert!((c(Radius::Spherical) - 2.0 / 13f64.sqrt()).abs() < 1e-15);
        // An experiment file that names no radius keeps the cylindrical one.
        let read: SoundSpeed = toml::from_str(
            "kind = \"power_law\"\nsound_speed = 2.0\nreference_radius = 1.0\npower = 0.5",
        )
        .unwrap();
        assert_eq!(read.at(&x), c(Radius::Cylindrical));
    }
}
