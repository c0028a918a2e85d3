//! The periodicity of the Balsara factor (Sect. 4, Fig. 2), kind `b_periodicity`.
//!
//! A Keplerian power-law disc evolves with pressure and AV controlled by B (zero where
//! ∇·v > 0, as the paper's Fig. 2). Each tracked particle's AV multiplier is recorded at the
//! end of every one of its own time steps (block steps make the series unevenly sampled), and
//! its dominant period is found with a Lomb-Scargle periodogram. The paper predicts a period
//! of about a third of the orbital period, whatever the number of particles; we measure the
//! ratio P_B/P_orb for every tracked particle at two particle numbers.

use crate::config::{ConfigError, DiscSetup, Meta, Numerics, Scale, validate_av, validate_gas};
use crate::runner::{self, Progress, RunOptions};
use crate::validate::Checker;
use anyhow::Context;
use diagnostics::periodogram::dominant_period;
use plotters::coord::Shift;
use plotters::prelude::*;
use polars::prelude::*;
use serde::{Deserialize, Serialize};
use sph_core::gravity::PointMass;
use sph_core::{Particles, Simulation, SimulationConfig, units};
use std::path::Path;
use switches::SwitchConfig;

/// `[physics]` of the disc run.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscPhysics {
    pub pressure: bool,
    pub temperature: f64,
    pub mean_molecular_weight: f64,
    pub alpha: f64,
    pub beta: f64,
    pub switch: SwitchConfig,
    pub duration_years: f64,
}

/// `[tracking]`: which particles are followed and how their series are analysed.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tracking {
    /// The particles nearest these initial radii are drawn in the figure (paper: 1.4, 3, 10).
    pub figure_radii: Vec<f64>,
    /// Years shown in the figure (paper: 2), starting at `discard_years`.
    pub figure_years: f64,
    /// How many more particles, evenly spaced in initial radius, are analysed.
    pub sample: usize,
    /// The start of every series left out of the periodogram (settling transient).
    pub discard_years: f64,
    /// Highest frequency searched, in units of the particle's orbital frequency.
    pub max_frequency_per_orbit: f64,
    /// Frequency grid spacing 1/(oversample · T).
    pub oversample: f64,
    /// The second particle number (the claim is that the period does not depend on it).
    pub compare_particles: usize,
    /// Radial bin edges (au) of the period table.
    pub bins: Vec<f64>,
}

/// `[scale.ci]`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PeriodicityCi {
    pub particles: Option<usize>,
    pub compare_particles: Option<usize>,
    pub duration_years: Option<f64>,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PeriodicityScales {
    pub ci: PeriodicityCi,
}

/// An experiment of kind `b_periodicity`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PeriodicityExperiment {
    pub experiment: Meta,
    pub disc: DiscSetup,
    pub physics: DiscPhysics,
    pub numerics: Numerics,
    pub tracking: Tracking,
    #[serde(default)]
    pub scale: PeriodicityScales,
}

impl PeriodicityExperiment {
    /// Parses and validates the file's text, at the paper's scale and at the CI scale.
    pub fn parse(text: &str, file: &Path) -> Result<Self, ConfigError> {
        crate::validate::parse_validated(text, file)
    }

    /// Checks every value against its allowed range.
    fn check(&self, c: &Checker) -> Result<(), ConfigError> {
        c.name(&self.experiment.name)?;
        self.experiment.check_seeds(c, false)?;
        self.disc.validate(c)?;
        let p = &self.physics;
        validate_gas(c, "physics", p.temperature, p.mean_molecular_weight)?;
        validate_av(c, "physics.alpha", p.alpha, "physics.beta", p.beta)?;
        c.switch("physics.switch", &p.switch)?;
        c.duration("physics.duration_years", p.duration_years)?;
        self.numerics.validate(c, p.duration_years)?;
        let t = &self.tracking;
        let (r_in, r_out) = (self.disc.inner_radius, self.disc.outer_radius);
        c.each(
            "tracking.figure_radii",
            &t.figure_radii,
            |r| r >= r_in && r <= r_out,
            "each in [disc.inner_radius, disc.outer_radius]",
        )?;
        c.count(
            "tracking.figure_radii (length)",
            t.figure_radii.len(),
            1,
            12,
        )?;
        c.real(
            "tracking.figure_years",
            t.figure_years,
            t.figure_years > 0.0,
            "(0, duration_years − discard_years)",
        )?;
        c.real(
            "tracking.discard_years",
            t.discard_years,
            t.discard_years >= 0.0 && t.discard_years + t.figure_years < p.duration_years,
            "[0, duration_years − figure_years)",
        )?;
        c.count("tracking.sample", t.sample, 1, 10_000)?;
        c.positive_up_to(
            "tracking.max_frequency_per_orbit",
            t.max_frequency_per_orbit,
            1e3,
        )?;
        c.within("tracking.oversample", t.oversample, 1.0, 100.0)?;
        // The periodogram's grid: f_max T · oversample frequencies, largest for the innermost
        // orbit (P = R^1.5 / sqrt(M) yr).
        let inner_period = r_in.powf(1.5) / self.disc.star_mass.sqrt();
        let grid = t.max_frequency_per_orbit * t.oversample * p.duration_years / inner_period;
        c.real(
            "tracking.max_frequency_per_orbit",
            t.max_frequency_per_orbit,
            grid <= 1e8,
            &format!(
                "a periodogram grid (max_frequency_per_orbit · oversample · duration / inner orbital period) of at most 1e8 frequencies; this one has {grid:.3e}"
            ),
        )?;
        c.particles("tracking.compare_particles", t.compare_particles)?;
        c.increasing("tracking.bins", &t.bins, 2)?;
        c.count("tracking.bins (length)", t.bins.len(), 2, 1000)?;
        let ci = &self.scale.ci;
        if let Some(n) = ci.particles {
            c.particles("scale.ci.particles", n)?;
        }
        if let Some(n) = ci.compare_particles {
            c.particles("scale.ci.compare_particles", n)?;
        }
        if let Some(y) = ci.duration_years {
            c.duration("scale.ci.duration_years", y)?;
        }
        Ok(())
    }

    /// The experiment at a scale.
    pub fn at_scale(&self, scale: Scale) -> Self {
        let mut e = self.clone();
        if scale == Scale::Ci {
            let c = &self.scale.ci;
            e.disc.particles = c.particles.unwrap_or(e.disc.particles);
            e.tracking.compare_particles =
                c.compare_particles.unwrap_or(e.tracking.compare_particles);
            e.physics.duration_years = c.duration_years.unwrap_or(e.physics.duration_years);
        }
        e
    }
}

impl crate::validate::Validate for PeriodicityExperiment {
    fn validate(&self, c: &Checker) -> Result<(), ConfigError> {
        self.check(c)
    }
    fn at_ci_scale(&self) -> Self {
        self.at_scale(Scale::Ci)
    }
}

/// One tracked particle's series and its analysis.
#[derive(Debug, Clone)]
pub struct TrackedParticle {
    pub id: u32,
    /// Shown in the figure (nearest one of `figure_radii`).
    pub in_figure: bool,
    pub times_years: Vec<f64>,
    pub multiplier: Vec<f64>,
    /// Mean distance from the star over the series (au).
    pub mean_radius: f64,
    /// 2π sqrt(R³/GM), in years.
    pub orbital_period_years: f64,
    /// Dominant period of the multiplier (years), if the series has one.
    pub period_years: Option<f64>,
    pub power: f64,
}

/// One run (one particle number).
#[derive(Debug, Clone)]
pub struct PeriodicityRun {
    pub particles: usize,
    pub tracked: Vec<TrackedParticle>,
    pub wall_seconds: f64,
    pub particle_updates: u64,
    pub accreted: usize,
    /// Every particle at the end (written as `snapshots/N<particles>.parquet`).
    pub final_snapshot: crate::snapshot::ParticleSnapshot,
}

fn engine_config(exp: &PeriodicityExperiment) -> SimulationConfig {
    let p = &exp.physics;
    exp.numerics.engine_config(
        p.pressure,
        sph_core::eos::SoundSpeed::isothermal(p.temperature, p.mean_molecular_weight),
        p.alpha,
        p.beta,
        false,
    )
}

/// The ids to track: nearest each figure radius, then `sample` evenly spaced in radius.
fn choose_tracked(position: &[sph_core::Vector<2>], t: &Tracking) -> Vec<(u32, bool)> {
    let mut by_radius: Vec<(f64, u32)> = position
        .iter()
        .enumerate()
        .map(|(i, x)| (x.norm(), i as u32))
        .collect();
    by_radius.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut out: Vec<(u32, bool)> = t
        .figure_radii
        .iter()
        .map(|&r| {
            let k = by_radius
                .partition_point(|p| p.0 < r)
                .min(by_radius.len() - 1);
            (by_radius[k].1, true)
        })
        .collect();
    let n = by_radius.len();
    for s in 0..t.sample {
        let k = ((s as f64 + 0.5) / t.sample as f64 * n as f64) as usize;
        let id = by_radius[k.min(n - 1)].1;
        if !out.iter().any(|o| o.0 == id) {
            out.push((id, false));
        }
    }
    out
}

/// Runs the disc with `particles` particles and analyses every tracked series.
pub fn run_one(
    exp: &PeriodicityExperiment,
    particles: usize,
    seed: u64,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<PeriodicityRun> {
    let disc = DiscSetup {
        particles,
        ..exp.disc.clone()
    };
    let (pos, vel, mass) = crate::ic::power_law_disc(&disc, seed);
    let tracked_ids = choose_tracked(&pos, &exp.tracking);
    let h0 = crate::ic::disc_initial_h(&disc, exp.numerics.neighbours);
    let start = std::time::Instant::now();
    let mut sim = Simulation::new(
        Particles::new(pos, vel, mass, h0)?,
        vec![PointMass::star(disc.star_mass).with_accretion_radius(disc.accretion_radius)],
        engine_config(exp),
        exp.physics.switch.build::<2>(exp.physics.alpha)?,
    )?;
    let n_tracked = tracked_ids.len();
    let mut series: Vec<(Vec<f64>, Vec<f64>, f64)> = vec![(Vec::new(), Vec::new(), 0.0); n_tracked];
    // Tracked particles are found by their stable id: accretion, at the end of any
    // particle's step, renumbers the arrays in the middle of a block.
    let slot_of_id: std::collections::HashMap<u32, usize> = tracked_ids
        .iter()
        .enumerate()
        .map(|(k, t)| (t.0, k))
        .collect();
    let blocks = (exp.physics.duration_years / exp.numerics.sample_interval_years).round() as usize;
    let discard = exp.tracking.discard_years;
    for b in 1..=blocks {
        let mut record = |s: &Simulation<2>, active: &[u32]| {
            let t = units::code_to_years(s.time());
            for &i in active {
                if let Some(&k) = slot_of_id.get(&s.particles.id[i as usize]) {
                    let (ts, fs, r) = &mut series[k];
                    ts.push(t);
                    fs.push(s.particles.av_multiplier[i as usize]);
                    if t >= discard {
                        *r += s.particles.position[i as usize].norm();
                    }
                }
            }
        };
        runner::stop_point(|| {
            format!(
                "the disc with {particles} particles stopped at t = {} yr; nothing was written (this kind has no checkpoints: rerun to start again)",
                (b - 1) as f64 * exp.numerics.sample_interval_years
            )
        })?;
        sim.advance_block_observed(&mut record)
            .map_err(|e| anyhow::anyhow!("disc with {particles} particles: {e}"))?;
        bar.set_position((b as f64 * exp.numerics.sample_interval_years) as u64);
    }
    bar.finish();
    let wall_seconds = start.elapsed().as_secs_f64();
    let gm = units::G * disc.star_mass;
    let tracked = tracked_ids
        .iter()
        .zip(series)
        .map(|(&(id, in_figure), (ts, fs, rsum))| {
            let first = ts.partition_point(|&t| t < discard);
            let (t_use, f_use) = (&ts[first..], &fs[first..]);
            let mean_radius = if t_use.is_empty() {
                0.0
            } else {
                rsum / t_use.len() as f64
            };
            let orbital_period_years = units::code_to_years(
                2.0 * std::f64::consts::PI * (mean_radius.powi(3) / gm).sqrt(),
            );
            let span = t_use.last().copied().unwrap_or(0.0) - t_use.first().copied().unwrap_or(0.0);
            // The search runs from 1.5 cycles in the span up to `max_frequency_per_orbit`
            // cycles per orbit; a series too short to hold 1.5 cycles of the predicted
            // P_orb/3 cannot test the prediction and gets no period.
            let testable =
                span > 0.0 && mean_radius > 0.0 && orbital_period_years / 3.0 <= span / 1.5;
            let found = testable
                .then(|| {
                    dominant_period(
                        t_use,
                        f_use,
                        1.5 / span,
                        exp.tracking.max_frequency_per_orbit / orbital_period_years,
                        exp.tracking.oversample,
                    )
                })
                .flatten();
            TrackedParticle {
                id,
                in_figure,
                times_years: ts,
                multiplier: fs,
                mean_radius,
                orbital_period_years,
                period_years: found.map(|f| f.0),
                power: found.map_or(0.0, |f| f.1),
            }
        })
        .collect();
    Ok(PeriodicityRun {
        particles,
        tracked,
        wall_seconds,
        particle_updates: sim.stats().particle_updates,
        accreted: sim.accreted()[0].particles,
        final_snapshot: crate::snapshot::ParticleSnapshot::of(&sim),
    })
}

fn median_and_quartiles(mut v: Vec<f64>) -> Option<(f64, f64, f64)> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let q = |f: f64| v[((v.len() - 1) as f64 * f).round() as usize];
    Some((q(0.5), q(0.25), q(0.75)))
}

/// The period table: per radial bin and particle number, how many tracked particles, the
/// median ratio P_B/P_orb and its quartiles.
pub fn periods_markdown(
    exp: &PeriodicityExperiment,
    runs: &[PeriodicityRun],
    scale: Scale,
) -> String {
    let mut s = format!(
        "# Figure 2: period of the Balsara factor against the orbital period (scale `{}`, {} yr, first {} yr left out)\n\n",
        match scale {
            Scale::Ci => "ci",
            Scale::Paper => "paper",
        },
        exp.physics.duration_years,
        exp.tracking.discard_years
    );
    s.push_str("The paper (Sect. 4) predicts P_B/P_orb ≈ 1/3 (B varies at about three times the orbital frequency), independent of the particle number. ");
    s.push_str("Periods are searched from 1/10 of an orbit up to two thirds of the analysed span; particles whose span cannot hold 1.5 cycles of P_orb/3 are not counted (n is the number with a period).\n\n");
    s.push_str("| R bin (au) |");
    for r in runs {
        s.push_str(&format!(
            " N = {}: n | median P_B/P_orb | quartiles |",
            r.particles
        ));
    }
    s.push_str("\n|---|");
    for _ in runs {
        s.push_str("---|---|---|");
    }
    s.push('\n');
    let edges = &exp.tracking.bins;
    for w in edges.windows(2) {
        s.push_str(&format!("| {}–{} |", w[0], w[1]));
        for r in runs {
            let ratios: Vec<f64> = r
                .tracked
                .iter()
                .filter(|t| t.mean_radius >= w[0] && t.mean_radius < w[1])
                .filter_map(|t| t.period_years.map(|p| p / t.orbital_period_years))
                .collect();
            let n = ratios.len();
            match median_and_quartiles(ratios) {
                Some((m, lo, hi)) => s.push_str(&format!(" {n} | {m:.3} | {lo:.3}–{hi:.3} |")),
                None => s.push_str(" 0 | — | — |"),
            }
        }
        s.push('\n');
    }
    s.push_str("\n| run | particles | tracked | with a period | median P_B/P_orb (all) | accreted | particle updates | wall (s) |\n|---|---|---|---|---|---|---|---|\n");
    for r in runs {
        let ratios: Vec<f64> = r
            .tracked
            .iter()
            .filter_map(|t| t.period_years.map(|p| p / t.orbital_period_years))
            .collect();
        let with = ratios.len();
        let med = median_and_quartiles(ratios).map_or("—".into(), |m| format!("{:.3}", m.0));
        s.push_str(&format!(
            "| N = {} | {} | {} | {} | {} | {} | {} | {:.0} |\n",
            r.particles,
            r.particles,
            r.tracked.len(),
            with,
            med,
            r.accreted,
            r.particle_updates,
            r.wall_seconds
        ));
    }
    s
}

/// Every tracked particle of every run, one row each.
pub fn periods_frame(runs: &[PeriodicityRun]) -> PolarsResult<DataFrame> {
    let rows: Vec<(usize, &TrackedParticle)> = runs
        .iter()
        .flat_map(|r| r.tracked.iter().map(move |t| (r.particles, t)))
        .collect();
    DataFrame::new_infer_height(vec![
        Column::new(
            "particles".into(),
            rows.iter().map(|r| r.0 as u64).collect::<Vec<_>>(),
        ),
        Column::new("id".into(), rows.iter().map(|r| r.1.id).collect::<Vec<_>>()),
        Column::new(
            "in_figure".into(),
            rows.iter().map(|r| r.1.in_figure).collect::<Vec<_>>(),
        ),
        Column::new(
            "mean_radius_au".into(),
            rows.iter().map(|r| r.1.mean_radius).collect::<Vec<_>>(),
        ),
        Column::new(
            "orbital_period_yr".into(),
            rows.iter()
                .map(|r| r.1.orbital_period_years)
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "b_period_yr".into(),
            rows.iter().map(|r| r.1.period_years).collect::<Vec<_>>(),
        ),
        Column::new(
            "ratio".into(),
            rows.iter()
                .map(|r| r.1.period_years.map(|p| p / r.1.orbital_period_years))
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "power".into(),
            rows.iter().map(|r| r.1.power).collect::<Vec<_>>(),
        ),
        Column::new(
            "samples".into(),
            rows.iter()
                .map(|r| r.1.times_years.len() as u64)
                .collect::<Vec<_>>(),
        ),
    ])
}

type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// Fig. 2: B against time for the figure's particles, solid, dashed, dotted.
fn fig2_on<DB: DrawingBackend>(
    area: DrawingArea<DB, Shift>,
    run: &PeriodicityRun,
    t0: f64,
    years: f64,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&area)
        .caption(
            format!("Balsara factor (0 where ∇·v > 0), N = {}", run.particles),
            ("sans-serif", 22),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(t0..t0 + years, 0.0..1.0)?;
    chart
        .configure_mesh()
        .x_desc("time (yr)")
        .y_desc("B")
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()?;
    for (k, t) in run.tracked.iter().filter(|t| t.in_figure).enumerate() {
        let pts: Vec<(f64, f64)> = t
            .times_years
            .iter()
            .zip(&t.multiplier)
            .filter(|(x, _)| **x >= t0 && **x <= t0 + years)
            .map(|(&x, &y)| (x, y))
            .collect();
        let label = format!(
            "R = {:.1} au (P_orb = {:.2} yr)",
            t.mean_radius, t.orbital_period_years
        );
        let style = BLACK.stroke_width(2);
        let drawn = match k {
            0 => chart.draw_series(LineSeries::new(pts, style))?,
            1 => chart.draw_series(DashedLineSeries::new(pts, 10, 6, style))?,
            _ => chart.draw_series(DashedLineSeries::new(pts, 2, 5, style))?,
        };
        drawn.label(label).legend(move |(x, y)| {
            let end = [x + 24, x + 12, x + 4][k.min(2)];
            PathElement::new(vec![(x, y), (end, y)], BLACK.stroke_width(2))
        });
    }
    crate::plots::legend(&mut chart, SeriesLabelPosition::UpperRight, 14)?;
    area.present()?;
    Ok(())
}

/// P_B/P_orb against radius for every tracked particle of every run, with the paper's 1/3.
fn ratio_on<DB: DrawingBackend>(
    area: DrawingArea<DB, Shift>,
    runs: &[PeriodicityRun],
    r_max: f64,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let y_max = runs
        .iter()
        .flat_map(|r| r.tracked.iter())
        .filter_map(|t| t.period_years.map(|p| p / t.orbital_period_years))
        .fold(0.5_f64, f64::max)
        .min(3.0);
    let mut chart = ChartBuilder::on(&area)
        .caption(
            "Dominant period of B over the orbital period",
            ("sans-serif", 22),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..r_max, 0.0..y_max * 1.05)?;
    chart
        .configure_mesh()
        .x_desc("mean radius (au)")
        .y_desc("P_B / P_orb")
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()?;
    let colours = [RGBColor(31, 119, 180), RGBColor(214, 39, 40)];
    for (k, r) in runs.iter().enumerate() {
        let c = colours[k % 2];
        let pts: Vec<(f64, f64)> = r
            .tracked
            .iter()
            .filter_map(|t| {
                t.period_years
                    .map(|p| (t.mean_radius, p / t.orbital_period_years))
            })
            .collect();
        chart
            .draw_series(pts.into_iter().map(move |p| Circle::new(p, 3, c.filled())))?
            .label(format!("N = {}", r.particles))
            .legend(move |(x, y)| Circle::new((x, y), 4, c.filled()));
    }
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(0.0, 1.0 / 3.0), (r_max, 1.0 / 3.0)],
            BLACK.stroke_width(2),
        )))?
        .label("paper: 1/3")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    crate::plots::legend(&mut chart, SeriesLabelPosition::UpperRight, 14)?;
    area.present()?;
    Ok(())
}

/// Runs a `b_periodicity` file at both particle numbers; writes fig2, period_ratio,
/// periods.{csv,parquet,md} and run.toml.
pub fn repro(
    file: &Path,
    root: &Path,
    opts: &RunOptions,
) -> anyhow::Result<(String, Vec<PeriodicityRun>)> {
    let text =
        std::fs::read_to_string(file).with_context(|| format!("reading {}", file.display()))?;
    let exp = PeriodicityExperiment::parse(&text, file)?.at_scale(opts.scale);
    let seed = opts.seed.unwrap_or(exp.experiment.seed);
    let out = opts.output_dir(root, &exp.experiment.name);
    std::fs::create_dir_all(&out)?;
    let progress = Progress::new(opts.progress);
    let start = std::time::Instant::now();
    let years = exp.physics.duration_years.round() as u64;
    let (runs, threads) = runner::with_threads(opts.threads, || {
        let runs: anyhow::Result<Vec<_>> = [exp.disc.particles, exp.tracking.compare_particles]
            .iter()
            .map(|&n| run_one(&exp, n, seed, &progress.bar(&format!("N = {n}"), years)))
            .collect();
        (runs, rayon::current_num_threads())
    })?;
    let runs = runs?;
    let total = start.elapsed().as_secs_f64();
    for r in &runs {
        r.final_snapshot.write(
            &out.join("snapshots")
                .join(format!("N{}.parquet", r.particles)),
        )?;
    }
    crate::report::write_frame(&mut periods_frame(&runs)?, &out, "periods")?;
    let md = periods_markdown(&exp, &runs, opts.scale);
    let md = crate::report::dash_undefined(&md);
    std::fs::write(out.join("periods.md"), &md)?;
    crate::plots::register_font();
    let (t0, yrs) = (exp.tracking.discard_years, exp.tracking.figure_years);
    let main = &runs[0];
    crate::plots::png_and_svg(
        &out.join(&exp.experiment.name),
        (1000, 600),
        &|a| fig2_on(a, main, t0, yrs),
        &|a| fig2_on(a, main, t0, yrs),
    )?;
    let r_max = exp.disc.outer_radius;
    crate::plots::png_and_svg(
        &out.join("period_ratio"),
        (1000, 650),
        &|a| ratio_on(a, &runs, r_max),
        &|a| ratio_on(a, &runs, r_max),
    )?;
    let record = toml::toml! {
        experiment = (exp.experiment.name.clone())
        seed = (seed as i64)
        threads = (threads as i64)
        git_commit = (runner::git_commit())
        scale = (opts.scale.name())
        total_wall_seconds = total
        run_wall_seconds = (runs.iter().map(|r| r.wall_seconds).collect::<Vec<f64>>())
        run_particles = (runs.iter().map(|r| r.particles as i64).collect::<Vec<i64>>())
        experiment_file = text
    };
    std::fs::write(out.join("run.toml"), toml::to_string(&record)?)?;
    Ok((md, runs))
}
