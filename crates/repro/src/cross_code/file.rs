//! The experiment file of kind `cross_code_ring`: the other code's dump, the star, the
//! numerics, the cases and the annuli, and what `check` refuses.

use crate::config::{ConfigError, Meta, Scale};
use crate::readers::phantom_dump::{DumpParticles, PhantomDump};
use crate::validate::Checker;
use serde::{Deserialize, Serialize};
use sph_core::forces::ViscosityTerms;
use sph_core::{CourantSignal, PointMassForces};
use std::path::{Path, PathBuf};
use switches::SwitchConfig;

/// `[initial]`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    /// The other code's initial state (a full Phantom dump).
    pub phantom_dump: PathBuf,
}

/// `[star]`, in the dump's code units (converted as the dump is).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Star {
    pub mass: f64,
    pub accretion_radius: f64,
}

/// `[numerics]`: the engine's step control (h, kernel and neighbours come from the dump).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrossNumerics {
    pub courant: f64,
    pub acceleration_factor: f64,
    pub orbit_fraction: f64,
    pub h_tolerance: f64,
    pub max_levels: u32,
    /// Synchronisation points (and samples) between the start and the end.
    pub samples: usize,
    #[serde(default)]
    pub point_mass_forces: PointMassForces,
    #[serde(default)]
    pub courant_signal: CourantSignal,
    /// Run every case a second time with the Courant factor, the acceleration factor and the
    /// orbit fraction halved: our time-step error beside the other code's.
    #[serde(default)]
    pub halved_steps: bool,
}

/// `[profile]`: Σ(R)'s annuli (au).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProfileBins {
    pub r_min: f64,
    pub r_max: f64,
    pub bins: usize,
}

/// One `[[case]]`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrossCase {
    pub label: String,
    pub switch: SwitchConfig,
    pub alpha: f64,
    pub beta: f64,
    pub pressure: bool,
    /// The other code's dump of the same state at the end; the run ends at its time.
    pub compare: PathBuf,
    /// Which of the other code's runs this one is set beside ("—" for a case of ours alone).
    #[serde(default)]
    pub compare_label: Option<String>,
    /// How our pair AV is written: the paper's Monaghan-Gingold Π_ij (the default) or
    /// Phantom's signal-speed halves ([`ViscosityTerms`]).
    #[serde(default)]
    pub viscosity_terms: ViscosityTerms,
    /// The other code's dump after one short step from the initial state with this case's
    /// physics: its SPH acceleration there, (v₁ − v₀)/Δt less the star's mean pull, is set
    /// beside ours on the initial state, particle by particle.
    #[serde(default)]
    pub step: Option<PathBuf>,
    /// The other code's run of `compare` with every step criterion halved, for its
    /// time-step error.
    #[serde(default)]
    pub compare_halved: Option<PathBuf>,
    /// This case's synchronisation points, where its run is shorter or longer than the
    /// others' (`numerics.samples` otherwise; the CI scale's `samples` replaces both).
    #[serde(default)]
    pub samples: Option<usize>,
}

impl CrossCase {
    /// The synchronisation points of this case's run.
    pub fn samples(&self, numerics: &CrossNumerics) -> usize {
        self.samples.unwrap_or(numerics.samples)
    }
}

/// `[scale.ci]`: the run ends at this fraction of the compared dump's time.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrossCi {
    pub end_fraction: Option<f64>,
    pub samples: Option<usize>,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrossScales {
    pub ci: CrossCi,
}

/// An experiment of kind `cross_code_ring`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrossCodeExperiment {
    pub experiment: Meta,
    pub initial: Initial,
    pub star: Star,
    pub numerics: CrossNumerics,
    pub profile: ProfileBins,
    #[serde(rename = "case")]
    pub cases: Vec<CrossCase>,
    #[serde(default)]
    pub scale: CrossScales,
    /// Set by `at_scale`: the fraction of the compared dumps' time a run lasts.
    #[serde(skip)]
    pub end_fraction: f64,
}

/// The project root of an experiment file (the parent of its folder).
pub(crate) fn root_of(file: &Path) -> PathBuf {
    file.canonicalize()
        .ok()
        .and_then(|f| f.parent()?.parent().map(Path::to_path_buf))
        .unwrap_or_else(|| PathBuf::from("."))
}

impl CrossCodeExperiment {
    pub fn parse(text: &str, file: &Path) -> Result<Self, ConfigError> {
        let mut e: Self = crate::validate::parse_validated(text, file)?;
        e.end_fraction = 1.0;
        Ok(e)
    }

    pub fn at_scale(&self, scale: Scale) -> Self {
        let mut e = self.clone();
        e.end_fraction = 1.0;
        if scale == Scale::Ci {
            e.end_fraction = self.scale.ci.end_fraction.unwrap_or(1.0);
            e.numerics.samples = self.scale.ci.samples.unwrap_or(e.numerics.samples);
            if self.scale.ci.samples.is_some() {
                for case in &mut e.cases {
                    case.samples = None;
                }
            }
        }
        e
    }

    fn check(&self, c: &Checker) -> Result<(), ConfigError> {
        c.name(&self.experiment.name)?;
        self.experiment.check_seeds(c, false)?;
        c.positive_up_to("star.mass", self.star.mass, 1e6)?;
        c.within(
            "star.accretion_radius",
            self.star.accretion_radius,
            0.0,
            1e6,
        )?;
        let n = &self.numerics;
        c.step_control(
            n.courant,
            n.acceleration_factor,
            n.orbit_fraction,
            n.h_tolerance,
            n.max_levels,
        )?;
        c.count("numerics.samples", n.samples, 1, 100_000)?;
        let p = &self.profile;
        c.interval("profile", [p.r_min, p.r_max])?;
        c.real("profile.r_min", p.r_min, p.r_min >= 0.0, "[0, r_max)")?;
        c.count("profile.bins", p.bins, 1, 100_000)?;
        if let Some(f) = self.scale.ci.end_fraction {
            c.positive_up_to("scale.ci.end_fraction", f, 1.0)?;
        }
        c.labels(self.cases.iter().map(|k| k.label.as_str()))?;
        if self.cases.is_empty() {
            return Err(c.invalid("case", "none", "at least one [[case]]"));
        }
        let root = root_of(c.file);
        let dump =
            |key: &str, path: &Path, need_velocities: bool| -> Result<DumpParticles, ConfigError> {
                PhantomDump::read(&root.join(path))
                    .and_then(|d| d.particles(need_velocities))
                    .map_err(|e| {
                        c.invalid(
                            key,
                            path.display(),
                            format!("a readable Phantom dump ({e})"),
                        )
                    })
            };
        let initial = dump("initial.phantom_dump", &self.initial.phantom_dump, true)?;
        if initial.sound_speed.is_none() {
            return Err(c.invalid(
                "initial.phantom_dump",
                self.initial.phantom_dump.display(),
                "a dump of an isothermal or locally isothermal gas (ieos 1 or 3)",
            ));
        }
        // Every particle must start outside the star's accretion radius, or the run would
        // end with particles missing from its first step (or none at all).
        let nearest = initial
            .position
            .iter()
            .map(|x| x.norm())
            .fold(f64::INFINITY, f64::min);
        let (length, _, _) = initial.to_ours;
        c.real(
            "star.accretion_radius",
            self.star.accretion_radius,
            self.star.accretion_radius * length < nearest,
            &format!(
                "[0, {:.6}): inside the initial state's nearest particle (the dump's units)",
                nearest / length
            ),
        )?;
        for (k, case) in self.cases.iter().enumerate() {
            let key = |f: &str| format!("case[{k}].{f}");
            c.within(&key("alpha"), case.alpha, 0.0, 10.0)?;
            if let Some(n) = case.samples {
                c.count(&key("samples"), n, 1, 100_000)?;
            }
            c.within(&key("beta"), case.beta, 0.0, 20.0)?;
            case.switch
                .validate()
                .map_err(|e| c.invalid(&key("switch"), e, "valid switch parameters"))?;
            let end = dump(&key("compare"), &case.compare, false)?;
            if end.time <= initial.time {
                return Err(c.invalid(
                    &key("compare"),
                    case.compare.display(),
                    "a dump later than initial.phantom_dump",
                ));
            }
            if let Some(halved) = &case.compare_halved {
                let d = dump(&key("compare_halved"), halved, false)?;
                if d.time != end.time {
                    return Err(c.invalid(
                        &key("compare_halved"),
                        halved.display(),
                        format!(
                            "a dump at the time of `compare` ({} in our units)",
                            end.time
                        ),
                    ));
                }
            }
            if let Some(step) = &case.step {
                let d = dump(&key("step"), step, true)?;
                // The acceleration over the step is the one at its start to O(Δt/t_dyn):
                // a step longer than 1e-5 of the compared run would blur it.
                let dt = d.time - initial.time;
                let longest = 1e-5 * (end.time - initial.time);
                if !(dt > 0.0 && dt <= longest) {
                    return Err(c.invalid(
                        &key("step"),
                        step.display(),
                        format!(
                            "a dump after one short step: its time since the initial state is {dt:.3e}, allowed (0, {longest:.3e}] (1e-5 of `compare`'s)"
                        ),
                    ));
                }
                if d.position.len() != initial.position.len() || d.iorig != initial.iorig {
                    return Err(c.invalid(
                        &key("step"),
                        step.display(),
                        "the initial state's particles, every one active, in the same order (iorig)",
                    ));
                }
            }
        }
        Ok(())
    }
}

impl crate::validate::Validate for CrossCodeExperiment {
    fn validate(&self, c: &Checker) -> Result<(), ConfigError> {
        self.check(c)
    }
    fn at_ci_scale(&self) -> Self {
        self.at_scale(Scale::Ci)
    }
}
