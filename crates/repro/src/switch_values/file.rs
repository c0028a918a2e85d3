//! The experiment file of kind `switch_values`: the ring, how it settles, the convergence
//! zone, what is measured and swept, and what `check` refuses.

use crate::config::{Meta, Numerics, RingSetup, validate_av, validate_gas};
use crate::validate::{Checker, MAX_DURATION_YEARS};
use serde::{Deserialize, Serialize};
use switches::SwitchConfig;
use switches::balsara::BalsaraParams;
use switches::cullen_dehnen::CullenDehnenParams;
use switches::nk::NkParams;
use switches::reconstruction::ReconstructionParams;

/// `[settling]`: how the random ring becomes the settled one.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Settling {
    pub years: f64,
    pub pressure: bool,
    pub temperature: f64,
    pub mean_molecular_weight: f64,
    pub alpha: f64,
    pub beta: f64,
    pub switch: SwitchConfig,
    /// Gas closer than this to the star (au) is accreted while settling (0 = never).
    #[serde(default)]
    pub accretion_radius: f64,
}

/// `[zone]`: the convergence zones.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Zone {
    /// Centre of the zone on the random disc (au).
    pub random_centre: [f64; 2],
    /// Centre of the zone on the settled disc (au).
    pub settled_centre: [f64; 2],
    /// How many neighbours of the central particle converge on it.
    pub members: usize,
    /// Largest convergence speed as a fraction of the central particle's orbital speed.
    pub amplitude: f64,
    /// The second reading: the largest convergence speed in km/s (Sect. 3's "up to
    /// 1.5 km/s"), whatever fraction of the true orbital speed that is.
    pub absolute_speed_kms: f64,
}

/// `[measure]`: the switch parameters the values are computed with.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Measure {
    pub balsara: BalsaraParams,
    pub nk: NkParams,
    pub cullen_dehnen: CullenDehnenParams,
    /// The reconstruction whose surviving fraction of AV is measured (ours).
    pub reconstruction: ReconstructionParams,
}

/// `[robustness]`: sweeps the paper only asserts.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Robustness {
    pub particles: Vec<usize>,
    pub neighbours: Vec<f64>,
    pub amplitudes: Vec<f64>,
    pub epsilons: Vec<f64>,
}

/// `[scale.ci]`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwitchValuesCi {
    pub particles: Option<usize>,
    pub settle_years: Option<f64>,
    pub robustness_particles: Option<Vec<usize>>,
}

/// `[scale]`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwitchValuesScales {
    pub ci: SwitchValuesCi,
}

/// An experiment of kind `switch_values`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwitchValuesExperiment {
    pub experiment: Meta,
    pub ring: RingSetup,
    pub settling: Settling,
    pub numerics: Numerics,
    pub zone: Zone,
    pub measure: Measure,
    pub robustness: Robustness,
    #[serde(default)]
    pub scale: SwitchValuesScales,
}

impl SwitchValuesExperiment {
    /// Checks values against their allowed ranges.
    pub fn check(&self, c: &Checker) -> Result<(), crate::ConfigError> {
        c.name(&self.experiment.name)?;
        self.experiment.check_seeds(c, false)?;
        let r = &self.ring;
        r.validate(c)?;
        let s = &self.settling;
        c.real(
            "settling.years",
            s.years,
            (0.0..=MAX_DURATION_YEARS).contains(&s.years),
            &format!("[0, {MAX_DURATION_YEARS}]"),
        )?;
        validate_gas(c, "settling", s.temperature, s.mean_molecular_weight)?;
        validate_av(c, "settling.alpha", s.alpha, "settling.beta", s.beta)?;
        c.switch("settling.switch", &s.switch)?;
        let inner_edge = r.radius - r.width * r.truncation;
        c.real(
            "settling.accretion_radius",
            s.accretion_radius,
            s.accretion_radius >= 0.0 && s.accretion_radius < inner_edge,
            &format!("[0, {inner_edge}) au (inside the ring's inner edge)"),
        )?;
        let settle_span = if s.years > 0.0 {
            s.years
        } else {
            MAX_DURATION_YEARS
        };
        self.numerics.validate(c, settle_span)?;
        let z = &self.zone;
        let far = 1e5;
        c.each(
            "zone.random_centre",
            &z.random_centre,
            |x| x.abs() <= far,
            "each in [-1e5, 1e5] au",
        )?;
        c.each(
            "zone.settled_centre",
            &z.settled_centre,
            |x| x.abs() <= far,
            "each in [-1e5, 1e5] au",
        )?;
        c.real(
            "zone.absolute_speed_kms",
            z.absolute_speed_kms,
            z.absolute_speed_kms > 0.0 && z.absolute_speed_kms < 100.0,
            "(0, 100)",
        )?;
        c.real(
            "zone.amplitude",
            z.amplitude,
            z.amplitude > 0.0 && z.amplitude < 1.0,
            "(0, 1)",
        )?;
        let fewest = self
            .robustness
            .particles
            .iter()
            .copied()
            .chain([r.particles])
            .min()
            .unwrap_or(r.particles);
        c.count(
            "zone.members",
            z.members,
            1,
            fewest.saturating_sub(1).max(1),
        )?;
        c.switch("measure.nk", &SwitchConfig::Nk(self.measure.nk))?;
        c.switch(
            "measure.cullen_dehnen",
            &SwitchConfig::CullenDehnen(self.measure.cullen_dehnen),
        )?;
        c.switch(
            "measure.reconstruction",
            &SwitchConfig::Reconstruction(self.measure.reconstruction),
        )?;
        let rb = &self.robustness;
        for (i, &n) in rb.particles.iter().enumerate() {
            c.particles(&format!("robustness.particles[{i}]"), n)?;
        }
        c.each(
            "robustness.neighbours",
            &rb.neighbours,
            |n| (2.0..=1000.0).contains(&n),
            "each in [2, 1000]",
        )?;
        c.each(
            "robustness.amplitudes",
            &rb.amplitudes,
            |a| a > 0.0 && a < 1.0,
            "each in (0, 1)",
        )?;
        c.each(
            "robustness.epsilons",
            &rb.epsilons,
            |e| e > 0.0 && e < 1.0,
            "each in (0, 1)",
        )?;
        for (key, len) in [
            ("robustness.particles (length)", rb.particles.len()),
            ("robustness.neighbours (length)", rb.neighbours.len()),
            ("robustness.amplitudes (length)", rb.amplitudes.len()),
            ("robustness.epsilons (length)", rb.epsilons.len()),
        ] {
            c.count(key, len, 0, 100)?;
        }
        let ci = &self.scale.ci;
        if let Some(n) = ci.particles {
            c.particles("scale.ci.particles", n)?;
        }
        if let Some(y) = ci.settle_years {
            c.real(
                "scale.ci.settle_years",
                y,
                (0.0..=MAX_DURATION_YEARS).contains(&y),
                &format!("[0, {MAX_DURATION_YEARS}]"),
            )?;
        }
        if let Some(list) = &ci.robustness_particles {
            for (i, &n) in list.iter().enumerate() {
                c.particles(&format!("scale.ci.robustness_particles[{i}]"), n)?;
            }
            c.count("scale.ci.robustness_particles (length)", list.len(), 0, 100)?;
        }
        Ok(())
    }

    /// The experiment at a scale.
    pub fn at_scale(&self, scale: crate::Scale) -> Self {
        let mut e = self.clone();
        if scale == crate::Scale::Ci {
            let ci = &self.scale.ci;
            if let Some(n) = ci.particles {
                e.ring.particles = n;
            }
            if let Some(t) = ci.settle_years {
                e.settling.years = t;
            }
            if let Some(list) = &ci.robustness_particles {
                e.robustness.particles = list.clone();
            }
        }
        e
    }
}

/// Reads and validates a `switch_values` experiment, at the paper's scale and at the CI scale.
pub fn parse(
    text: &str,
    file: &std::path::Path,
) -> Result<SwitchValuesExperiment, crate::ConfigError> {
    crate::validate::parse_validated(text, file)
}

impl crate::validate::Validate for SwitchValuesExperiment {
    fn validate(&self, c: &Checker) -> Result<(), crate::ConfigError> {
        self.check(c)
    }
    fn at_ci_scale(&self) -> Self {
        self.at_scale(crate::Scale::Ci)
    }
}
