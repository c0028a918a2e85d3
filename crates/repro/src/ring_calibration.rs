//! The viscosity calibration in 3D, kind `viscosity_calibration`: a Gaussian ring in vertical
//! hydrostatic equilibrium ([`crate::ic::gaussian_ring_3d`]) spreads under pressure, the
//! star's gravity and AV, at several resolutions, and the AV's shear viscosity is read off as a
//! Shakura-Sunyaev α.
//!
//! - s²(t), the mass-weighted variance of the cylindrical radius, grows as 6νt for a narrow
//!   ring ([`diagnostics::ring`]); ν is the least-squares slope of s²(t)/6 over the fit window
//!   (the first part of the run, where the randomly placed particles relax, is left out).
//! - A ring with pressure also spreads without AV (its particle noise and its relaxation);
//!   the case with α = 0 at the same resolution measures that, ν₀. Two readings of the AV's
//!   part, both reported: ν − ν₀ (the pressure-only spreading subtracted) and ν itself (an
//!   upper bound).
//! - α_SS = ν/(c₀ H₀), with c₀ and H₀ = c₀/Ω₀ at the ring's radius R₀, and the ratio
//!   α_SS/(α ⟨h⟩/H₀) that the literature predicts: 1/10 for the disc form (Lodato & Price
//!   2010, Sect. 3.2; Murray 1996's coefficient for the M4 kernel in 3D), and
//!   31/525 + (9/70π) (β/α) ⟨h⟩/H for the Monaghan-Gingold form on approaching pairs
//!   (Meru & Bate 2012, Eq. 6, after Artymowicz & Lubow 1994 and Murray 1996). ⟨h⟩ is the
//!   mass-weighted mean smoothing length, averaged over the fit window's samples.

use crate::config::{ConfigError, Meta, RingSetup, Scale};
use crate::ic::gaussian_ring_3d;
use crate::runner::{self, Progress, RunOptions};
use crate::validate::Checker;
use anyhow::Context;
use diagnostics::ring::{linear_fit, radial_moments};
use plotters::coord::Shift;
use plotters::prelude::*;
use polars::prelude::*;
use serde::{Deserialize, Serialize};
use sph_core::eos::SoundSpeed;
use sph_core::gravity::PointMass;
use sph_core::{CourantSignal, Particles, PointMassForces, Simulation, TimeStepping};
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

    fn source(self) -> &'static str {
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
        }
    }

    fn samples(&self) -> usize {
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

/// One sample of a run.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Sample {
    /// Code units.
    pub time: f64,
    pub radial_variance: f64,
    pub mean_smoothing_length: f64,
    pub accreted: usize,
}

/// The least-squares slope of y(t) and its formal standard error (from the residuals; the
/// samples of a ring's s² are correlated, so the true uncertainty is larger).
pub fn slope_with_error(t: &[f64], y: &[f64]) -> (f64, f64) {
    let (a, b) = linear_fit(t, y);
    let n = t.len() as f64;
    let tm = t.iter().sum::<f64>() / n;
    let stt: f64 = t.iter().map(|ti| (ti - tm).powi(2)).sum();
    let rss: f64 = t
        .iter()
        .zip(y)
        .map(|(ti, yi)| (yi - a - b * ti).powi(2))
        .sum();
    let error = if n > 2.0 && stt > 0.0 {
        (rss / (n - 2.0) / stt).sqrt()
    } else {
        f64::NAN
    };
    (b, error)
}

/// One case at one resolution.
#[derive(Debug, Clone)]
pub struct CalibrationRun {
    pub particles: usize,
    /// Which ring at this resolution (0-based).
    pub realisation: usize,
    pub case: CalibrationCase,
    pub samples: Vec<Sample>,
    /// ν from the fit window's slope of s²/6, and its formal error (code units).
    pub viscosity: f64,
    pub viscosity_error: f64,
    /// ⟨h⟩/H₀ over the fit window.
    pub h_over_h: f64,
    pub wall_seconds: f64,
    pub particle_updates: u64,
}

/// A run's α_SS and ratio, in both readings.
#[derive(Debug, Clone, Copy)]
pub struct Calibrated {
    pub alpha_ss: f64,
    pub alpha_ss_subtracted: f64,
    pub ratio: f64,
    pub ratio_subtracted: f64,
    pub predicted: Option<f64>,
}

impl CalibrationRun {
    /// α_SS = ν/(c₀H₀), raw and with the reference's ν₀ subtracted; ratio = α_SS/(α⟨h⟩/H₀).
    pub fn calibrated(&self, reference_viscosity: f64, c0: f64, h0: f64) -> Calibrated {
        let alpha_ss = self.viscosity / (c0 * h0);
        let alpha_ss_subtracted = (self.viscosity - reference_viscosity) / (c0 * h0);
        let per = self.case.alpha * self.h_over_h;
        let ratio = |a: f64| if per > 0.0 { a / per } else { f64::NAN };
        Calibrated {
            alpha_ss,
            alpha_ss_subtracted,
            ratio: ratio(alpha_ss),
            ratio_subtracted: ratio(alpha_ss_subtracted),
            predicted: self
                .case
                .prediction
                .ratio(self.case.alpha, self.case.beta, self.h_over_h),
        }
    }
}

fn run_case(
    exp: &CalibrationExperiment,
    particles: usize,
    realisation: usize,
    case: &CalibrationCase,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<CalibrationRun> {
    let (_, h0, period) = exp.reference();
    let sound_speed = exp.sound_speed();
    let ring = RingSetup {
        particles,
        ..exp.ring.clone()
    };
    let seed = crate::rng::realisation_seed(exp.experiment.seed, realisation);
    let (x, v, m) = gaussian_ring_3d(&ring, &sound_speed, seed);
    // First guess of h from the midplane density at the ring's peak (the solver does the rest).
    let rho_mid = ring.total_mass
        / ((2.0 * std::f64::consts::PI).powf(1.5) * ring.radius * ring.width)
        / ((2.0 * std::f64::consts::PI).sqrt() * h0);
    let n = &exp.numerics;
    let p = Particles::new(x, v, m.clone(), n.hfact * (m[0] / rho_mid).cbrt())?;
    let dt_sample = period / exp.run.samples_per_orbit as f64;
    let config = sph_core::SimulationConfig {
        neighbours: sph_core::kernel::neighbours_for_eta(n.hfact, 3),
        pressure: true,
        sound_speed,
        alpha: case.alpha,
        beta: case.beta,
        courant: n.courant,
        acceleration_factor: n.acceleration_factor,
        orbit_fraction: n.orbit_fraction,
        dt_max: dt_sample,
        max_levels: n.max_levels,
        stepping: TimeStepping::Block,
        point_mass_forces: n.point_mass_forces,
        courant_signal: n.courant_signal,
        h_tolerance: n.h_tolerance,
        ..Default::default()
    };
    let star = PointMass::star(ring.star_mass).with_accretion_radius(n.accretion_radius);
    let start = std::time::Instant::now();
    let label = run_label(&case.label, particles, realisation);
    let mut sim = Simulation::new(p, vec![star], config, case.switch.build::<3>(case.alpha)?)
        .map_err(|e| anyhow::anyhow!("case `{label}`: {e}"))?;
    let sample = |sim: &Simulation<3>| {
        let p = &sim.particles;
        let (_, variance) = radial_moments(&p.position, &p.mass);
        let mass: f64 = p.mass.iter().sum();
        let h = p
            .mass
            .iter()
            .zip(&p.smoothing_length)
            .map(|(m, h)| m * h)
            .sum::<f64>()
            / mass;
        Sample {
            time: sim.time(),
            radial_variance: variance,
            mean_smoothing_length: h,
            accreted: sim.accreted().iter().map(|a| a.particles).sum(),
        }
    };
    let mut samples = vec![sample(&sim)];
    let total = exp.samples();
    for s in 1..=total {
        runner::stop_point(|| {
            format!(
                "case `{label}` stopped at sample {} of {total}; nothing was written (this kind has no checkpoints: rerun to start again)",
                s - 1
            )
        })?;
        sim.advance_block()
            .map_err(|e| anyhow::anyhow!("case `{label}`: {e}"))?;
        samples.push(sample(&sim));
        bar.set_position(s as u64);
    }
    bar.finish();
    let from = exp.run.fit_from_orbits * period * (1.0 - 1e-9);
    let window: Vec<&Sample> = samples.iter().filter(|s| s.time >= from).collect();
    let t: Vec<f64> = window.iter().map(|s| s.time).collect();
    let s2: Vec<f64> = window.iter().map(|s| s.radial_variance / 6.0).collect();
    let (viscosity, viscosity_error) = slope_with_error(&t, &s2);
    let h_over_h =
        window.iter().map(|s| s.mean_smoothing_length).sum::<f64>() / window.len() as f64 / h0;
    Ok(CalibrationRun {
        particles,
        realisation,
        case: case.clone(),
        samples,
        viscosity,
        viscosity_error,
        h_over_h,
        wall_seconds: start.elapsed().as_secs_f64(),
        particle_updates: sim.stats().particle_updates,
    })
}

/// The third reading: the AV's viscosity per unit α from cases that differ only in α (the
/// same switch and β, at one resolution), dν/dα by least squares, as the ratio
/// (dν/dα)/(c₀ H₀ ⟨h⟩/H₀) with ⟨h⟩ the group's mean. Whatever of ν does not scale with α (the
/// spreading by pressure and particle noise, as far as AV does not damp it) drops out.
#[derive(Debug, Clone)]
pub struct AlphaSlope {
    pub particles: usize,
    pub realisation: usize,
    /// The α = 0 run's ν₀ on the same ring.
    pub reference: f64,
    /// The group's cases, in file order.
    pub labels: Vec<String>,
    pub alphas: Vec<f64>,
    pub beta: f64,
    pub h_over_h: f64,
    pub ratio: f64,
    /// ν at α → 0 of the fitted line, against the α = 0 run's ν₀.
    pub intercept: f64,
    pub predicted: Option<f64>,
}

/// Every group of two or more α that differ only in α, at each resolution.
pub fn alpha_slopes(exp: &CalibrationExperiment, runs: &[CalibrationRun]) -> Vec<AlphaSlope> {
    let (c0, h0, _) = exp.reference();
    let key = |r: &CalibrationRun| {
        (
            r.particles,
            r.realisation,
            format!("{:?}", r.case.switch),
            r.case.beta.to_bits(),
        )
    };
    let mut out: Vec<AlphaSlope> = Vec::new();
    let mut seen = Vec::new();
    for r in runs
        .iter()
        .filter(|r| r.case.prediction != Prediction::None)
    {
        if seen.contains(&key(r)) {
            continue;
        }
        seen.push(key(r));
        let group: Vec<&CalibrationRun> = runs
            .iter()
            .filter(|o| o.case.prediction != Prediction::None && key(o) == key(r))
            .collect();
        let alphas: Vec<f64> = group.iter().map(|g| g.case.alpha).collect();
        if alphas.iter().any(|&a| a != alphas[0]) {
            let nu: Vec<f64> = group.iter().map(|g| g.viscosity).collect();
            let (intercept, slope) = linear_fit(&alphas, &nu);
            let h_over_h = group.iter().map(|g| g.h_over_h).sum::<f64>() / group.len() as f64;
            out.push(AlphaSlope {
                particles: r.particles,
                realisation: r.realisation,
                reference: reference_viscosity(runs, r),
                labels: group.iter().map(|g| g.case.label.clone()).collect(),
                alphas,
                beta: r.case.beta,
                h_over_h,
                ratio: slope / (c0 * h0 * h_over_h),
                intercept,
                predicted: r.case.prediction.ratio(1.0, 0.0, h_over_h),
            });
        }
    }
    out
}

/// A run's name: the case, N and the ring (`#k` from the second on).
fn run_label(case: &str, particles: usize, realisation: usize) -> String {
    if realisation == 0 {
        format!("{case} at N = {particles}")
    } else {
        format!("{case} at N = {particles} #{}", realisation + 1)
    }
}

/// The reference's ν on the same ring.
fn reference_viscosity(runs: &[CalibrationRun], of: &CalibrationRun) -> f64 {
    runs.iter()
        .find(|r| {
            r.particles == of.particles
                && r.realisation == of.realisation
                && r.case.prediction == Prediction::None
        })
        .map_or(f64::NAN, |r| r.viscosity)
}

/// One row per case and resolution.
pub fn summary_frame(
    exp: &CalibrationExperiment,
    runs: &[CalibrationRun],
) -> PolarsResult<DataFrame> {
    let (c0, h0, _) = exp.reference();
    let cal: Vec<Calibrated> = runs
        .iter()
        .map(|r| r.calibrated(reference_viscosity(runs, r), c0, h0))
        .collect();
    let f = |name: &str, g: &dyn Fn(usize) -> f64| {
        Column::new(name.into(), (0..runs.len()).map(g).collect::<Vec<f64>>())
    };
    DataFrame::new_infer_height(vec![
        Column::new(
            "case".into(),
            runs.iter()
                .map(|r| r.case.label.clone())
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "particles".into(),
            runs.iter().map(|r| r.particles as u64).collect::<Vec<_>>(),
        ),
        Column::new(
            "realisation".into(),
            runs.iter()
                .map(|r| r.realisation as u64 + 1)
                .collect::<Vec<_>>(),
        ),
        f("alpha", &|k| runs[k].case.alpha),
        f("beta", &|k| runs[k].case.beta),
        f("nu", &|k| runs[k].viscosity),
        f("nu_formal_error", &|k| runs[k].viscosity_error),
        f("mean_h_over_H", &|k| runs[k].h_over_h),
        f("alpha_ss", &|k| cal[k].alpha_ss),
        f("alpha_ss_minus_reference", &|k| cal[k].alpha_ss_subtracted),
        f("ratio", &|k| cal[k].ratio),
        f("ratio_minus_reference", &|k| cal[k].ratio_subtracted),
        f("predicted_ratio", &|k| cal[k].predicted.unwrap_or(f64::NAN)),
        f("accreted", &|k| {
            runs[k].samples.last().map_or(0, |s| s.accreted) as f64
        }),
        f("wall_seconds", &|k| runs[k].wall_seconds),
        f("particle_updates", &|k| runs[k].particle_updates as f64),
    ])
}

/// s²(t) of every run, long format.
pub fn series_frame(
    exp: &CalibrationExperiment,
    runs: &[CalibrationRun],
) -> PolarsResult<DataFrame> {
    let (_, h0, period) = exp.reference();
    let rows = runs
        .iter()
        .flat_map(|r| r.samples.iter().map(move |s| (r, s)));
    DataFrame::new_infer_height(vec![
        Column::new(
            "case".into(),
            rows.clone()
                .map(|(r, _)| r.case.label.clone())
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "particles".into(),
            rows.clone()
                .map(|(r, _)| r.particles as u64)
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "realisation".into(),
            rows.clone()
                .map(|(r, _)| r.realisation as u64 + 1)
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "orbits".into(),
            rows.clone()
                .map(|(_, s)| s.time / period)
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "radial_variance_au2".into(),
            rows.clone()
                .map(|(_, s)| s.radial_variance)
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "mean_h_over_H".into(),
            rows.clone()
                .map(|(_, s)| s.mean_smoothing_length / h0)
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "accreted".into(),
            rows.map(|(_, s)| s.accreted as u64).collect::<Vec<_>>(),
        ),
    ])
}

/// One row per group of [`alpha_slopes`].
pub fn slopes_frame(slopes: &[AlphaSlope]) -> PolarsResult<DataFrame> {
    let f = |name: &str, g: &dyn Fn(&AlphaSlope) -> f64| {
        Column::new(name.into(), slopes.iter().map(g).collect::<Vec<f64>>())
    };
    DataFrame::new_infer_height(vec![
        Column::new(
            "cases".into(),
            slopes
                .iter()
                .map(|g| g.labels.join("; "))
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "particles".into(),
            slopes
                .iter()
                .map(|g| g.particles as u64)
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "realisation".into(),
            slopes
                .iter()
                .map(|g| g.realisation as u64 + 1)
                .collect::<Vec<_>>(),
        ),
        f("beta", &|g| g.beta),
        f("mean_h_over_H", &|g| g.h_over_h),
        f("ratio_from_slope", &|g| g.ratio),
        f("nu_at_zero_alpha", &|g| g.intercept),
        f("nu_reference", &|g| g.reference),
        f("predicted_ratio", &|g| g.predicted.unwrap_or(f64::NAN)),
    ])
}

/// The markdown summary.
pub fn markdown(exp: &CalibrationExperiment, runs: &[CalibrationRun], scale: Scale) -> String {
    let (c0, h0, period) = exp.reference();
    let sig = |x: f64| crate::report::significant_plain(x, 3);
    let r = &exp.ring;
    let mut s = format!(
        "# {}\n\n{}\n\nScale `{}`. Ring: R₀ = {} au, Gaussian width w = {} au (within ±{}w), {} M_sun about {} M_sun; \
         H/R = {} at R₀ (H₀ = {} au, w/H₀ = {}), c ∝ R^(−{}); hfact {} ({} neighbours); {} orbits at R₀ \
         ({} yr), s² sampled {} times an orbit, fitted from {} orbits on.\n\n\
         ν: the slope of s²(t)/6 over the fit window (± its formal error, from the residuals: the samples are \
         correlated, so it understates the uncertainty). α_SS = ν/(c₀H₀); \"− ref\": with the α = 0 run's ν₀ at the \
         same N subtracted. Ratio: α_SS/(α ⟨h⟩/H₀), ⟨h⟩ the mass-weighted mean h over the fit window.\n\n\
         | N | case | α | β | ⟨h⟩/H₀ | ν (au² per code time) | α_SS | α_SS − ref | ratio | ratio − ref | predicted | source | accreted | wall (s) |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        exp.experiment.name,
        exp.experiment.description,
        crate::merge::scale_name(scale),
        r.radius,
        r.width,
        r.truncation,
        r.total_mass,
        r.star_mass,
        exp.gas.aspect_ratio,
        sig(h0),
        sig(r.width / h0),
        exp.gas.sound_speed_power,
        exp.numerics.hfact,
        sig(sph_core::kernel::neighbours_for_eta(exp.numerics.hfact, 3)),
        exp.run.orbits,
        sig(exp.run.orbits * period / (sph_core::units::YEAR_S / sph_core::units::time_unit_s())),
        exp.run.samples_per_orbit,
        exp.run.fit_from_orbits,
    );
    for run in runs {
        let c = run.calibrated(reference_viscosity(runs, run), c0, h0);
        let reference = run.case.prediction == Prediction::None;
        let blank = |x: f64| if reference { "—".to_owned() } else { sig(x) };
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} ± {} | {} | {} | {} | {} | {} | {} | {} | {:.0} |\n",
            ring_name(run.particles, run.realisation),
            run.case.label,
            run.case.alpha,
            run.case.beta,
            sig(run.h_over_h),
            sig(run.viscosity),
            sig(run.viscosity_error),
            sig(c.alpha_ss),
            blank(c.alpha_ss_subtracted),
            blank(c.ratio),
            blank(c.ratio_subtracted),
            c.predicted.map_or("—".to_owned(), sig),
            run.case.prediction.source(),
            run.samples.last().map_or(0, |s| s.accreted),
            run.wall_seconds,
        ));
    }
    let slopes = alpha_slopes(exp, runs);
    if !slopes.is_empty() {
        s.push_str(
            "\nLinear in α: the slope dν/dα of the cases that differ only in α, as the ratio \
             (dν/dα)/(c₀H₀⟨h⟩/H₀); ν(α → 0) is the fitted line's intercept, beside the α = 0 run's ν₀ \
             (the part of the spreading that AV does not scale).\n\n\
             | N | cases | α | β | ⟨h⟩/H₀ | ratio from dν/dα | predicted (the α term) | ν(α → 0) | ν₀ (α = 0 run) |\n\
             |---|---|---|---|---|---|---|---|---|\n",
        );
        for g in &slopes {
            s.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                ring_name(g.particles, g.realisation),
                g.labels.join("; "),
                g.alphas
                    .iter()
                    .map(|a| a.to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
                g.beta,
                sig(g.h_over_h),
                sig(g.ratio),
                g.predicted.map_or("—".to_owned(), sig),
                sig(g.intercept),
                sig(g.reference),
            ));
        }
    }
    s.push_str(&scatter_markdown(exp, runs, &slopes));
    s
}

/// "N" for the first ring at a resolution, "N #k" for the k-th.
fn ring_name(particles: usize, realisation: usize) -> String {
    if realisation == 0 {
        particles.to_string()
    } else {
        format!("{particles} #{}", realisation + 1)
    }
}

/// Mean and sample standard deviation.
fn mean_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (mean, var.sqrt())
}

/// Where a resolution has several rings: each ratio's mean ± standard deviation over them.
fn scatter_markdown(
    exp: &CalibrationExperiment,
    runs: &[CalibrationRun],
    slopes: &[AlphaSlope],
) -> String {
    let (c0, h0, _) = exp.reference();
    let sig = |x: f64| crate::report::significant_plain(x, 3);
    let mut s = String::new();
    for (k, &n) in exp.run.resolutions.iter().enumerate() {
        let rings = exp.run.realisations_at(k);
        if rings < 2 {
            continue;
        }
        if s.is_empty() {
            s.push_str(
                "\nOver the rings of a resolution: mean ± standard deviation of each ratio \
                 (the standard deviation is the ring-to-ring scatter; the mean's uncertainty is it over √n).\n\n\
                 | N | rings | case | ⟨h⟩/H₀ | ratio | ratio − ref | ratio from dν/dα |\n\
                 |---|---|---|---|---|---|---|\n",
            );
        }
        for case in exp
            .cases
            .iter()
            .filter(|c| c.prediction != Prediction::None)
        {
            let mine: Vec<&CalibrationRun> = runs
                .iter()
                .filter(|r| r.particles == n && r.case.label == case.label)
                .collect();
            let cal: Vec<Calibrated> = mine
                .iter()
                .map(|r| r.calibrated(reference_viscosity(runs, r), c0, h0))
                .collect();
            let (h, _) = mean_sd(&mine.iter().map(|r| r.h_over_h).collect::<Vec<_>>());
            let pm = |x: Vec<f64>| {
                if x.is_empty() {
                    "—".to_owned()
                } else {
                    let (m, sd) = mean_sd(&x);
                    format!("{} ± {}", sig(m), sig(sd))
                }
            };
            let from_slope: Vec<f64> = slopes
                .iter()
                .filter(|g| g.particles == n && g.labels.first() == Some(&case.label))
                .map(|g| g.ratio)
                .collect();
            s.push_str(&format!(
                "| {n} | {} | {} | {} | {} | {} | {} |\n",
                mine.len(),
                case.label,
                sig(h),
                pm(cal.iter().map(|c| c.ratio).collect()),
                pm(cal.iter().map(|c| c.ratio_subtracted).collect()),
                pm(from_slope),
            ));
        }
    }
    s
}

fn series_on<DB: DrawingBackend>(
    area: DrawingArea<DB, Shift>,
    exp: &CalibrationExperiment,
    runs: &[CalibrationRun],
) -> crate::plots::DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let (_, _, period) = exp.reference();
    let panels = area.split_evenly((1, exp.run.resolutions.len().max(1)));
    for (panel, &n) in panels.into_iter().zip(&exp.run.resolutions) {
        let mine: Vec<&CalibrationRun> = runs.iter().filter(|r| r.particles == n).collect();
        let all = mine
            .iter()
            .flat_map(|r| r.samples.iter().map(|s| s.radial_variance));
        let (lo, hi) = all.fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
        let lo = if lo.is_finite() { 0.95 * lo } else { 0.0 };
        let mut chart = ChartBuilder::on(&panel)
            .caption(format!("N = {n}"), ("sans-serif", 20))
            .margin(14)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..exp.run.orbits, lo..(1.02 * hi).max(lo + 1e-9))?;
        chart
            .configure_mesh()
            .x_desc("t (orbits at R₀)")
            .y_desc("s² (au²)")
            .label_style(("sans-serif", 13))
            .draw()?;
        // One colour per case; the first ring's line is thick and labelled, the others thin.
        for r in &mine {
            let k = exp
                .cases
                .iter()
                .position(|c| c.label == r.case.label)
                .unwrap_or(0);
            let color = crate::plots::PALETTE[k % crate::plots::PALETTE.len()];
            let line = LineSeries::new(
                r.samples
                    .iter()
                    .map(|s| (s.time / period, s.radial_variance)),
                color.stroke_width(if r.realisation == 0 { 2 } else { 1 }),
            );
            let drawn = chart.draw_series(line)?;
            if r.realisation == 0 {
                drawn.label(r.case.label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                });
            }
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .position(SeriesLabelPosition::UpperLeft)
            .draw()?;
    }
    Ok(())
}

/// Runs a `viscosity_calibration` file: every case at every resolution, the tables, s²(t)
/// and the run record.
pub fn repro(
    file: &Path,
    root: &Path,
    opts: &RunOptions,
) -> anyhow::Result<(String, Vec<CalibrationRun>)> {
    let text =
        std::fs::read_to_string(file).with_context(|| format!("reading {}", file.display()))?;
    let mut exp = CalibrationExperiment::parse(&text, file)?.at_scale(opts.scale);
    if let Some(seed) = opts.seed {
        exp.experiment.seed = seed;
    }
    runner::select_cases(&mut exp.cases, |c| [&c.label, &c.label], &opts.cases, file)?;
    // The AV's part is measured against the α = 0 run: it runs whichever cases are chosen.
    if !exp.cases.iter().any(|c| c.prediction == Prediction::None) {
        let all = CalibrationExperiment::parse(&text, file)?;
        exp.cases.extend(
            all.cases
                .into_iter()
                .filter(|c| c.prediction == Prediction::None),
        );
    }
    let out = opts.output_dir(root, &exp.experiment.name);
    std::fs::create_dir_all(&out)?;
    let progress = Progress::new(opts.progress);
    let total = std::time::Instant::now();
    let samples = exp.samples() as u64;
    let (runs, threads) = runner::with_threads(opts.threads, || {
        let mut runs = Vec::new();
        for (k, &n) in exp.run.resolutions.iter().enumerate() {
            for ring in 0..exp.run.realisations_at(k) {
                for case in &exp.cases {
                    let bar = progress.bar(&run_label(&case.label, n, ring), samples);
                    match run_case(&exp, n, ring, case, &bar) {
                        Ok(r) => runs.push(r),
                        Err(e) => return (Err(e), rayon::current_num_threads()),
                    }
                }
            }
        }
        (Ok(runs), rayon::current_num_threads())
    })?;
    let runs: Vec<CalibrationRun> = runs?;
    let total = total.elapsed().as_secs_f64();
    let name = &exp.experiment.name;
    crate::report::write_frame(&mut summary_frame(&exp, &runs)?, &out, name)?;
    crate::report::write_frame(&mut series_frame(&exp, &runs)?, &out, "series")?;
    crate::report::write_frame(
        &mut slopes_frame(&alpha_slopes(&exp, &runs))?,
        &out,
        "alpha_slopes",
    )?;
    let md = markdown(&exp, &runs, opts.scale);
    std::fs::write(out.join(format!("{name}.md")), &md)?;
    crate::plots::register_font();
    let size = (560 * exp.run.resolutions.len().max(1) as u32, 480);
    crate::plots::png_and_svg(
        &out.join("spreading"),
        size,
        &|a| series_on(a, &exp, &runs),
        &|a| series_on(a, &exp, &runs),
    )?;
    runner::CaseRecord {
        name,
        seed: exp.experiment.seed,
        threads,
        scale: opts.scale,
        total_wall_seconds: total,
        cases: runs
            .iter()
            .map(|r| runner::CaseCost {
                label: run_label(&r.case.label, r.particles, r.realisation),
                wall_seconds: r.wall_seconds,
                particle_updates: r.particle_updates,
            })
            .collect(),
        experiment_file: &text,
    }
    .write(&out)?;
    Ok((md, runs))
}
