//! The Keplerian ring of Cullen & Dehnen (2010, Sect. 4.3), kind `keplerian_ring`: a cold
//! Gaussian ring on circular orbits about a point mass. Without dissipation every particle
//! keeps its circle (pressure is negligible at c = 0.01 against v_K = 10); AV acting on the
//! shear spreads the ring and, in the standard scheme, breaks it up within a few orbits.
//!
//! Per method we measure, at every sample, the mass fraction outside the initial annulus
//! `[diagnostics] annulus` (accreted mass counts as outside) and the radial velocity
//! dispersion over the local Kepler speed; the ring's break time is the first sample at which
//! that fraction exceeds `break_fraction`. Time is in orbits at the ring's radius
//! (2π sqrt(R₀³/GM); with GM = 1000 and R₀ = 10 au one orbit is exactly one code year).

use crate::config::{ConfigError, Meta, Numerics, RingSetup, Scale, validate_av};
use crate::runner::{self, Progress, RunOptions};
use crate::validate::Checker;
use anyhow::Context;
use diagnostics::dissipation::{DissipationSplit, dissipation_split};
use plotters::coord::Shift;
use plotters::prelude::*;
use polars::prelude::*;
use serde::{Deserialize, Serialize};
use sph_core::eos::SoundSpeed;
use sph_core::gravity::PointMass;
use sph_core::{Particles, Simulation, units};
use std::path::Path;
use switches::SwitchConfig;

/// `[physics]`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeplerianPhysics {
    pub pressure: bool,
    /// Isothermal sound speed in code units (G = 1, au, M_sun: 29.78 km/s).
    pub sound_speed: f64,
    pub beta: f64,
    /// Gas closer to the star than this (au) is accreted.
    pub accretion_radius: f64,
    /// In orbits at the ring's radius.
    pub duration_orbits: f64,
}

/// `[diagnostics]`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeplerianDiagnostics {
    /// The initial annulus [R_in, R_out] (au); it must hold every particle at the start.
    pub annulus: [f64; 2],
    /// The ring has broken when more than this fraction of its mass is outside the annulus.
    pub break_fraction: f64,
    /// Half the side of the particle plots (au).
    pub plot_extent: f64,
}

/// One `[[case]]`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeplerianCase {
    pub label: String,
    pub alpha: f64,
    pub switch: SwitchConfig,
    /// Overrides `physics.beta`.
    #[serde(default)]
    pub beta: Option<f64>,
}

/// `[scale.ci]`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeplerianCi {
    pub particles: Option<usize>,
    pub duration_orbits: Option<f64>,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeplerianScales {
    pub ci: KeplerianCi,
}

/// An experiment of kind `keplerian_ring`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeplerianRingExperiment {
    pub experiment: Meta,
    pub ring: RingSetup,
    pub physics: KeplerianPhysics,
    pub numerics: Numerics,
    pub diagnostics: KeplerianDiagnostics,
    #[serde(rename = "case")]
    pub cases: Vec<KeplerianCase>,
    #[serde(default)]
    pub scale: KeplerianScales,
}

impl KeplerianRingExperiment {
    /// Parses and validates the file's text, at the paper's scale and at the CI scale.
    pub fn parse(text: &str, file: &Path) -> Result<Self, ConfigError> {
        crate::validate::parse_validated(text, file)
    }

    /// The orbital period at the ring's radius, in code years.
    pub fn orbit_years(&self) -> f64 {
        units::code_to_years(
            2.0 * std::f64::consts::PI
                * (self.ring.radius.powi(3) / (units::G * self.ring.star_mass)).sqrt(),
        )
    }

    fn duration_years(&self) -> f64 {
        self.physics.duration_orbits * self.orbit_years()
    }

    fn check(&self, c: &Checker) -> Result<(), ConfigError> {
        c.name(&self.experiment.name)?;
        self.experiment.check_seeds(c, false)?;
        self.ring.validate(c)?;
        let p = &self.physics;
        c.positive_up_to("physics.sound_speed", p.sound_speed, 10.0)?;
        c.within("physics.beta", p.beta, 0.0, 20.0)?;
        let inner = self.ring.radius - self.ring.truncation * self.ring.width;
        c.real(
            "physics.accretion_radius",
            p.accretion_radius,
            p.accretion_radius >= 0.0 && p.accretion_radius < inner,
            "[0, ring.radius − ring.truncation·ring.width)",
        )?;
        c.positive_up_to("physics.duration_orbits", p.duration_orbits, 1e3)?;
        self.numerics.validate(c, self.duration_years())?;
        let d = &self.diagnostics;
        let outer = self.ring.radius + self.ring.truncation * self.ring.width;
        c.interval("diagnostics.annulus", d.annulus)?;
        c.real(
            "diagnostics.annulus",
            d.annulus[0],
            d.annulus[0] <= inner && d.annulus[1] >= outer,
            "an interval holding the initial ring, [R₀ − truncation·w, R₀ + truncation·w]",
        )?;
        c.real(
            "diagnostics.break_fraction",
            d.break_fraction,
            d.break_fraction > 0.0 && d.break_fraction < 1.0,
            "(0, 1)",
        )?;
        c.positive_up_to("diagnostics.plot_extent", d.plot_extent, 1e5)?;
        c.labels(self.cases.iter().map(|k| k.label.as_str()))?;
        for (k, case) in self.cases.iter().enumerate() {
            let beta = case.beta.unwrap_or(p.beta);
            validate_av(
                c,
                &format!("case[{k}].alpha"),
                case.alpha,
                &format!("case[{k}].beta"),
                beta,
            )?;
            c.switch(&format!("case[{k}].switch"), &case.switch)?;
        }
        let ci = &self.scale.ci;
        if let Some(n) = ci.particles {
            c.particles("scale.ci.particles", n)?;
        }
        if let Some(o) = ci.duration_orbits {
            c.positive_up_to("scale.ci.duration_orbits", o, 1e3)?;
        }
        Ok(())
    }

    /// The experiment at a scale.
    pub fn at_scale(&self, scale: Scale) -> Self {
        let mut e = self.clone();
        if scale == Scale::Ci {
            let c = &self.scale.ci;
            e.ring.particles = c.particles.unwrap_or(e.ring.particles);
            e.physics.duration_orbits = c.duration_orbits.unwrap_or(e.physics.duration_orbits);
        }
        e
    }
}

impl crate::validate::Validate for KeplerianRingExperiment {
    fn validate(&self, c: &Checker) -> Result<(), ConfigError> {
        self.check(c)
    }
    fn at_ci_scale(&self) -> Self {
        self.at_scale(Scale::Ci)
    }
}

/// What one case measured.
#[derive(Debug, Clone)]
pub struct KeplerianResult {
    pub label: String,
    pub switch: String,
    pub alpha: f64,
    pub beta: f64,
    /// Sample times in orbits.
    pub times_orbits: Vec<f64>,
    /// Mass fraction outside the annulus (accreted mass included) at each sample.
    pub outside_fraction: Vec<f64>,
    /// Mass-weighted rms radial velocity over the local Kepler speed at each sample.
    pub radial_dispersion: Vec<f64>,
    /// Mean AV multiplier f at each sample.
    pub mean_multiplier: Vec<f64>,
    /// The first sample time (orbits) at which the fraction exceeds `break_fraction`.
    pub break_orbits: Option<f64>,
    /// The AV dissipation of the whole ring by term, summed over the samples after t = 0
    /// (so a time average times their count).
    pub dissipation: DissipationSplit,
    pub particle_updates: u64,
    pub wall_seconds: f64,
    /// The end state (positions for the figure; written as a snapshot).
    pub final_snapshot: crate::snapshot::ParticleSnapshot,
}

/// The measures of one state: fraction outside the annulus (of `initial_mass`), radial
/// dispersion over v_K and the mean multiplier.
pub fn ring_measures(
    sim: &Simulation<2>,
    annulus: [f64; 2],
    initial_mass: f64,
    gm: f64,
) -> (f64, f64, f64) {
    let p = &sim.particles;
    let (mut inside, mut mass, mut dispersion, mut f) = (0.0, 0.0, 0.0, 0.0);
    for i in 0..p.len() {
        let x = p.position[i];
        let r = x.norm();
        let m = p.mass[i];
        if r >= annulus[0] && r <= annulus[1] {
            inside += m;
        }
        let v_r = p.velocity[i].dot(&x) / r;
        dispersion += m * v_r * v_r * r / gm;
        mass += m;
        f += p.av_multiplier[i];
    }
    let n = p.len().max(1) as f64;
    (
        1.0 - inside / initial_mass,
        if mass > 0.0 {
            (dispersion / mass).sqrt()
        } else {
            0.0
        },
        f / n,
    )
}

/// Runs one case.
pub fn run_case(
    exp: &KeplerianRingExperiment,
    case: &KeplerianCase,
    seed: u64,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<KeplerianResult> {
    let ring = &exp.ring;
    let (pos, vel, mass) = crate::ic::gaussian_ring(ring, seed);
    let initial_mass: f64 = mass.iter().sum();
    let h0 = crate::ic::ring_initial_h(ring, exp.numerics.neighbours, mass[0]);
    let beta = case.beta.unwrap_or(exp.physics.beta);
    let sound_speed = SoundSpeed::Uniform {
        sound_speed: exp.physics.sound_speed,
    };
    let cfg =
        exp.numerics
            .engine_config(exp.physics.pressure, sound_speed, case.alpha, beta, false);
    let start = std::time::Instant::now();
    let mut sim = Simulation::new(
        Particles::new(pos, vel, mass, h0)?,
        vec![PointMass::star(ring.star_mass).with_accretion_radius(exp.physics.accretion_radius)],
        cfg,
        case.switch.build::<2>(case.alpha)?,
    )?;
    let gm = units::G * ring.star_mass;
    let orbit = exp.orbit_years();
    let blocks = (exp.duration_years() / exp.numerics.sample_interval_years).round() as usize;
    let annulus = exp.diagnostics.annulus;
    let mut out = KeplerianResult {
        label: case.label.clone(),
        switch: case.switch.label().to_owned(),
        alpha: case.alpha,
        beta,
        times_orbits: Vec::new(),
        outside_fraction: Vec::new(),
        radial_dispersion: Vec::new(),
        mean_multiplier: Vec::new(),
        break_orbits: None,
        dissipation: DissipationSplit::default(),
        particle_updates: 0,
        wall_seconds: 0.0,
        final_snapshot: crate::snapshot::ParticleSnapshot::of(&sim),
    };
    let sample = |sim: &Simulation<2>, out: &mut KeplerianResult| {
        let (outside, dispersion, f) = ring_measures(sim, annulus, initial_mass, gm);
        let t = units::code_to_years(sim.time()) / orbit;
        out.times_orbits.push(t);
        out.outside_fraction.push(outside);
        out.radial_dispersion.push(dispersion);
        out.mean_multiplier.push(f);
        if out.break_orbits.is_none() && outside > exp.diagnostics.break_fraction {
            out.break_orbits = Some(t);
        }
    };
    sample(&sim, &mut out);
    for b in 1..=blocks {
        runner::stop_point(|| {
            format!(
                "case `{}` stopped at {:.2} orbits; nothing was written (this kind has no checkpoints: rerun to start again)",
                case.label,
                (b - 1) as f64 * exp.numerics.sample_interval_years / orbit
            )
        })?;
        sim.advance_block()
            .map_err(|e| anyhow::anyhow!("case `{}`: {e}", case.label))?;
        sample(&sim, &mut out);
        let heating = sim.viscous_heating();
        out.dissipation =
            out.dissipation
                .plus(&dissipation_split(&sim.particles.mass, &heating, |_| true));
        bar.set_position(b as u64);
    }
    bar.finish();
    out.wall_seconds = start.elapsed().as_secs_f64();
    out.particle_updates = sim.stats().particle_updates;
    out.final_snapshot = crate::snapshot::ParticleSnapshot::of(&sim);
    Ok(out)
}

/// One row per case.
pub fn summary_frame(results: &[KeplerianResult]) -> PolarsResult<DataFrame> {
    let col = |name: &str, f: &dyn Fn(&KeplerianResult) -> f64| {
        Column::new(name.into(), results.iter().map(f).collect::<Vec<f64>>())
    };
    DataFrame::new_infer_height(vec![
        Column::new(
            "case".into(),
            results.iter().map(|r| r.label.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "switch".into(),
            results.iter().map(|r| r.switch.clone()).collect::<Vec<_>>(),
        ),
        col("alpha", &|r| r.alpha),
        col("beta", &|r| r.beta),
        col("outside_fraction_end", &|r| {
            r.outside_fraction.last().copied().unwrap_or(0.0)
        }),
        col("break_orbits", &|r| r.break_orbits.unwrap_or(f64::NAN)),
        col("radial_dispersion_end", &|r| {
            r.radial_dispersion.last().copied().unwrap_or(0.0)
        }),
        col("mean_multiplier", &|r| mean(&r.mean_multiplier)),
        col("dissipation_linear", &|r| r.dissipation.linear),
        col("dissipation_quadratic", &|r| r.dissipation.quadratic),
        col("dissipation_quadratic_unswitched", &|r| {
            r.dissipation.quadratic_unswitched
        }),
        col("particle_updates", &|r| r.particle_updates as f64),
        col("wall_seconds", &|r| r.wall_seconds),
        col("updates_per_second", &|r| {
            r.particle_updates as f64 / r.wall_seconds.max(1e-9)
        }),
    ])
}

fn mean(x: &[f64]) -> f64 {
    if x.is_empty() {
        0.0
    } else {
        x.iter().sum::<f64>() / x.len() as f64
    }
}

/// Every sample of every case (long format).
pub fn time_series_frame(results: &[KeplerianResult]) -> PolarsResult<DataFrame> {
    let mut case = Vec::new();
    let (mut t, mut outside, mut disp, mut f) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for r in results {
        for k in 0..r.times_orbits.len() {
            case.push(r.label.clone());
            t.push(r.times_orbits[k]);
            outside.push(r.outside_fraction[k]);
            disp.push(r.radial_dispersion[k]);
            f.push(r.mean_multiplier[k]);
        }
    }
    DataFrame::new_infer_height(vec![
        Column::new("case".into(), case),
        Column::new("time_orbits".into(), t),
        Column::new("outside_fraction".into(), outside),
        Column::new("radial_dispersion".into(), disp),
        Column::new("mean_multiplier".into(), f),
    ])
}

/// The markdown table.
pub fn markdown(
    exp: &KeplerianRingExperiment,
    results: &[KeplerianResult],
    scale: Scale,
) -> String {
    let d = &exp.diagnostics;
    let mut s = format!(
        "# {}\n\n{} {} particles, {} orbits at R₀ = {} au (GM = {}), c = {} (code units), scale: {}.\n\n\
         Outside: mass fraction outside the initial annulus {}-{} au (accreted mass included) at the end. \
         Break: the first time that fraction exceeds {} (— if never). σ_R/v_K: mass-weighted rms radial \
         velocity over the local Kepler speed at the end (a cold ring on circles has 0). f̄: mean AV \
         multiplier over the run. β μ²: the quadratic term's share of the AV dissipation over the run \
         (summed over the samples); unswitched/run: the dissipation with β μ² at full strength on \
         the same pairs over the run's (1 where the switch leaves β alone: no switch, `α only`).\n\n\
         | case | α | β | outside (%) | break (orbits) | σ_R/v_K | f̄ | β μ² (%) | unswitched/run | updates/s |\n|---|---|---|---|---|---|---|---|---|---|\n",
        exp.experiment.description,
        "Cullen & Dehnen (2010, Sect. 4.3) Keplerian ring:",
        exp.ring.particles,
        exp.physics.duration_orbits,
        exp.ring.radius,
        units::G * exp.ring.star_mass,
        exp.physics.sound_speed,
        scale.name(),
        d.annulus[0],
        d.annulus[1],
        d.break_fraction,
    );
    for r in results {
        let end = |v: &[f64]| v.last().copied().unwrap_or(0.0);
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            r.label,
            r.alpha,
            r.beta,
            crate::report::significant_plain(100.0 * end(&r.outside_fraction), 3),
            r.break_orbits.map_or("—".to_owned(), |t| format!("{t:.2}")),
            crate::report::significant_plain(end(&r.radial_dispersion), 2),
            crate::report::significant_plain(mean(&r.mean_multiplier), 2),
            share_cell(100.0 * r.dissipation.quadratic_share()),
            share_cell(r.dissipation.unswitched_over_switched()),
            crate::report::significant_plain(
                r.particle_updates as f64 / r.wall_seconds.max(1e-9),
                2
            ),
        ));
    }
    s
}

/// A ratio to two significant digits, "—" where there is no dissipation to share.
fn share_cell(v: f64) -> String {
    if v.is_finite() {
        crate::report::significant_plain(v, 2)
    } else {
        "—".to_owned()
    }
}

/// Particles at the end, one panel per case (at most `MAX_POINTS` drawn per panel, every
/// k-th particle in id order, so the SVG stays small).
fn particles_on<DB: DrawingBackend>(
    area: DrawingArea<DB, Shift>,
    results: &[KeplerianResult],
    extent: f64,
) -> crate::plots::DrawResult
where
    DB::ErrorType: 'static,
{
    const MAX_POINTS: usize = 4000;
    area.fill(&WHITE)?;
    let cols = 4usize.min(results.len().max(1));
    let rows = results.len().div_ceil(cols).max(1);
    let panels = area.split_evenly((rows, cols));
    for (panel, r) in panels.iter().zip(results) {
        let mut chart = ChartBuilder::on(panel)
            .caption(&r.label, ("sans-serif", 16))
            .margin(6)
            .x_label_area_size(22)
            .y_label_area_size(32)
            .build_cartesian_2d(-extent..extent, -extent..extent)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(5)
            .y_labels(5)
            .label_style(("sans-serif", 11))
            .draw()?;
        let snap = &r.final_snapshot;
        let n = snap.id.len();
        let stride = n.div_ceil(MAX_POINTS).max(1);
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by_key(|&i| snap.id[i]);
        chart.draw_series(order.into_iter().step_by(stride).map(|i| {
            Circle::new(
                (snap.position[0][i], snap.position[1][i]),
                1,
                BLACK.filled(),
            )
        }))?;
    }
    area.present()?;
    Ok(())
}

/// Outside fraction against time, every case.
fn outside_on<DB: DrawingBackend>(
    area: DrawingArea<DB, Shift>,
    results: &[KeplerianResult],
    break_fraction: f64,
) -> crate::plots::DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let t_max = results
        .iter()
        .filter_map(|r| r.times_orbits.last().copied())
        .fold(0.0, f64::max)
        .max(1e-9);
    let y_max = results
        .iter()
        .flat_map(|r| r.outside_fraction.iter().copied())
        .fold(2.0 * break_fraction, f64::max)
        * 100.0
        * 1.05;
    let mut chart = ChartBuilder::on(&area)
        .caption(
            "Keplerian ring: mass outside the initial annulus",
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..t_max, 0.0..y_max)?;
    chart
        .configure_mesh()
        .x_desc("time (orbits at R₀)")
        .y_desc("outside (%)")
        .draw()?;
    for (k, r) in results.iter().enumerate() {
        let c = Palette99::pick(k).to_rgba();
        chart
            .draw_series(LineSeries::new(
                r.times_orbits
                    .iter()
                    .zip(&r.outside_fraction)
                    .map(|(&t, &f)| (t, 100.0 * f)),
                c.stroke_width(2),
            ))?
            .label(&r.label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![
                (0.0, 100.0 * break_fraction),
                (t_max, 100.0 * break_fraction),
            ],
            BLACK.stroke_width(1),
        )))?
        .label("break threshold")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(1)));
    crate::plots::legend(&mut chart, SeriesLabelPosition::UpperLeft, 13)?;
    area.present()?;
    Ok(())
}

/// Runs a `keplerian_ring` file: keplerian_ring.{csv,parquet,md}, timeseries.{csv,parquet},
/// particles.{png,svg}, outside.{png,svg}, one snapshot per case and run.toml.
pub fn repro(
    file: &Path,
    root: &Path,
    opts: &RunOptions,
) -> anyhow::Result<(String, Vec<KeplerianResult>)> {
    let text =
        std::fs::read_to_string(file).with_context(|| format!("reading {}", file.display()))?;
    let mut exp = KeplerianRingExperiment::parse(&text, file)?.at_scale(opts.scale);
    runner::select_cases(&mut exp.cases, |c| [&c.label, &c.label], &opts.cases, file)?;
    let seed = opts.seed.unwrap_or(exp.experiment.seed);
    let out = opts.output_dir(root, &exp.experiment.name);
    std::fs::create_dir_all(&out)?;
    let progress = Progress::new(opts.progress);
    let blocks = (exp.duration_years() / exp.numerics.sample_interval_years).round() as u64;
    let start = std::time::Instant::now();
    let (results, threads) = runner::with_threads(opts.threads, || {
        let results: anyhow::Result<Vec<_>> = exp
            .cases
            .iter()
            .map(|c| run_case(&exp, c, seed, &progress.bar(&c.label, blocks)))
            .collect();
        (results, rayon::current_num_threads())
    })?;
    let results = results?;
    let total = start.elapsed().as_secs_f64();
    for r in &results {
        r.final_snapshot.write(
            &out.join("snapshots")
                .join(format!("{}.parquet", crate::validate::file_label(&r.label))),
        )?;
    }
    crate::report::write_frame(&mut summary_frame(&results)?, &out, &exp.experiment.name)?;
    crate::report::write_frame(&mut time_series_frame(&results)?, &out, "timeseries")?;
    let md = markdown(&exp, &results, opts.scale);
    let md = crate::report::dash_undefined(&md);
    std::fs::write(out.join(format!("{}.md", exp.experiment.name)), &md)?;
    crate::plots::register_font();
    let extent = exp.diagnostics.plot_extent;
    let rows = results.len().div_ceil(4).max(1) as u32;
    crate::plots::png_and_svg(
        &out.join("particles"),
        (1200, 300 * rows),
        &|a| particles_on(a, &results, extent),
        &|a| particles_on(a, &results, extent),
    )?;
    let bf = exp.diagnostics.break_fraction;
    crate::plots::png_and_svg(
        &out.join("outside"),
        (1000, 600),
        &|a| outside_on(a, &results, bf),
        &|a| outside_on(a, &results, bf),
    )?;
    runner::CaseRecord {
        name: &exp.experiment.name,
        seed,
        threads,
        scale: opts.scale,
        total_wall_seconds: total,
        cases: results
            .iter()
            .map(|r| runner::CaseCost {
                label: r.label.clone(),
                wall_seconds: r.wall_seconds,
                particle_updates: r.particle_updates,
            })
            .collect(),
        experiment_file: &text,
    }
    .write(&out)?;
    Ok((md, results))
}
