//! Experiment files: serde structs with `deny_unknown_fields`, and validation that names the
//! file, the key and the allowed range.

use crate::validate::Checker;
use serde::{Deserialize, Serialize};
use sph_core::{Kernel, TimeStepping};
use std::path::{Path, PathBuf};
use switches::SwitchConfig;
use thiserror::Error;

/// Why an experiment file was refused.
#[derive(Debug, Error)]
pub enum ConfigError {
    #[error("{file}: cannot read: {source}")]
    Io {
        file: PathBuf,
        source: std::io::Error,
    },
    #[error("{file}: {message}")]
    Parse { file: PathBuf, message: String },
    #[error("{file}: `{key}` = {value}: allowed {allowed}")]
    Invalid {
        file: PathBuf,
        key: String,
        value: String,
        allowed: String,
    },
}

/// Which size of run: `paper` (the default) or the small `ci` scale the tests use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Scale {
    Ci,
    #[default]
    Paper,
}

impl std::str::FromStr for Scale {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "ci" => Ok(Scale::Ci),
            "paper" => Ok(Scale::Paper),
            other => Err(format!("unknown scale `{other}`: allowed `ci` or `paper`")),
        }
    }
}

/// `[experiment]`: what the file is.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Meta {
    pub name: String,
    pub description: String,
    /// Experiment kind; selects the runner.
    pub kind: String,
    pub seed: u64,
}

/// `[ring]`: the initial ring (Sect. 6.1).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RingSetup {
    pub particles: usize,
    /// M_sun.
    pub total_mass: f64,
    /// au.
    pub radius: f64,
    /// Gaussian width w (au).
    pub width: f64,
    /// Particles drawn within R₀ ± truncation·w.
    pub truncation: f64,
    /// M_sun.
    pub star_mass: f64,
}

/// `[disc]`: a power-law disc Σ ∝ R^(−p) on Keplerian orbits (Figs. 2 and 5).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscSetup {
    pub particles: usize,
    /// M_sun.
    pub total_mass: f64,
    /// au.
    pub inner_radius: f64,
    /// au.
    pub outer_radius: f64,
    /// p in Σ ∝ R^(−p).
    pub surface_density_exponent: f64,
    /// M_sun.
    pub star_mass: f64,
    /// Gas closer to the star than this (au) is accreted (0 = never).
    #[serde(default)]
    pub accretion_radius: f64,
}

impl DiscSetup {
    /// Checks the values against their allowed ranges.
    pub fn validate(&self, c: &Checker) -> Result<(), ConfigError> {
        c.particles("disc.particles", self.particles)?;
        c.positive_up_to("disc.total_mass", self.total_mass, 1e3)?;
        c.positive_up_to("disc.outer_radius", self.outer_radius, 1e5)?;
        c.real(
            "disc.inner_radius",
            self.inner_radius,
            self.inner_radius > 0.0 && self.inner_radius < self.outer_radius,
            "(0, outer_radius)",
        )?;
        c.within(
            "disc.surface_density_exponent",
            self.surface_density_exponent,
            -2.0,
            4.0,
        )?;
        c.positive_up_to("disc.star_mass", self.star_mass, 1e3)?;
        let acc = self.accretion_radius;
        c.real(
            "disc.accretion_radius",
            acc,
            acc >= 0.0 && acc < self.inner_radius,
            "[0, inner_radius)",
        )
    }
}

impl RingSetup {
    /// Checks the values against their allowed ranges.
    pub fn validate(&self, c: &Checker) -> Result<(), ConfigError> {
        c.particles("ring.particles", self.particles)?;
        c.positive_up_to("ring.total_mass", self.total_mass, 1e3)?;
        c.positive_up_to("ring.radius", self.radius, 1e5)?;
        c.within("ring.truncation", self.truncation, 1.0, 10.0)?;
        c.real(
            "ring.width",
            self.width,
            self.width > 0.0 && self.width * self.truncation < self.radius,
            "(0, radius/truncation)",
        )?;
        c.positive_up_to("ring.star_mass", self.star_mass, 1e3)
    }
}

/// The isothermal gas: `{prefix}.temperature` (K) and `{prefix}.mean_molecular_weight`.
pub fn validate_gas(
    c: &Checker,
    prefix: &str,
    temperature: f64,
    mean_molecular_weight: f64,
) -> Result<(), ConfigError> {
    c.real(
        &format!("{prefix}.temperature"),
        temperature,
        temperature > 0.0 && temperature < 1e8,
        "(0, 1e8) K",
    )?;
    c.real(
        &format!("{prefix}.mean_molecular_weight"),
        mean_molecular_weight,
        mean_molecular_weight > 0.0 && mean_molecular_weight < 100.0,
        "(0, 100)",
    )
}

/// AV parameters: α in [0, 10] (`alpha_key`), β in [0, 20] (`beta_key`).
pub fn validate_av(
    c: &Checker,
    alpha_key: &str,
    alpha: f64,
    beta_key: &str,
    beta: f64,
) -> Result<(), ConfigError> {
    c.within(alpha_key, alpha, 0.0, 10.0)?;
    c.within(beta_key, beta, 0.0, 20.0)
}

/// `[physics]`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Physics {
    pub pressure: bool,
    /// K, for the isothermal sound speed (used by AV even without pressure).
    pub temperature: f64,
    pub mean_molecular_weight: f64,
    pub beta: f64,
    /// Zero the AV multiplier of particles whose kernel ∇·v > 0 (the second reading of the
    /// paper's "only applied for negative values of ∇·v"); a case may override it.
    pub av_only_where_converging: bool,
    pub duration_years: f64,
}

/// `[numerics]`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Numerics {
    pub kernel: Kernel,
    pub neighbours: f64,
    pub stepping: TimeStepping,
    pub max_levels: u32,
    pub courant: f64,
    pub acceleration_factor: f64,
    pub orbit_fraction: f64,
    /// Synchronisation and sampling interval (years); also the longest time step.
    pub sample_interval_years: f64,
    pub h_tolerance: f64,
}

impl Numerics {
    /// Checks the values against their allowed ranges, for a run of `duration_years`.
    pub fn validate(&self, c: &Checker, duration_years: f64) -> Result<(), ConfigError> {
        c.within("numerics.neighbours", self.neighbours, 2.0, 1000.0)?;
        c.count("numerics.max_levels", self.max_levels as usize, 1, 40)?;
        c.positive_up_to("numerics.courant", self.courant, 1.0)?;
        c.positive_up_to(
            "numerics.acceleration_factor",
            self.acceleration_factor,
            1.0,
        )?;
        c.positive_up_to("numerics.orbit_fraction", self.orbit_fraction, 0.5)?;
        c.sample_interval(
            "numerics.sample_interval_years",
            self.sample_interval_years,
            duration_years,
        )?;
        c.real(
            "numerics.h_tolerance",
            self.h_tolerance,
            self.h_tolerance > 0.0 && self.h_tolerance < 0.1,
            "(0, 0.1)",
        )
    }

    /// The engine configuration these numerics give, with the physics of a run: pressure on
    /// or off, the isothermal sound speed (T in K, μ), α, β and the "∇·v < 0 only" gate.
    pub fn engine_config(
        &self,
        pressure: bool,
        temperature: f64,
        mean_molecular_weight: f64,
        alpha: f64,
        beta: f64,
        av_only_where_converging: bool,
    ) -> sph_core::SimulationConfig {
        sph_core::SimulationConfig {
            kernel: self.kernel,
            neighbours: self.neighbours,
            pressure,
            sound_speed: sph_core::eos::SoundSpeed::Uniform {
                sound_speed: sph_core::units::isothermal_sound_speed(
                    temperature,
                    mean_molecular_weight,
                ),
            },
            alpha,
            beta,
            av_only_where_converging,
            courant: self.courant,
            acceleration_factor: self.acceleration_factor,
            orbit_fraction: self.orbit_fraction,
            dt_max: sph_core::units::years_to_code(self.sample_interval_years),
            max_levels: self.max_levels,
            stepping: self.stepping,
            h_tolerance: self.h_tolerance,
            // The paper's discs live in open space.
            periodic_box: None,
            // Memory order only: changes no physics, only the order of round-off.
            spatial_reorder: true,
        }
    }
}

/// `[diagnostics]` of the ring test.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RingDiagnostics {
    pub bins: usize,
    pub r_min: f64,
    pub r_max: f64,
}

/// One `[[case]]`: a row of the table.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    pub label: String,
    pub alpha: f64,
    pub switch: SwitchConfig,
    /// Overrides `physics.av_only_where_converging` for this case.
    #[serde(default)]
    pub av_only_where_converging: Option<bool>,
    /// Overrides `physics.pressure` for this case (Table 3 has rows with and without).
    #[serde(default)]
    pub pressure: Option<bool>,
    /// True for rows the paper does not have.
    #[serde(default)]
    pub ours: bool,
}

/// `[alignments]`: measure δA± (Sect. 6.2) through the run.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AlignmentSettings {
    /// Close neighbours lie within this many h (paper: 0.5).
    pub radius_factor: f64,
    /// |cc| above this is an alignment (paper: 0.5).
    pub threshold: f64,
    /// Measured at t = 0 and every this many years (a multiple of the sample interval).
    pub interval_years: f64,
}

/// `[figure]` of an alignment map (Fig. 3): the window drawn, in au.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapWindow {
    pub x: [f64; 2],
    pub y: [f64; 2],
}

/// `[scale.ci]`: what the small scale changes.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScaleOverride {
    pub particles: Option<usize>,
    pub duration_years: Option<f64>,
}

/// `[scale]`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scales {
    pub ci: ScaleOverride,
}

/// An experiment of kind `ring_spreading`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RingExperiment {
    pub experiment: Meta,
    pub ring: RingSetup,
    pub physics: Physics,
    pub numerics: Numerics,
    pub diagnostics: RingDiagnostics,
    #[serde(default)]
    pub alignments: Option<AlignmentSettings>,
    #[serde(default)]
    pub figure: Option<MapWindow>,
    #[serde(rename = "case")]
    pub cases: Vec<Case>,
    #[serde(default)]
    pub scale: Scales,
}

/// The experiment kinds that use the ring layout ([`RingExperiment`]).
pub const RING_KINDS: &[&str] = &["ring_spreading", "alignments", "alignment_map"];

/// Reads only `[experiment]` of a file, to list it or choose its runner.
pub fn read_meta(path: &Path) -> Result<Meta, ConfigError> {
    parse_meta(&read(path)?, path)
}

/// Parses only `[experiment]` of a file's text (`file` names it in errors).
pub fn parse_meta(text: &str, file: &Path) -> Result<Meta, ConfigError> {
    #[derive(Deserialize)]
    struct Head {
        experiment: Meta,
    }
    let value: toml::Value = toml::from_str(text).map_err(|e| ConfigError::Parse {
        file: file.to_owned(),
        message: e.to_string(),
    })?;
    let head = Head::deserialize(value).map_err(|e| ConfigError::Parse {
        file: file.to_owned(),
        message: e.to_string(),
    })?;
    Checker::new(file).name(&head.experiment.name)?;
    Ok(head.experiment)
}

fn read(path: &Path) -> Result<String, ConfigError> {
    std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
        file: path.to_owned(),
        source,
    })
}

/// Parses and validates a ring-layout experiment from text (`file` names it in errors), at
/// the paper's scale and at the CI scale.
pub fn parse_ring(text: &str, file: &Path) -> Result<RingExperiment, ConfigError> {
    crate::validate::parse_validated(text, file)
}

impl crate::validate::Validate for RingExperiment {
    fn validate(&self, c: &Checker) -> Result<(), ConfigError> {
        self.check(c)
    }
    fn at_ci_scale(&self) -> Self {
        self.at_scale(Scale::Ci)
    }
}

/// Reads and validates a ring-spreading experiment file.
pub fn load_ring(path: &Path) -> Result<RingExperiment, ConfigError> {
    parse_ring(&read(path)?, path)
}

impl RingExperiment {
    /// Checks every value against its allowed range.
    pub fn check(&self, c: &Checker) -> Result<(), ConfigError> {
        let kind = self.experiment.kind.as_str();
        if !RING_KINDS.contains(&kind) {
            return Err(c.invalid(
                "experiment.kind",
                format!("{kind:?}"),
                format!("one of {RING_KINDS:?} for this file's layout"),
            ));
        }
        c.name(&self.experiment.name)?;
        if kind != "ring_spreading" && self.alignments.is_none() {
            return Err(c.invalid(
                "alignments",
                "missing",
                format!("an [alignments] table for kind `{kind}`"),
            ));
        }
        if kind == "alignment_map" && self.figure.is_none() {
            return Err(c.invalid(
                "figure",
                "missing",
                "a [figure] table with x = [min, max] and y = [min, max] (au)",
            ));
        }
        self.ring.validate(c)?;
        let p = &self.physics;
        validate_gas(c, "physics", p.temperature, p.mean_molecular_weight)?;
        c.within("physics.beta", p.beta, 0.0, 20.0)?;
        c.duration("physics.duration_years", p.duration_years)?;
        let n = &self.numerics;
        n.validate(c, p.duration_years)?;
        let d = &self.diagnostics;
        c.count("diagnostics.bins", d.bins, 1, 100_000)?;
        c.positive_up_to("diagnostics.r_max", d.r_max, 1e5)?;
        c.real(
            "diagnostics.r_min",
            d.r_min,
            d.r_min >= 0.0 && d.r_min < d.r_max,
            "[0, r_max)",
        )?;
        c.labels(self.cases.iter().map(|k| k.label.as_str()))?;
        for (k, case) in self.cases.iter().enumerate() {
            c.within(&format!("case[{k}].alpha"), case.alpha, 0.0, 10.0)?;
            c.switch(&format!("case[{k}].switch"), &case.switch)?;
        }
        if let Some(a) = &self.alignments {
            c.positive_up_to("alignments.radius_factor", a.radius_factor, 2.0)?;
            c.real(
                "alignments.threshold",
                a.threshold,
                a.threshold > 0.0 && a.threshold < 1.0,
                "(0, 1)",
            )?;
            c.multiple_of(
                "alignments.interval_years",
                a.interval_years,
                n.sample_interval_years,
                "numerics.sample_interval_years",
            )?;
        }
        if let Some(w) = &self.figure {
            c.interval("figure.x", w.x)?;
            c.interval("figure.y", w.y)?;
        }
        if let Some(np) = self.scale.ci.particles {
            c.particles("scale.ci.particles", np)?;
        }
        if let Some(t) = self.scale.ci.duration_years {
            c.duration("scale.ci.duration_years", t)?;
        }
        Ok(())
    }

    /// The experiment at a scale: the CI scale replaces what `[scale.ci]` gives.
    pub fn at_scale(&self, scale: Scale) -> RingExperiment {
        let mut e = self.clone();
        if scale == Scale::Ci {
            if let Some(n) = self.scale.ci.particles {
                e.ring.particles = n;
            }
            if let Some(t) = self.scale.ci.duration_years {
                e.physics.duration_years = t;
            }
        }
        e
    }
}
