//! β following the switch (Chen & Nixon 2025, MNRAS 540, 2465): in discs the quadratic term
//! with a constant β dissipates where a switch has turned the linear one off, so they set β
//! to a constant multiple of α, with α from a switch. Here any other switch sets f_i, and the
//! pair uses ᾱ_ij = α (f_i + f_j)/2 and β_ij = β (f_i + f_j)/2, so β_ij/ᾱ_ij = β/α (the
//! experiment's β and α; β = 2α for the customary α = 1, β = 2).
//!
//! That is Eq. (2) of Cartwright & Stamatellos (2010), the engine's default for every switch,
//! so this wrapper is its base switch bit for bit; it differs only from a `linear_only` base
//! (Phantom's form, against which Chen & Nixon proposed it), whose scope it restores.

use crate::SwitchConfig;
use crate::cullen_dehnen::CullenDehnenParams;
use serde::{Deserialize, Serialize};
use sph_core::SphError;

/// The switch that sets α.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ChenNixonParams {
    /// Any switch but this one (Cullen & Dehnen by default, as Phantom's).
    pub base: Box<SwitchConfig>,
}

impl Default for ChenNixonParams {
    fn default() -> Self {
        Self {
            base: Box::new(SwitchConfig::CullenDehnen(CullenDehnenParams::default())),
        }
    }
}

impl ChenNixonParams {
    pub fn validate(&self) -> Result<(), SphError> {
        if matches!(*self.base, SwitchConfig::ChenNixon(_)) {
            return Err(SphError::InvalidParameter {
                name: "base",
                value: "chen_nixon".into(),
                allowed: "any switch kind but `chen_nixon`",
            });
        }
        self.base.validate()
    }
}
