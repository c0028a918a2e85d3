//! The experiment file of kind `viscosity_calibration`: the ring, the gas, the numerics, the
//! run's length and resolutions, the cases and their predictions, and what `check` refuses.

use crate::config::{ConfigError, Meta, RingSetup, Scale};
use crate::validate::Checker;
use serde::{Deserialize, Serialize};
use sph_core::eos::SoundSpeed;
use sph_core::{CourantSignal, PointMassForces};
use std::path::Path;
use switches::SwitchConfig;

/// `[gas]`: locally isothermal, c(R) = c₀ (R/R₀)^(−q), c₀ = (H/R)₀ v_K(R₀).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gas {
    /// H/R at the ring's radius.
    pub aspect_ratio: f64,
    /// q.
    pub sound_speed_power: f64,
}

/// `[numerics]`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Numerics {
    /// η = h/(m/ρ)^(1/3) (Phantom's hfact); the neighbour number is V₃ (2η)³.
    pub hfact: f64,
    pub courant: f64,
    pub acceleration_factor: f64,
    pub orbit_fraction: f64,
    pub h_tolerance: f64,
    pub max_levels: u32,
    /// The star accretes inside this radius (au).
    pub accretion_radius: f64,
    #[serde(default)]
    pub point_mass_forces: PointMassForces,
    #[serde(default)]
    pub courant_signal: CourantSignal,
}

/// `[run]`: how long, how often s² is sampled, and the fit window (orbits at R₀).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunLength {
    pub orbits: f64,
    pub samples_per_orbit: usize,
    /// The fit of s²(t) starts here.
    pub fit_from_orbits: f64,
    /// The ring's particle numbers, one set of cases each.
    pub resolutions: Vec<usize>,
    /// Independent rings at each resolution (1 each when absent): realisation k > 1 is drawn
    /// from [`crate::rng::realisation_seed`] of the experiment's seed and k − 1.
    #[serde(default)]
    pub realisations: Option<Vec<usize>>,
}

impl RunLength {
    /// The realisations at resolution index `k`.
    pub fn realisations_at(&self, k: usize) -> usize {
        self.realisations
            .as_ref()
            .and_then(|r| r.get(k).copied())
            .unwrap_or(1)
    }
}

/// What the literature predicts for α_SS/(α ⟨h⟩/H).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Prediction {
    /// The pressure-only reference (α = 0): no prediction.
    None,
    /// 1/10 (Lodato & Price 2010).
    #[serde(rename = "lodato_price_2010")]
    LodatoPrice2010,
    /// 31/525 + (9/70π) (β/α) ⟨h⟩/H (Meru & Bate 2012).
    #[serde(rename = "meru_bate_2012")]
    MeruBate2012,
}

impl Prediction {
    /// The predicted ratio α_SS/(α ⟨h⟩/H) at ⟨h⟩/H = `h_over_h` for a case's α and β.
    pub fn ratio(self, alpha: f64, beta: f64, h_over_h: f64) -> Option<f64> {
        match self {
            Prediction::None => None,
            Prediction::LodatoPrice2010 => Some(0.1),
            Prediction::MeruBate2012 => {
                Some(31.0 / 525.0 + 9.0 / (70.0 * std::f64::consts::PI) * beta / alpha * h_over_h)
            }
        }
    }

    pub(crate) fn source(self) -> &'static str {
        match self {
            Prediction::None => "—",
            Prediction::LodatoPrice2010 => "1/10 (Lodato & Price 2010)",
            Prediction::MeruBate2012 => "31/525 + (9/70π)(β/α)⟨h⟩/H (Meru & Bate 2012)",
        }
    }
}

/// One `[[case]]`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationCase {
    pub label: String,
    pub switch: SwitchConfig,
    pub alpha: f64,
    pub beta: f64,
    pub prediction: Prediction,
    /// How the pair AV is written: the paper's Monaghan-Gingold Π_ij (the default) or
    /// Phantom's signal-speed halves.
    #[serde(default)]
    pub viscosity_terms: sph_core::forces::ViscosityTerms,
}

/// `[scale.ci]`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationCi {
    pub resolutions: Option<Vec<usize>>,
    pub realisations: Option<Vec<usize>>,
    pub orbits: Option<f64>,
    pub samples_per_orbit: Option<usize>,
    pub fit_from_orbits: Option<f64>,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationScales {
    pub ci: CalibrationCi,
}

/// An experiment of kind `viscosity_calibration`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationExperiment {
    pub experiment: Meta,
    /// `particles` is overridden by each of `run.resolutions`.
    pub ring: RingSetup,
    pub gas: Gas,
    pub numerics: Numerics,
    pub run: RunLength,
    #[serde(rename = "case")]
    pub cases: Vec<CalibrationCase>,
    #[serde(default)]
    pub scale: CalibrationScales,
}

impl CalibrationExperiment {
    pub fn parse(text: &str, file: &Path) -> Result<Self, ConfigError> {
        crate::validate::parse_validated(text, file)
    }

    pub fn at_scale(&self, scale: Scale) -> Self {
        let mut e = self.clone();
        if scale == Scale::Ci {
            let ci = &self.scale.ci;
            if let Some(r) = &ci.resolutions {
                e.run.resolutions = r.clone();
                e.run.realisations = ci.realisations.clone();
            }
            e.run.orbits = ci.orbits.unwrap_or(e.run.orbits);
            e.run.samples_per_orbit = ci.samples_per_orbit.unwrap_or(e.run.samples_per_orbit);
            e.run.fit_from_orbits = ci.fit_from_orbits.unwrap_or(e.run.fit_from_orbits);
        }
        e
    }

    /// c₀ = (H/R)₀ v_K(R₀), H₀ = (H/R)₀ R₀, the orbital period at R₀ (code units).
    pub fn reference(&self) -> (f64, f64, f64) {
        let gm = sph_core::units::G * self.ring.star_mass;
        let r0 = self.ring.radius;
        let c0 = self.gas.aspect_ratio * (gm / r0).sqrt();
        let period = 2.0 * std::f64::consts::PI * (r0.powi(3) / gm).sqrt();
        (c0, self.gas.aspect_ratio * r0, period)
    }

    pub fn sound_speed(&self) -> SoundSpeed {
        SoundSpeed::PowerLaw {
            sound_speed: self.reference().0,
            reference_radius: self.ring.radius,
            power: self.gas.sound_speed_power,
            radius: sph_core::eos::Radius::Cylindrical,
        }
    }

    pub(crate) fn samples(&self) -> usize {
        (self.run.orbits * self.run.samples_per_orbit as f64).round() as usize
    }

    fn check(&self, c: &Checker) -> Result<(), ConfigError> {
        c.name(&self.experiment.name)?;
        self.experiment.check_seeds(c, false)?;
        self.ring.validate(c)?;
        c.positive_up_to("gas.aspect_ratio", self.gas.aspect_ratio, 0.5)?;
        c.within(
            "gas.sound_speed_power",
            self.gas.sound_speed_power,
            0.0,
            1.5,
        )?;
        let n = &self.numerics;
        c.within("numerics.hfact", n.hfact, 0.8, 2.0)?;
        c.step_control(
            n.courant,
            n.acceleration_factor,
            n.orbit_fraction,
            n.h_tolerance,
            n.max_levels,
        )?;
        let inner = self.ring.radius - self.ring.truncation * self.ring.width;
        c.real(
            "numerics.accretion_radius",
            n.accretion_radius,
            n.accretion_radius >= 0.0 && n.accretion_radius < inner,
            &format!("[0, {inner}): inside the ring's inner edge R₀ − truncation·w (au)"),
        )?;
        self.check_run(c, &self.run, "run")?;
        let ci = self.at_scale(Scale::Ci);
        self.check_run(c, &ci.run, "scale.ci")?;
        c.labels(self.cases.iter().map(|k| k.label.as_str()))?;
        let references = self
            .cases
            .iter()
            .filter(|k| k.prediction == Prediction::None)
            .count();
        if references != 1 {
            return Err(c.invalid(
                "case",
                format!("{references} cases with prediction = \"none\""),
                "exactly one: the pressure-only reference (α = 0, β = 0)",
            ));
        }
        for (k, case) in self.cases.iter().enumerate() {
            let key = |f: &str| format!("case[{k}].{f}");
            c.within(&key("alpha"), case.alpha, 0.0, 10.0)?;
            c.within(&key("beta"), case.beta, 0.0, 20.0)?;
            case.switch
                .validate()
                .map_err(|e| c.invalid(&key("switch"), e, "valid switch parameters"))?;
            let reference = case.prediction == Prediction::None;
            if reference && (case.alpha != 0.0 || case.beta != 0.0) {
                return Err(c.invalid(
                    &key("alpha"),
                    case.alpha,
                    "0 with beta = 0 for the reference (prediction = \"none\")",
                ));
            }
            if !reference && case.alpha <= 0.0 {
                return Err(c.invalid(
                    &key("alpha"),
                    case.alpha,
                    "(0, 10] for a case with a prediction (the ratio divides by α)",
                ));
            }
        }
        Ok(())
    }

    fn check_run(&self, c: &Checker, run: &RunLength, prefix: &str) -> Result<(), ConfigError> {
        let key = |f: &str| format!("{prefix}.{f}");
        c.positive_up_to(&key("orbits"), run.orbits, 1000.0)?;
        c.count(&key("samples_per_orbit"), run.samples_per_orbit, 1, 10_000)?;
        c.real(
            &key("fit_from_orbits"),
            run.fit_from_orbits,
            run.fit_from_orbits >= 0.0 && run.fit_from_orbits < run.orbits,
            "[0, orbits)",
        )?;
        // The fit needs three samples (a slope and its error).
        let spo = run.samples_per_orbit as f64;
        let latest = run.orbits - 2.0 / spo;
        c.real(
            &key("fit_from_orbits"),
            run.fit_from_orbits,
            run.fit_from_orbits <= latest + 1e-9 / spo,
            &format!("[0, {latest}]: three samples in the fit window"),
        )?;
        if run.resolutions.is_empty() {
            return Err(c.invalid(&key("resolutions"), "[]", "at least one particle number"));
        }
        for (k, &n) in run.resolutions.iter().enumerate() {
            c.particles(&format!("{prefix}.resolutions[{k}]"), n)?;
        }
        if let Some(r) = &run.realisations {
            if r.len() != run.resolutions.len() {
                return Err(c.invalid(
                    &key("realisations"),
                    format!("{} values", r.len()),
                    format!("one per resolution ({})", run.resolutions.len()),
                ));
            }
            for (k, &n) in r.iter().enumerate() {
                c.count(&format!("{prefix}.realisations[{k}]"), n, 1, 100)?;
            }
        }
        Ok(())
    }
}

impl crate::validate::Validate for CalibrationExperiment {
    fn validate(&self, c: &Checker) -> Result<(), ConfigError> {
        self.check(c)
    }
    fn at_ci_scale(&self) -> Self {
        self.at_scale(Scale::Ci)
    }
}
