//! A switch's multiplier on the linear term only: ᾱ_ij = α (f_i + f_j)/2 and a constant β,
//! so β μ_ij² acts at full strength on every approaching pair whatever the switch says.
//! Not the paper's Eq. (2) (which scales the whole Π_ij, the engine's default), but the form
//! of Phantom's switches and of this engine's results before Eq. (2) was its default: a
//! wrapper, so that any switch can be set beside itself under both readings.

use crate::SwitchConfig;
use serde::{Deserialize, Serialize};
use sph_core::SphError;

/// The switch whose multiplier scales the linear term.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinearOnlyParams {
    /// Any switch but a scope wrapper (`linear_only`, `chen_nixon`).
    pub base: Box<SwitchConfig>,
}

impl LinearOnlyParams {
    pub fn validate(&self) -> Result<(), SphError> {
        let wrapper = match *self.base {
            SwitchConfig::LinearOnly(_) => Some("linear_only"),
            SwitchConfig::ChenNixon(_) => Some("chen_nixon"),
            _ => None,
        };
        if let Some(kind) = wrapper {
            return Err(SphError::InvalidParameter {
                name: "base",
                value: kind.into(),
                allowed: "any switch kind but `linear_only` and `chen_nixon`",
            });
        }
        self.base.validate()
    }
}
