//! Experiment files: serde structs with `deny_unknown_fields`, and validation that names the
//! file, the key and the allowed range.

use serde::{Deserialize, Serialize};
use sph_core::{Kernel, SphError, TimeStepping};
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
    /// Checks the values against their allowed ranges; `bad(key, value, allowed)` makes the
    /// error that names the file.
    pub fn validate(
        &self,
        bad: &dyn Fn(&str, String, &str) -> ConfigError,
    ) -> Result<(), ConfigError> {
        if self.particles < 100 {
            return Err(bad(
                "disc.particles",
                self.particles.to_string(),
                "[100, ∞)",
            ));
        }
        if !(self.total_mass > 0.0 && self.total_mass.is_finite()) {
            return Err(bad(
                "disc.total_mass",
                self.total_mass.to_string(),
                "(0, ∞)",
            ));
        }
        if !(self.inner_radius > 0.0 && self.inner_radius < self.outer_radius) {
            return Err(bad(
                "disc.inner_radius",
                self.inner_radius.to_string(),
                "(0, outer_radius)",
            ));
        }
        if !self.outer_radius.is_finite() {
            return Err(bad(
                "disc.outer_radius",
                self.outer_radius.to_string(),
                "finite",
            ));
        }
        let p = self.surface_density_exponent;
        if !(-2.0..=4.0).contains(&p) {
            return Err(bad(
                "disc.surface_density_exponent",
                p.to_string(),
                "[-2, 4]",
            ));
        }
        if !(self.star_mass > 0.0 && self.star_mass.is_finite()) {
            return Err(bad("disc.star_mass", self.star_mass.to_string(), "(0, ∞)"));
        }
        let acc = self.accretion_radius;
        if !(acc >= 0.0 && acc < self.inner_radius) {
            return Err(bad(
                "disc.accretion_radius",
                acc.to_string(),
                "[0, inner_radius)",
            ));
        }
        Ok(())
    }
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
    #[derive(Deserialize)]
    struct Head {
        experiment: Meta,
    }
    let text = read(path)?;
    let head: Head = toml::from_str(&text).map_err(|e| ConfigError::Parse {
        file: path.to_owned(),
        message: e.to_string(),
    })?;
    Ok(head.experiment)
}

fn read(path: &Path) -> Result<String, ConfigError> {
    std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
        file: path.to_owned(),
        source,
    })
}

/// Parses and validates a ring-spreading experiment from text (`file` names it in errors).
pub fn parse_ring(text: &str, file: &Path) -> Result<RingExperiment, ConfigError> {
    let exp: RingExperiment = toml::from_str(text).map_err(|e| ConfigError::Parse {
        file: file.to_owned(),
        message: e.to_string(),
    })?;
    exp.validate(file)?;
    Ok(exp)
}

/// Reads and validates a ring-spreading experiment file.
pub fn load_ring(path: &Path) -> Result<RingExperiment, ConfigError> {
    parse_ring(&read(path)?, path)
}

struct Checker<'a> {
    file: &'a Path,
}

impl Checker<'_> {
    fn check(&self, key: &str, value: f64, ok: bool, allowed: &str) -> Result<(), ConfigError> {
        if ok && value.is_finite() {
            Ok(())
        } else {
            Err(ConfigError::Invalid {
                file: self.file.to_owned(),
                key: key.to_owned(),
                value: format!("{value}"),
                allowed: allowed.to_owned(),
            })
        }
    }

    fn engine(&self, prefix: &str, e: SphError) -> ConfigError {
        match e {
            SphError::InvalidParameter {
                name,
                value,
                allowed,
            } => ConfigError::Invalid {
                file: self.file.to_owned(),
                key: format!("{prefix}.{name}"),
                value,
                allowed: allowed.to_owned(),
            },
            other => ConfigError::Parse {
                file: self.file.to_owned(),
                message: other.to_string(),
            },
        }
    }
}

impl RingExperiment {
    /// Checks every value against its allowed range.
    pub fn validate(&self, file: &Path) -> Result<(), ConfigError> {
        let c = Checker { file };
        if !RING_KINDS.contains(&self.experiment.kind.as_str()) {
            return Err(ConfigError::Invalid {
                file: file.to_owned(),
                key: "experiment.kind".into(),
                value: format!("\"{}\"", self.experiment.kind),
                allowed: format!("one of {RING_KINDS:?} for this file's layout"),
            });
        }
        let needs_alignments = self.experiment.kind != "ring_spreading";
        if needs_alignments && self.alignments.is_none() {
            return Err(ConfigError::Invalid {
                file: file.to_owned(),
                key: "alignments".into(),
                value: "missing".into(),
                allowed: format!("an [alignments] table for kind `{}`", self.experiment.kind),
            });
        }
        if self.experiment.kind == "alignment_map" && self.figure.is_none() {
            return Err(ConfigError::Invalid {
                file: file.to_owned(),
                key: "figure".into(),
                value: "missing".into(),
                allowed: "a [figure] table with x = [min, max] and y = [min, max] (au)".into(),
            });
        }
        let r = &self.ring;
        c.check(
            "ring.particles",
            r.particles as f64,
            r.particles >= 100,
            "[100, ∞)",
        )?;
        c.check(
            "ring.total_mass",
            r.total_mass,
            r.total_mass > 0.0,
            "(0, ∞)",
        )?;
        c.check("ring.radius", r.radius, r.radius > 0.0, "(0, ∞)")?;
        c.check(
            "ring.width",
            r.width,
            r.width > 0.0 && r.width * r.truncation < r.radius,
            "(0, radius/truncation)",
        )?;
        c.check(
            "ring.truncation",
            r.truncation,
            r.truncation >= 1.0 && r.truncation <= 10.0,
            "[1, 10]",
        )?;
        c.check("ring.star_mass", r.star_mass, r.star_mass > 0.0, "(0, ∞)")?;
        let p = &self.physics;
        c.check(
            "physics.temperature",
            p.temperature,
            p.temperature > 0.0 && p.temperature < 1e8,
            "(0, 1e8) K",
        )?;
        c.check(
            "physics.mean_molecular_weight",
            p.mean_molecular_weight,
            p.mean_molecular_weight > 0.0 && p.mean_molecular_weight < 100.0,
            "(0, 100)",
        )?;
        c.check(
            "physics.beta",
            p.beta,
            (0.0..=20.0).contains(&p.beta),
            "[0, 20]",
        )?;
        c.check(
            "physics.duration_years",
            p.duration_years,
            p.duration_years > 0.0,
            "(0, ∞)",
        )?;
        let n = &self.numerics;
        c.check(
            "numerics.neighbours",
            n.neighbours,
            (2.0..=1000.0).contains(&n.neighbours),
            "[2, 1000]",
        )?;
        c.check(
            "numerics.max_levels",
            n.max_levels as f64,
            (1..=40).contains(&n.max_levels),
            "[1, 40]",
        )?;
        c.check(
            "numerics.courant",
            n.courant,
            n.courant > 0.0 && n.courant <= 1.0,
            "(0, 1]",
        )?;
        c.check(
            "numerics.acceleration_factor",
            n.acceleration_factor,
            n.acceleration_factor > 0.0 && n.acceleration_factor <= 1.0,
            "(0, 1]",
        )?;
        c.check(
            "numerics.orbit_fraction",
            n.orbit_fraction,
            n.orbit_fraction > 0.0 && n.orbit_fraction <= 0.5,
            "(0, 0.5]",
        )?;
        c.check(
            "numerics.sample_interval_years",
            n.sample_interval_years,
            n.sample_interval_years > 0.0 && n.sample_interval_years <= p.duration_years,
            "(0, duration_years]",
        )?;
        c.check(
            "numerics.h_tolerance",
            n.h_tolerance,
            n.h_tolerance > 0.0 && n.h_tolerance < 0.1,
            "(0, 0.1)",
        )?;
        let d = &self.diagnostics;
        c.check(
            "diagnostics.bins",
            d.bins as f64,
            (1..=100_000).contains(&d.bins),
            "[1, 100000]",
        )?;
        c.check(
            "diagnostics.r_min",
            d.r_min,
            d.r_min >= 0.0 && d.r_min < d.r_max,
            "[0, r_max)",
        )?;
        if self.cases.is_empty() {
            return Err(ConfigError::Invalid {
                file: file.to_owned(),
                key: "case".into(),
                value: "[]".into(),
                allowed: "at least one [[case]]".into(),
            });
        }
        for (k, case) in self.cases.iter().enumerate() {
            c.check(
                &format!("case[{k}].alpha"),
                case.alpha,
                (0.0..=10.0).contains(&case.alpha),
                "[0, 10]",
            )?;
            case.switch
                .validate()
                .map_err(|e| c.engine(&format!("case[{k}].switch"), e))?;
        }
        if let Some(a) = &self.alignments {
            c.check(
                "alignments.radius_factor",
                a.radius_factor,
                a.radius_factor > 0.0 && a.radius_factor <= 2.0,
                "(0, 2]",
            )?;
            c.check(
                "alignments.threshold",
                a.threshold,
                a.threshold > 0.0 && a.threshold < 1.0,
                "(0, 1)",
            )?;
            let every = a.interval_years / n.sample_interval_years;
            c.check(
                "alignments.interval_years",
                a.interval_years,
                every >= 1.0 && (every - every.round()).abs() < 1e-9,
                "a positive multiple of numerics.sample_interval_years",
            )?;
        }
        if let Some(w) = &self.figure {
            c.check(
                "figure.x",
                w.x[1],
                w.x[0] < w.x[1],
                "[min, max] with min < max",
            )?;
            c.check(
                "figure.y",
                w.y[1],
                w.y[0] < w.y[1],
                "[min, max] with min < max",
            )?;
        }
        if let Some(np) = self.scale.ci.particles {
            c.check("scale.ci.particles", np as f64, np >= 100, "[100, ∞)")?;
        }
        if let Some(t) = self.scale.ci.duration_years {
            c.check(
                "scale.ci.duration_years",
                t,
                t >= n.sample_interval_years,
                "[sample_interval_years, ∞)",
            )?;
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
