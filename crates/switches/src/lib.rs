//! Artificial-viscosity switches, one file each, behind [`sph_core::switch::ViscositySwitch`].
//!
//! An experiment file names a switch with a `kind` and its parameters; [`SwitchConfig::build`]
//! turns that into a boxed switch. Adding a switch is one new file plus one variant here.

pub mod balsara;
pub mod cullen_dehnen;
pub mod nk;
pub mod none;
pub mod tdv;

use serde::{Deserialize, Serialize};
use sph_core::SphError;
use sph_core::switch::ViscositySwitch;

/// A switch as written in an experiment file (`switch = { kind = "balsara" }`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SwitchConfig {
    /// AV everywhere: f = 1. (Braced, not a unit variant, so that serde refuses keys
    /// beside `kind`; its Debug text is still `None`.)
    None {},
    /// Balsara (1989) factor, paper Eqs. (1)-(2).
    Balsara(balsara::BalsaraParams),
    /// Morris & Monaghan (1997) time-dependent viscosity, paper Eqs. (8)-(10).
    Tdv(tdv::TdvParams),
    /// The paper's Keplerian recognition switch NK (Sect. 7).
    Nk(nk::NkParams),
    /// Cullen & Dehnen (2010).
    CullenDehnen(cullen_dehnen::CullenDehnenParams),
}

impl SwitchConfig {
    /// The label used in tables.
    pub fn label(&self) -> &'static str {
        match self {
            SwitchConfig::None {} => "None",
            SwitchConfig::Balsara(_) => "B",
            SwitchConfig::Tdv(_) => "TDV",
            SwitchConfig::Nk(_) => "NK",
            SwitchConfig::CullenDehnen(_) => "CD10",
        }
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), SphError> {
        match self {
            SwitchConfig::None {} => Ok(()),
            SwitchConfig::Balsara(p) => p.validate(),
            SwitchConfig::Tdv(p) => p.validate(),
            SwitchConfig::Nk(p) => p.validate(),
            SwitchConfig::CullenDehnen(p) => p.validate(),
        }
    }

    /// Builds the switch for a run in `D` dimensions. `alpha` is the experiment's α, which
    /// the time-dependent switches use to turn their α_i into multipliers f_i = α_i/α.
    pub fn build<const D: usize>(
        &self,
        alpha: f64,
    ) -> Result<Box<dyn ViscositySwitch<D>>, SphError> {
        self.validate()?;
        Ok(match self {
            SwitchConfig::None {} => Box::new(none::NoSwitch),
            SwitchConfig::Balsara(p) => Box::new(balsara::Balsara::new(*p)),
            SwitchConfig::Tdv(p) => Box::new(tdv::Tdv::new(*p, alpha)),
            SwitchConfig::Nk(p) => Box::new(nk::Nk::new(*p)),
            SwitchConfig::CullenDehnen(p) => Box::new(cullen_dehnen::CullenDehnen::new(*p, alpha)),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Deserialize)]
    struct Holder {
        switch: SwitchConfig,
    }

    fn parse(text: &str) -> Result<SwitchConfig, toml::de::Error> {
        toml::from_str::<Holder>(text).map(|h| h.switch)
    }

    #[test]
    fn every_kind_refuses_an_unknown_key() {
        assert_eq!(
            parse(r#"switch = { kind = "none" }"#).unwrap(),
            SwitchConfig::None {}
        );
        for kind in ["none", "balsara", "tdv", "nk", "cullen_dehnen"] {
            let err = parse(&format!(
                r#"switch = {{ kind = "{kind}", epsilonn = 0.1 }}"#
            ))
            .expect_err(kind)
            .to_string();
            assert!(err.contains("epsilonn"), "{kind}: {err}");
        }
    }

    #[test]
    fn the_none_switch_prints_as_before() {
        // Checkpoint fingerprints hold the experiment's Debug text.
        assert_eq!(format!("{:?}", SwitchConfig::None {}), "None");
    }
}
