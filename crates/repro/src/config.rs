//! Experiment files: serde structs with `deny_unknown_fields`, and validation that names the
//! file, the key and the allowed range.

use crate::validate::Checker;
use serde::{Deserialize, Serialize};
use sph_core::{Kernel, TimeStepping};
use std::path::{Path, PathBuf};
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

/// The kinds that run ensembles (`[experiment] seeds`, `--seeds`).
pub const ENSEMBLE_KINDS: &[&str] = &["ring_spreading", "alignments", "planet_disc"];

/// Which size of run: `paper` (the default) or the small `ci` scale the tests use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Scale {
    Ci,
    #[default]
    Paper,
}

impl Scale {
    /// The scale as the command line and `run.toml` spell it.
    pub fn name(self) -> &'static str {
        match self {
            Scale::Ci => "ci",
            Scale::Paper => "paper",
        }
    }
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
#[derive(Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Meta {
    pub name: String,
    pub description: String,
    /// Experiment kind; selects the runner.
    pub kind: String,
    pub seed: u64,
    /// Independent realisations of every case (initial states drawn from `seed`, see
    /// [`crate::rng::realisation_seed`]); 1 when absent. `--seeds` overrides it.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub seeds: usize,
}

/// As `#[derive(Debug)]` would print it, but without `seeds` while it is 1: a planet-disc
/// checkpoint's fingerprint is the experiment's Debug text, and checkpoints written before
/// the field existed must stay valid.
impl std::fmt::Debug for Meta {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut d = f.debug_struct("Meta");
        d.field("name", &self.name)
            .field("description", &self.description)
            .field("kind", &self.kind)
            .field("seed", &self.seed);
        if self.seeds != 1 {
            d.field("seeds", &self.seeds);
        }
        d.finish()
    }
}

fn one() -> usize {
    1
}

fn is_one(n: &usize) -> bool {
    *n == 1
}

/// Most realisations a file or `--seeds` may ask for.
pub const MAX_SEEDS: usize = 1000;

impl Meta {
    /// Checks `seeds`: in [1, MAX_SEEDS], and 1 for kinds that run one realisation.
    pub fn check_seeds(&self, c: &Checker, kind_has_ensembles: bool) -> Result<(), ConfigError> {
        c.count("experiment.seeds", self.seeds, 1, MAX_SEEDS)?;
        if self.seeds > 1 && !kind_has_ensembles {
            return Err(c.invalid(
                "experiment.seeds",
                self.seeds.to_string(),
                format!("1 for kind `{}` (it runs one realisation)", self.kind),
            ));
        }
        Ok(())
    }
}

/// The label of realisation `index` (0-based) of a case labelled `label` in an ensemble of
/// `of`: the label itself for a single realisation, else `label #k` with k = index + 1.
/// (`#` is not allowed in a file's labels, so these never collide with one; in file names
/// it becomes `.`, see [`crate::validate::file_label`].)
pub fn realisation_label(label: &str, index: usize, of: usize) -> String {
    if of <= 1 {
        label.to_owned()
    } else {
        format!("{label} #{}", index + 1)
    }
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

/// `[numerics]`.
#[derive(Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Numerics {
    pub kernel: Kernel,
    pub neighbours: f64,
    pub stepping: TimeStepping,
    /// Block levels below the sample interval that the tick grid starts with; it deepens by
    /// itself when a particle needs a shorter step.
    pub max_levels: u32,
    /// The deepest block level a particle may take (a shorter step stops the run with an
    /// error naming the particle); absent: no cap but the tick grid's exactness.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub level_cap: Option<u32>,
    pub courant: f64,
    pub acceleration_factor: f64,
    pub orbit_fraction: f64,
    /// Synchronisation and sampling interval (years); also the longest time step.
    pub sample_interval_years: f64,
    pub h_tolerance: f64,
    /// Where the star's and planet's pull is integrated: `"substepped"` (the default:
    /// kick-drift-kick substeps inside each SPH step, RESPA; the SPH step sees the SPH
    /// acceleration only) or `"in_step"` (in the SPH step's own kicks, every criterion on
    /// the total acceleration: the scheme before substepping).
    #[serde(default)]
    pub point_mass_forces: sph_core::PointMassForces,
    /// The Courant condition's signal speed: `"phantom"` (the default: c_i + β times the
    /// fastest approach, ≈ c) or `"monaghan"` (max_j c_i + c_j − 3 min(0, v_ij·r̂_ij), ≈ 2c).
    #[serde(default)]
    pub courant_signal: sph_core::CourantSignal,
}

/// As `#[derive(Debug)]` would print it, but without `level_cap` while it is unset: a
/// planet-disc checkpoint's fingerprint is the experiment's Debug text, and checkpoints and
/// records written before the field existed must stay valid.
impl std::fmt::Debug for Numerics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut d = f.debug_struct("Numerics");
        d.field("kernel", &self.kernel)
            .field("neighbours", &self.neighbours)
            .field("stepping", &self.stepping)
            .field("max_levels", &self.max_levels);
        if let Some(cap) = self.level_cap {
            d.field("level_cap", &cap);
        }
        d.field("courant", &self.courant)
            .field("acceleration_factor", &self.acceleration_factor)
            .field("orbit_fraction", &self.orbit_fraction)
            .field("sample_interval_years", &self.sample_interval_years)
            .field("h_tolerance", &self.h_tolerance)
            .field("point_mass_forces", &self.point_mass_forces)
            .field("courant_signal", &self.courant_signal)
            .finish()
    }
}

impl Numerics {
    /// Checks the values against their allowed ranges, for a run of `duration_years`.
    pub fn validate(&self, c: &Checker, duration_years: f64) -> Result<(), ConfigError> {
        c.within("numerics.neighbours", self.neighbours, 2.0, 1000.0)?;
        c.step_control(
            self.courant,
            self.acceleration_factor,
            self.orbit_fraction,
            self.h_tolerance,
            self.max_levels,
        )?;
        if let Some(cap) = self.level_cap {
            c.count(
                "numerics.level_cap",
                cap as usize,
                self.max_levels as usize,
                52,
            )?;
        }
        c.sample_interval(
            "numerics.sample_interval_years",
            self.sample_interval_years,
            duration_years,
        )
    }

    /// The engine configuration these numerics give, with the physics of a run: pressure on
    /// or off, the sound speed (of pressure and AV), α, β and the "∇·v < 0 only" gate.
    pub fn engine_config(
        &self,
        pressure: bool,
        sound_speed: sph_core::eos::SoundSpeed,
        alpha: f64,
        beta: f64,
        av_only_where_converging: bool,
    ) -> sph_core::SimulationConfig {
        sph_core::SimulationConfig {
            kernel: self.kernel,
            neighbours: self.neighbours,
            pressure,
            sound_speed,
            alpha,
            beta,
            av_only_where_converging,
            courant: self.courant,
            acceleration_factor: self.acceleration_factor,
            orbit_fraction: self.orbit_fraction,
            dt_max: sph_core::units::years_to_code(self.sample_interval_years),
            max_levels: self.max_levels,
            level_cap: self.level_cap,
            stepping: self.stepping,
            point_mass_forces: self.point_mass_forces,
            courant_signal: self.courant_signal,
            h_tolerance: self.h_tolerance,
            // The paper's discs live in open space.
            periodic_box: None,
            // The paper's Π_ij (Phantom's signal-speed form is chosen by the cross-code kind).
            viscosity_terms: sph_core::forces::ViscosityTerms::MonaghanGingold,
            // Memory order only: changes no physics, only the order of round-off.
            spatial_reorder: true,
        }
    }
}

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

/// Reads an experiment file, naming it in the error.
pub(crate) fn read(path: &Path) -> Result<String, ConfigError> {
    std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
        file: path.to_owned(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn meta_debug_omits_one_realisation_as_checkpoint_fingerprints_need() {
        let mut m = Meta {
            name: "a".into(),
            description: "b".into(),
            kind: "c".into(),
            seed: 7,
            seeds: 1,
        };
        // The text `#[derive(Debug)]` printed before `seeds` existed.
        let before = r#"Meta { name: "a", description: "b", kind: "c", seed: 7 }"#;
        assert_eq!(format!("{m:?}"), before);
        m.seeds = 3;
        assert!(format!("{m:?}").ends_with("seed: 7, seeds: 3 }"));
    }

    #[test]
    fn numerics_debug_omits_an_unset_level_cap_as_checkpoint_fingerprints_need() {
        let mut n: Numerics = toml::from_str(
            r#"
            kernel = "cubic_spline"
            neighbours = 50.0
            stepping = "block"
            max_levels = 14
            courant = 0.3
            acceleration_factor = 0.3
            orbit_fraction = 0.005
            sample_interval_years = 1.0
            h_tolerance = 1e-6
            "#,
        )
        .expect("a valid [numerics]");
        // The text `#[derive(Debug)]` printed before `level_cap` existed.
        let before = "Numerics { kernel: CubicSpline, neighbours: 50.0, stepping: Block, \
                      max_levels: 14, courant: 0.3, acceleration_factor: 0.3, \
                      orbit_fraction: 0.005, sample_interval_years: 1.0, h_tolerance: 1e-6, \
                      point_mass_forces: Substepped, courant_signal: Phantom }";
        assert_eq!(format!("{n:?}"), before);
        n.level_cap = Some(20);
        assert!(format!("{n:?}").contains("max_levels: 14, level_cap: 20, courant"));
    }
}
