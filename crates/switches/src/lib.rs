//! Artificial-viscosity switches, one file each, behind [`sph_core::switch::ViscositySwitch`].
//!
//! An experiment file names a switch with a `kind` and its parameters; [`SwitchConfig::build`]
//! turns that into a boxed switch. Adding a switch is one new file plus one variant here
//! (`docs/adding-a-switch.md` walks through one, [`balsara_exact`]).
//!
//! Every switch's multiplier scales the whole pair term Π_ij, its linear α c̄ μ and its
//! quadratic β μ² parts alike (Cartwright & Stamatellos 2010, Eq. 2; the engine's default
//! [`sph_core::forces::PairForm`]); `linear_only` wraps any switch to scale the linear term
//! only (see [`term_scope`]).

pub mod balsara;
pub mod balsara_exact;
pub mod chen_nixon;
pub mod cullen_dehnen;
pub mod disc_form;
pub mod gasoline2;
pub mod linear_only;
pub mod nk;
pub mod none;
pub mod reconstruction;
pub mod sphenix;
pub mod tdv;
pub mod term_scope;

use serde::{Deserialize, Serialize};
use sph_core::SphError;
use sph_core::error::check_range;
use sph_core::switch::ViscositySwitch;

/// The bounds every time-dependent α shares: 0 < α_max ≤ 10, 0 ≤ α_min ≤ α_max, and the
/// decay length ℓ in (0, 1].
pub(crate) fn validate_alpha_bounds(
    alpha_max: f64,
    alpha_min: f64,
    decay_length: f64,
) -> Result<(), SphError> {
    let a = alpha_max;
    check_range("alpha_max", a, a > 0.0 && a <= 10.0, "(0, 10]")?;
    let m = alpha_min;
    check_range("alpha_min", m, m >= 0.0 && m <= a, "[0, alpha_max]")?;
    let l = decay_length;
    check_range("decay_length", l, l > 0.0 && l <= 1.0, "(0, 1]")
}

/// Restores per-particle columns from a checkpoint's flat state, which holds them one after
/// another (as a switch's `state` writes them); `Err` naming the switch and the columns if
/// the length does not fit.
pub(crate) fn restore_columns(
    switch: &str,
    names: &str,
    state: &[f64],
    columns: &mut [&mut Vec<f64>],
) -> Result<(), String> {
    let n = columns.first().map_or(0, |c| c.len());
    if state.len() != columns.len() * n {
        return Err(format!(
            "{switch} holds {} values ({names}), the checkpoint {}",
            columns.len() * n,
            state.len()
        ));
    }
    for (column, chunk) in columns.iter_mut().zip(state.chunks(n.max(1))) {
        **column = chunk.to_vec();
    }
    Ok(())
}

/// The signal speed of a pair for the switches' decay and detector normalisation (Cullen &
/// Dehnen 2010, Sect. 2.3): v_sig,ij = (c_i + c_j)/2 − min(0, v_ij·r_ij/|r_ij|), with
/// v_ij = v_i − v_j and r_ij = r_i − r_j (0 for coincident particles); v_sig,i is its
/// maximum over the neighbours, at least c_i.
#[inline]
pub(crate) fn pair_signal_speed<const D: usize>(
    (c_i, c_j): (f64, f64),
    v_ij: &sph_core::Vector<D>,
    r_ij: &sph_core::Vector<D>,
    r: f64,
) -> f64 {
    let approach = if r > 0.0 { v_ij.dot(r_ij) / r } else { 0.0 };
    0.5 * (c_i + c_j) - approach.min(0.0)
}

/// The factor 1/α that turns α_i into multipliers f_i = α_i/α (0 where α = 0).
pub(crate) fn multiplier_scale(alpha_ref: f64) -> f64 {
    if alpha_ref > 0.0 {
        1.0 / alpha_ref
    } else {
        0.0
    }
}

/// A switch as written in an experiment file (`switch = { kind = "balsara" }`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SwitchConfig {
    /// AV everywhere: f = 1. (Braced, not a unit variant, so that serde refuses keys
    /// beside `kind`; its Debug text is still `None`.)
    None {},
    /// Balsara (1989) factor, paper Eqs. (1)-(2).
    Balsara(balsara::BalsaraParams),
    /// The Balsara factor on the linearly exact velocity gradient (Cullen & Dehnen 2010).
    BalsaraExact(balsara::BalsaraParams),
    /// Morris & Monaghan (1997) time-dependent viscosity, paper Eqs. (8)-(10).
    Tdv(tdv::TdvParams),
    /// The paper's Keplerian recognition switch NK (Sect. 7).
    Nk(nk::NkParams),
    /// Cullen & Dehnen (2010).
    CullenDehnen(cullen_dehnen::CullenDehnenParams),
    /// SPHENIX (Borrow et al. 2022): α from the rate of compression, Balsara in the pair.
    Sphenix(sphenix::SphenixParams),
    /// Gasoline2 (Wadsley et al. 2017): compression along ∇P, a neighbour limiter.
    Gasoline2(gasoline2::Gasoline2Params),
    /// Slope-limited velocity reconstruction in Π_ij (Frontiere et al. 2017; Rosswog 2020).
    Reconstruction(reconstruction::ReconstructionParams),
    /// The disc form (Lodato & Price 2010): AV on receding pairs too.
    DiscForm(disc_form::DiscFormParams),
    /// β following another switch's α (Chen & Nixon 2025): Eq. (2), as every switch is.
    ChenNixon(chen_nixon::ChenNixonParams),
    /// Another switch's multiplier on the linear term only (β μ² unswitched, as in Phantom).
    LinearOnly(linear_only::LinearOnlyParams),
}

impl SwitchConfig {
    /// The label used in tables.
    pub fn label(&self) -> &'static str {
        match self {
            SwitchConfig::None {} => "None",
            SwitchConfig::Balsara(_) => "B",
            SwitchConfig::BalsaraExact(_) => "B-exact",
            SwitchConfig::Tdv(_) => "TDV",
            SwitchConfig::Nk(_) => "NK",
            SwitchConfig::CullenDehnen(_) => "CD10",
            SwitchConfig::Sphenix(_) => "SPHENIX",
            SwitchConfig::Gasoline2(_) => "G2",
            SwitchConfig::Reconstruction(_) => "Rec",
            SwitchConfig::DiscForm(_) => "LP10",
            SwitchConfig::ChenNixon(_) => "β∝α",
            SwitchConfig::LinearOnly(_) => "α only",
        }
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), SphError> {
        match self {
            SwitchConfig::None {} => Ok(()),
            SwitchConfig::Balsara(p) => p.validate(),
            SwitchConfig::BalsaraExact(p) => p.validate(),
            SwitchConfig::Tdv(p) => p.validate(),
            SwitchConfig::Nk(p) => p.validate(),
            SwitchConfig::CullenDehnen(p) => p.validate(),
            SwitchConfig::Sphenix(p) => p.validate(),
            SwitchConfig::Gasoline2(p) => p.validate(),
            SwitchConfig::Reconstruction(p) => p.validate(),
            SwitchConfig::DiscForm(p) => p.validate(),
            SwitchConfig::ChenNixon(p) => p.validate(),
            SwitchConfig::LinearOnly(p) => p.validate(),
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
            SwitchConfig::BalsaraExact(p) => Box::new(balsara_exact::BalsaraExact::new(*p)),
            SwitchConfig::Tdv(p) => Box::new(tdv::Tdv::new(*p, alpha)),
            SwitchConfig::Nk(p) => Box::new(nk::Nk::new(*p)),
            SwitchConfig::CullenDehnen(p) => Box::new(cullen_dehnen::CullenDehnen::new(*p, alpha)),
            SwitchConfig::Sphenix(p) => Box::new(sphenix::Sphenix::new(*p, alpha)),
            SwitchConfig::Gasoline2(p) => Box::new(gasoline2::Gasoline2::new(*p, alpha)),
            SwitchConfig::Reconstruction(p) => Box::new(reconstruction::Reconstructed::new(*p, D)),
            SwitchConfig::DiscForm(_) => Box::new(disc_form::DiscForm),
            SwitchConfig::ChenNixon(p) => Box::new(term_scope::TermScope::new(
                p.base.build::<D>(alpha)?,
                false,
                "β∝α",
            )),
            SwitchConfig::LinearOnly(p) => Box::new(term_scope::TermScope::new(
                p.base.build::<D>(alpha)?,
                true,
                "α only",
            )),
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
        for kind in [
            "none",
            "balsara",
            "balsara_exact",
            "tdv",
            "nk",
            "cullen_dehnen",
            "sphenix",
            "gasoline2",
            "reconstruction",
            "disc_form",
            "chen_nixon",
            "linear_only",
        ] {
            let err = parse(&format!(
                r#"switch = {{ kind = "{kind}", epsilonn = 0.1 }}"#
            ))
            .expect_err(kind)
            .to_string();
            assert!(err.contains("epsilonn"), "{kind}: {err}");
        }
    }

    #[test]
    fn chen_nixon_wraps_any_other_switch_and_refuses_itself() {
        let cn = parse(r#"switch = { kind = "chen_nixon", base = { kind = "tdv" } }"#).unwrap();
        let built = cn.build::<2>(1.0).unwrap();
        assert_eq!(built.name(), "TDV β∝α");
        assert!(!built.pair_form().linear_term_only);
        let default = parse(r#"switch = { kind = "chen_nixon" }"#).unwrap();
        assert_eq!(default.build::<2>(1.0).unwrap().name(), "CD10 β∝α");
        let nested =
            parse(r#"switch = { kind = "chen_nixon", base = { kind = "chen_nixon" } }"#).unwrap();
        assert!(
            nested
                .validate()
                .unwrap_err()
                .to_string()
                .contains("chen_nixon")
        );
    }

    #[test]
    fn linear_only_scopes_any_switch_to_the_linear_term_and_chen_nixon_undoes_it() {
        let lin =
            parse(r#"switch = { kind = "linear_only", base = { kind = "balsara" } }"#).unwrap();
        let built = lin.build::<2>(1.0).unwrap();
        assert_eq!(built.name(), "B α only");
        assert!(built.pair_form().linear_term_only);
        // The disc form keeps its own form with the scope set.
        let disc =
            parse(r#"switch = { kind = "linear_only", base = { kind = "disc_form" } }"#).unwrap();
        let form = disc.build::<2>(1.0).unwrap().pair_form();
        assert!(form.linear_term_only && form.receding_pairs);
        let undone = parse(
            r#"switch = { kind = "chen_nixon", base = { kind = "linear_only", base = { kind = "nk" } } }"#,
        )
        .unwrap();
        assert!(!undone.build::<2>(1.0).unwrap().pair_form().linear_term_only);
        // A base is required, and a scope wrapper is no base of linear_only.
        assert!(parse(r#"switch = { kind = "linear_only" }"#).is_err());
        for base in ["linear_only", "chen_nixon"] {
            let nested = parse(&format!(
                r#"switch = {{ kind = "linear_only", base = {{ kind = "{base}", base = {{ kind = "tdv" }} }} }}"#
            ))
            .unwrap();
            let err = nested.validate().unwrap_err().to_string();
            assert!(err.contains(&format!("`base` = {base}:")), "{err}");
        }
    }

    #[test]
    fn a_state_of_columns_round_trips_and_a_wrong_length_is_refused() {
        let mut cd = cullen_dehnen::CullenDehnen::new(Default::default(), 1.0);
        ViscositySwitch::<2>::init(&mut cd, 3);
        let state = vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        ViscositySwitch::<2>::restore(&mut cd, &state).unwrap();
        assert_eq!(ViscositySwitch::<2>::state(&cd), state);
        let err = ViscositySwitch::<2>::restore(&mut cd, &state[..5]).unwrap_err();
        assert!(
            err.contains("CD10 holds 6 values (α, α_loc), the checkpoint 5"),
            "{err}"
        );
    }

    #[test]
    fn the_none_switch_prints_as_before() {
        // Checkpoint fingerprints hold the experiment's Debug text.
        assert_eq!(format!("{:?}", SwitchConfig::None {}), "None");
    }
}
