//! The ring-layout experiment file (kinds `ring_spreading`, `alignments`, `alignment_map`):
//! its sections, their validation and the CI scale.

use crate::config::{ConfigError, Meta, Numerics, RingSetup, Scale, validate_gas};
use crate::validate::Checker;
use serde::{Deserialize, Serialize};
use std::path::Path;
use switches::SwitchConfig;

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
    /// The label of the file's case this is a realisation of (the same as `label` for a
    /// single realisation); set by [`RingExperiment::with_realisations`].
    #[serde(skip)]
    pub case_label: String,
    /// Which realisation (0-based): its initial state is drawn from
    /// [`crate::rng::realisation_seed`] of the experiment's seed and this index.
    #[serde(skip)]
    pub realisation: usize,
}

impl Case {
    /// The label and its case's label, for [`crate::runner::select_cases`].
    pub fn names(&self) -> [&str; 2] {
        [&self.label, &self.case_label]
    }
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

/// Parses and validates a ring-layout experiment from text (`file` names it in errors), at
/// the paper's scale and at the CI scale.
pub fn parse_ring(text: &str, file: &Path) -> Result<RingExperiment, ConfigError> {
    let mut exp: RingExperiment = crate::validate::parse_validated(text, file)?;
    for c in &mut exp.cases {
        c.case_label = c.label.clone();
    }
    Ok(exp)
}

/// The experiment a run makes: the file at the options' scale, with the options' seed and
/// number of realisations (`--seed`, `--seeds`), and only the cases `--case` selects (by
/// label or by the case a realisation belongs to).
pub fn prepare(file: &Path, opts: &crate::runner::RunOptions) -> anyhow::Result<RingExperiment> {
    let file_exp = load_ring(file)?.at_scale(opts.scale);
    let n = opts.seeds.unwrap_or(file_exp.experiment.seeds);
    let mut exp = file_exp.with_realisations(n);
    if let Some(seed) = opts.seed {
        exp.experiment.seed = seed;
    }
    crate::runner::select_cases(&mut exp.cases, Case::names, &opts.cases, file)?;
    Ok(exp)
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
    parse_ring(&crate::config::read(path)?, path)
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
        self.experiment
            .check_seeds(c, crate::config::ENSEMBLE_KINDS.contains(&kind))?;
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

    /// The experiment with `n` realisations of each case (realisation k of case `L` labelled
    /// `L #k` when n > 1, [`crate::config::realisation_label`]), in the file's order of
    /// cases, realisations of one case together.
    pub fn with_realisations(&self, n: usize) -> RingExperiment {
        let mut e = self.clone();
        e.experiment.seeds = n;
        e.cases = self
            .cases
            .iter()
            .flat_map(|c| {
                (0..n).map(move |k| Case {
                    label: crate::config::realisation_label(&c.label, k, n),
                    case_label: c.label.clone(),
                    realisation: k,
                    ..c.clone()
                })
            })
            .collect();
        e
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
