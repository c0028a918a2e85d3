//! A cross-code ring, kind `cross_code_ring`: another code's initial condition evolved by
//! our 3D engine and set beside that code's own evolution of it.
//!
//! The particles (positions, velocities, masses, h) come from a Phantom dump
//! ([`crate::phantom_dump`], converted to our units), the sound speed from its equation of
//! state (locally isothermal, c ∝ R^(−q)), hfact from its header (our neighbour number is
//! V₃ (2 hfact)³), the star from the file as a fixed point mass with its accretion radius.
//! Each `[[case]]` runs the state with one AV form to the time of the other code's dump it
//! names (`compare`), and both ends are measured the same way:
//! - Σ(R) in the file's annuli ([`diagnostics::profile`]);
//! - the mass-weighted radial variance s² and its growth from the initial state, Δs², and
//!   ν_eff = Δs²/(6t) ([`diagnostics::ring`]: a narrow ring spreads as a diffusion with 3ν);
//! - the alignment fractions δA± of Table 3 (neighbours within 0.5 h in 3D, offsets projected
//!   on z = 0; the particle counted in its group);
//! - the particles accreted by the star (Phantom: h ≤ 0 in its dump).
//!
//! Paths in the file are relative to the project root (the folder that holds
//! `experiments/`).

use crate::config::{ConfigError, Meta, Scale};
use crate::phantom_dump::{DumpParticles, PhantomDump};
use crate::runner::{self, Progress, RunOptions};
use crate::validate::Checker;
use anyhow::Context;
use diagnostics::alignment::{self, AlignmentParams, Membership};
use diagnostics::profile::{Profile, surface_density};
use diagnostics::ring::radial_moments;
use plotters::coord::Shift;
use plotters::prelude::*;
use polars::prelude::*;
use serde::{Deserialize, Serialize};
use sph_core::gravity::PointMass;
use sph_core::{CourantSignal, Particles, PointMassForces, Simulation, TimeStepping, Vector};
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
fn root_of(file: &Path) -> PathBuf {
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

/// The measures of one state.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RingState {
    pub time: f64,
    pub particles: usize,
    pub accreted: usize,
    pub mean_radius: f64,
    pub radial_variance: f64,
    pub sigma_max: f64,
    pub prograde_percent: f64,
    pub retrograde_percent: f64,
    pub sigma: Vec<f64>,
}

fn measure_state(
    position: &[Vector<3>],
    velocity: &[Vector<3>],
    mass: &[f64],
    h: &[f64],
    time: f64,
    accreted: usize,
    bins: &ProfileBins,
) -> (RingState, Profile) {
    let profile = surface_density(position, mass, bins.r_min, bins.r_max, bins.bins);
    let (mean_radius, radial_variance) = radial_moments(position, mass);
    let sense = alignment::rotation_sense(position, velocity);
    let a = alignment::alignments(
        position,
        h,
        sense,
        &AlignmentParams {
            membership: Membership::IncludeSelf,
            ..AlignmentParams::default()
        },
    );
    (
        RingState {
            time,
            particles: position.len(),
            accreted,
            mean_radius,
            radial_variance,
            sigma_max: profile.maximum(),
            prograde_percent: a.prograde_percent,
            retrograde_percent: a.retrograde_percent,
            sigma: profile.sigma.clone(),
        },
        profile,
    )
}

fn measure_dump(d: &DumpParticles, bins: &ProfileBins) -> RingState {
    let v = d
        .velocity
        .clone()
        .unwrap_or_else(|| vec![Vector::<3>::zeros(); d.position.len()]);
    measure_state(
        &d.position,
        &v,
        &d.mass,
        &d.smoothing_length,
        d.time,
        d.inactive,
        bins,
    )
    .0
}

/// One case: ours at the end, the other code's dump at its time, and the run's cost.
#[derive(Debug, Clone)]
pub struct CrossResult {
    pub label: String,
    pub compare_label: String,
    pub ours: RingState,
    pub theirs: RingState,
    /// Ours at the end fraction's time; `theirs` is the other code's full run.
    pub end_fraction: f64,
    pub wall_seconds: f64,
    pub particle_updates: u64,
}

fn run_case(
    exp: &CrossCodeExperiment,
    root: &Path,
    initial: &DumpParticles,
    case: &CrossCase,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<CrossResult> {
    let theirs = PhantomDump::read(&root.join(&case.compare))?.particles(true)?;
    let end = initial.time + (theirs.time - initial.time) * exp.end_fraction;
    let n = &exp.numerics;
    let sound_speed = initial
        .sound_speed
        .context("the initial dump's equation of state is not isothermal")?;
    let (length, mass_factor, _) = initial.to_ours;
    let config = sph_core::SimulationConfig {
        neighbours: sph_core::kernel::neighbours_for_eta(initial.hfact, 3),
        pressure: case.pressure,
        sound_speed,
        alpha: case.alpha,
        beta: case.beta,
        courant: n.courant,
        acceleration_factor: n.acceleration_factor,
        orbit_fraction: n.orbit_fraction,
        dt_max: (end - initial.time) / n.samples as f64,
        max_levels: n.max_levels,
        stepping: TimeStepping::Block,
        point_mass_forces: n.point_mass_forces,
        courant_signal: n.courant_signal,
        h_tolerance: n.h_tolerance,
        ..Default::default()
    };
    let mut particles = Particles::new(
        initial.position.clone(),
        initial
            .velocity
            .clone()
            .context("the initial dump has no velocities")?,
        initial.mass.clone(),
        initial.smoothing_length[0],
    )?;
    particles.smoothing_length = initial.smoothing_length.clone();
    let star = PointMass::star(exp.star.mass * mass_factor)
        .with_accretion_radius(exp.star.accretion_radius * length);
    let start = std::time::Instant::now();
    let mut sim = Simulation::new(
        particles,
        vec![star],
        config,
        case.switch.build::<3>(case.alpha)?,
    )
    .map_err(|e| anyhow::anyhow!("case `{}`: {e}", case.label))?;
    for s in 1..=n.samples {
        runner::stop_point(|| {
            format!(
                "case `{}` stopped at sample {} of {}; nothing was written (this kind has no checkpoints: rerun to start again)",
                case.label,
                s - 1,
                n.samples
            )
        })?;
        sim.advance_block()
            .map_err(|e| anyhow::anyhow!("case `{}`: {e}", case.label))?;
        bar.set_position(s as u64);
    }
    bar.finish();
    let p = &sim.particles;
    let accreted = sim.accreted().iter().map(|a| a.particles).sum();
    let (ours, _) = measure_state(
        &p.position,
        &p.velocity,
        &p.mass,
        &p.smoothing_length,
        initial.time + sim.time(),
        accreted,
        &exp.profile,
    );
    Ok(CrossResult {
        label: case.label.clone(),
        compare_label: case.compare_label.clone().unwrap_or_else(|| "—".into()),
        ours,
        theirs: measure_dump(&theirs, &exp.profile),
        end_fraction: exp.end_fraction,
        wall_seconds: start.elapsed().as_secs_f64(),
        particle_updates: sim.stats().particle_updates,
    })
}

fn growth(end: &RingState, start: &RingState) -> f64 {
    end.radial_variance - start.radial_variance
}

/// One row per case and code.
pub fn summary_frame(start: &RingState, results: &[CrossResult]) -> PolarsResult<DataFrame> {
    let mut rows: Vec<(String, String, &RingState)> =
        vec![("initial".into(), "both".into(), start)];
    for r in results {
        rows.push((r.label.clone(), "sph-av".into(), &r.ours));
        if r.compare_label != "—" {
            rows.push((r.compare_label.clone(), "Phantom".into(), &r.theirs));
        }
    }
    let col = |name: &str, f: &dyn Fn(&RingState) -> f64| {
        Column::new(
            name.into(),
            rows.iter().map(|r| f(r.2)).collect::<Vec<f64>>(),
        )
    };
    DataFrame::new_infer_height(vec![
        Column::new(
            "case".into(),
            rows.iter().map(|r| r.0.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "code".into(),
            rows.iter().map(|r| r.1.clone()).collect::<Vec<_>>(),
        ),
        col("time", &|s| s.time),
        col("particles", &|s| s.particles as f64),
        col("accreted", &|s| s.accreted as f64),
        col("mean_radius_au", &|s| s.mean_radius),
        col("radial_variance_au2", &|s| s.radial_variance),
        col("radial_variance_growth_au2", &|s| growth(s, start)),
        col("nu_effective", &|s| {
            if s.time > start.time {
                growth(s, start) / (6.0 * (s.time - start.time))
            } else {
                0.0
            }
        }),
        col("sigma_max", &|s| s.sigma_max),
        col("prograde_percent", &|s| s.prograde_percent),
        col("retrograde_percent", &|s| s.retrograde_percent),
    ])
}

/// Σ(R) of every state, long format.
pub fn profile_frame(
    edges: &[f64],
    start: &RingState,
    results: &[CrossResult],
) -> PolarsResult<DataFrame> {
    let (mut case, mut code, mut inner, mut outer, mut sigma) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut push = |label: &str, who: &str, s: &RingState| {
        for (k, v) in s.sigma.iter().enumerate() {
            case.push(label.to_owned());
            code.push(who.to_owned());
            inner.push(edges[k]);
            outer.push(edges[k + 1]);
            sigma.push(*v);
        }
    };
    push("initial", "both", start);
    for r in results {
        push(&r.label, "sph-av", &r.ours);
        if r.compare_label != "—" {
            push(&r.compare_label, "Phantom", &r.theirs);
        }
    }
    DataFrame::new_infer_height(vec![
        Column::new("case".into(), case),
        Column::new("code".into(), code),
        Column::new("r_inner".into(), inner),
        Column::new("r_outer".into(), outer),
        Column::new("sigma".into(), sigma),
    ])
}

fn markdown(
    exp: &CrossCodeExperiment,
    start: &RingState,
    results: &[CrossResult],
    scale: Scale,
) -> String {
    let sig = |x: f64| crate::report::significant_plain(x, 4);
    let mut s = format!(
        "# {}\n\n{}\n\nInitial state: `{}` ({} particles, t = {} in our code units), scale: {}{}.\n\n\
         s²: the mass-weighted variance of the cylindrical radius (au²); Δs²: its growth since the start; \
         ν_eff = Δs²/(6 t) (a narrow ring spreads as a diffusion with 3ν). δA± with the particle in its group, \
         neighbours within 0.5 h in 3D, offsets projected on z = 0. Accreted: inside the star's accretion radius \
         ({} au); Phantom's are its particles with h ≤ 0.\n\n\
         | case | code | t | accreted | mean R (au) | s² (au²) | Δs² (au²) | ν_eff | Σ_max | δA+ (%) | δA− (%) | wall (s) |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n",
        exp.experiment.name,
        exp.experiment.description,
        exp.initial.phantom_dump.display(),
        start.particles,
        sig(start.time),
        crate::merge::scale_name(scale),
        if exp.end_fraction < 1.0 {
            format!(
                "; ours end at {} of the compared dumps' time",
                exp.end_fraction
            )
        } else {
            String::new()
        },
        exp.star.accretion_radius,
    );
    let row = |s: &mut String, label: &str, code: &str, st: &RingState, wall: &str| {
        let nu = if st.time > start.time {
            growth(st, start) / (6.0 * (st.time - start.time))
        } else {
            0.0
        };
        s.push_str(&format!(
            "| {label} | {code} | {} | {} | {} | {} | {} | {} | {} | {:.2} | {:.2} | {wall} |\n",
            sig(st.time),
            st.accreted,
            sig(st.mean_radius),
            sig(st.radial_variance),
            sig(growth(st, start)),
            sig(nu),
            sig(st.sigma_max),
            st.prograde_percent,
            st.retrograde_percent,
        ));
    };
    row(&mut s, "initial", "both", start, "");
    for r in results {
        row(
            &mut s,
            &r.label,
            "sph-av",
            &r.ours,
            &format!("{:.0}", r.wall_seconds),
        );
        if r.compare_label != "—" {
            row(&mut s, &r.compare_label, "Phantom", &r.theirs, "");
        }
    }
    s
}

fn profiles_on<DB: DrawingBackend>(
    area: DrawingArea<DB, Shift>,
    edges: &[f64],
    start: &RingState,
    results: &[CrossResult],
) -> crate::plots::DrawResult
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let centres: Vec<f64> = edges.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
    let top = start
        .sigma
        .iter()
        .chain(
            results
                .iter()
                .flat_map(|r| r.ours.sigma.iter().chain(&r.theirs.sigma)),
        )
        .copied()
        .fold(0.0, f64::max)
        * 1.1;
    let mut chart = ChartBuilder::on(&area)
        .caption(
            "Σ(R): sph-av (solid) and Phantom (dashed)",
            ("sans-serif", 20),
        )
        .margin(14)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(edges[0]..edges[edges.len() - 1], 0.0..top.max(1e-30))?;
    chart
        .configure_mesh()
        .x_desc("R (au)")
        .y_desc("Σ (M_sun/au²)")
        .label_style(("sans-serif", 13))
        .draw()?;
    let grey = RGBColor(150, 150, 150);
    let line = |sigma: &[f64]| {
        centres
            .iter()
            .copied()
            .zip(sigma.iter().copied())
            .collect::<Vec<_>>()
    };
    chart
        .draw_series(LineSeries::new(line(&start.sigma), grey.stroke_width(1)))?
        .label("initial")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], grey));
    for (k, r) in results.iter().enumerate() {
        let color = crate::plots::PALETTE[k % crate::plots::PALETTE.len()];
        chart
            .draw_series(LineSeries::new(line(&r.ours.sigma), color.stroke_width(2)))?
            .label(format!("{} (sph-av)", r.label))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
            });
        if r.compare_label != "—" {
            chart
                .draw_series(DashedLineSeries::new(
                    line(&r.theirs.sigma),
                    6,
                    4,
                    color.stroke_width(2),
                ))?
                .label(format!("{} (Phantom)", r.compare_label))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 6, y), (x + 12, y), (x + 18, y)], color)
                });
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    Ok(())
}

/// Runs a `cross_code_ring` file: tables, Σ(R) figure, run record.
pub fn repro(
    file: &Path,
    root: &Path,
    opts: &RunOptions,
) -> anyhow::Result<(String, Vec<CrossResult>)> {
    let text =
        std::fs::read_to_string(file).with_context(|| format!("reading {}", file.display()))?;
    let mut exp = CrossCodeExperiment::parse(&text, file)?.at_scale(opts.scale);
    runner::select_cases(&mut exp.cases, |c| [&c.label, &c.label], &opts.cases, file)?;
    let project = root_of(file);
    let out = opts.output_dir(root, &exp.experiment.name);
    std::fs::create_dir_all(&out)?;
    let initial = PhantomDump::read(&project.join(&exp.initial.phantom_dump))?.particles(true)?;
    let (start_state, profile) = {
        let v = initial.velocity.clone().unwrap_or_default();
        measure_state(
            &initial.position,
            &v,
            &initial.mass,
            &initial.smoothing_length,
            initial.time,
            0,
            &exp.profile,
        )
    };
    let progress = Progress::new(opts.progress);
    let total = std::time::Instant::now();
    let (results, threads) = runner::with_threads(opts.threads, || {
        let results: anyhow::Result<Vec<_>> = exp
            .cases
            .iter()
            .map(|c| {
                run_case(
                    &exp,
                    &project,
                    &initial,
                    c,
                    &progress.bar(&c.label, exp.numerics.samples as u64),
                )
            })
            .collect();
        (results, rayon::current_num_threads())
    })?;
    let results = results?;
    let total = total.elapsed().as_secs_f64();
    crate::report::write_frame(
        &mut summary_frame(&start_state, &results)?,
        &out,
        &exp.experiment.name,
    )?;
    crate::report::write_frame(
        &mut profile_frame(&profile.edges, &start_state, &results)?,
        &out,
        "profiles",
    )?;
    let md = markdown(&exp, &start_state, &results, opts.scale);
    std::fs::write(out.join(format!("{}.md", exp.experiment.name)), &md)?;
    crate::plots::register_font();
    crate::plots::png_and_svg(
        &out.join("sigma"),
        (1000, 650),
        &|a| profiles_on(a, &profile.edges, &start_state, &results),
        &|a| profiles_on(a, &profile.edges, &start_state, &results),
    )?;
    runner::CaseRecord {
        name: &exp.experiment.name,
        seed: opts.seed.unwrap_or(exp.experiment.seed),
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
