//! A planet in the disc (Sect. 7, Fig. 5), kind `planet_disc`.
//!
//! An isothermal power-law disc around a fixed star, with a planet on a prescribed circular
//! orbit (Plummer-softened, accreting gas within a fraction of its Hill radius), evolved with
//! pressure and AV under each case's switch. Long runs write a checkpoint at a fixed cadence
//! and can be resumed bit-identically (`--resume`); Ctrl-C stops at the next block with a
//! checkpoint written. Particle snapshots go to Parquet (not committed). At the end: Σ maps,
//! Σ(R) profiles and the numbers of the gap, the wakes, the AV multiplier and accretion.
//! Each finished case also leaves its [`record`], the result without the particles but with
//! its Σ map, from which a later run takes the case when its checkpoint is gone.
//!
//! By idea: [`file`](mod@file) the experiment file, [`run`] one case's evolution, [`numbers`](mod@numbers) what is
//! measured at its end, `maps` the drawings, [`tables`] the markdown, [`progress`] the maps
//! and numbers of a running part's snapshots; this module runs a
//! file's cases and writes the folder.

use crate::runner::{self, Progress, RunOptions};
use anyhow::Context;
use diagnostics::map::Grid;
use polars::prelude::*;
use sph_core::Vector;
use std::path::Path;

pub mod file;
mod maps;
pub mod numbers;
pub mod progress;
pub mod record;
pub mod run;
pub mod tables;

pub use file::*;
use maps::{coarsen, maps_on, profiles_on};
pub use numbers::*;
pub use run::*;
pub use tables::*;

/// Runs a `planet_disc` file: every case (resuming from checkpoints with `--resume`), then
/// maps, profiles and the table.
pub fn repro(
    file: &Path,
    root: &Path,
    opts: &RunOptions,
) -> anyhow::Result<(String, Vec<PlanetCaseResult>)> {
    let text =
        std::fs::read_to_string(file).with_context(|| format!("reading {}", file.display()))?;
    let mut exp = PlanetExperiment::parse(&text, file)?.at_scale(opts.scale);
    if let Some(n) = opts.seeds {
        exp.experiment.seeds = n;
    }
    let n = exp.experiment.seeds;
    // `--case` picks the cases (or realisations, `LABEL #k`) to run; the experiment stays the
    // file's, all cases included, and so does each case's checkpoint fingerprint: a case
    // resumes whichever other cases ran beside it.
    let selected: Vec<(&PlanetCase, usize)> = exp
        .cases
        .iter()
        .flat_map(|c| (0..n).map(move |k| (c, k)))
        .filter(|(c, k)| {
            let label = crate::config::realisation_label(&c.label, *k, n);
            opts.cases
                .as_ref()
                .is_none_or(|only| only.iter().any(|l| *l == label || *l == c.label))
        })
        .collect();
    if selected.is_empty() {
        let asked = opts.cases.as_deref().unwrap_or_default().join("`, `");
        let known: Vec<&str> = exp.cases.iter().map(|c| c.label.as_str()).collect();
        anyhow::bail!(
            "{}: no case labelled `{asked}`: the file's cases are `{}`",
            file.display(),
            known.join("`, `")
        );
    }
    let seed = opts.seed.unwrap_or(exp.experiment.seed);
    let out = opts.output_dir(root, &exp.experiment.name);
    std::fs::create_dir_all(&out)?;
    // Parts run elsewhere bring their cases' checkpoints (final ones for finished cases) and
    // records, from which the cases are tabulated, or continued, as with --resume. A part
    // may come from another build: each checkpoint and record is keyed by the engine's
    // arithmetic and refused if it differs.
    for dir in &opts.merge_from {
        crate::merge::check_part_of(dir, file, opts.scale, seed)?;
        for sub in ["checkpoints", "snapshots", record::FOLDER] {
            if dir.join(sub).exists() {
                crate::merge::copy_tree(&dir.join(sub), &out.join(sub))?;
            }
        }
    }
    let resume = opts.resume || !opts.merge_from.is_empty();
    // A first realisation that would come from a record without its map fails at the end,
    // when the maps are drawn, after every other case has run: refuse it before.
    for case in &exp.cases {
        let first = selected
            .iter()
            .filter(|(c, _)| c.label == case.label)
            .map(|&(_, k)| k)
            .min();
        let Some(k) = first else { continue };
        if resume && record_without_map(&exp, case, k, seed, &out)? {
            let label = crate::config::realisation_label(&case.label, k, n);
            return Err(no_map(file, &out, &label));
        }
    }
    let progress = Progress::new(opts.progress);
    let start = std::time::Instant::now();
    let years = exp.physics.duration_years.round() as u64;
    // Cases one after another (each parallel over particles): an interrupted run then has
    // finished cases and at most one partial one.
    // A failure or a Ctrl-C ends the run; a stop at `--stop-at-years` goes on to the next case.
    let (results, threads) = runner::with_threads(opts.threads, || {
        let mut r: Vec<anyhow::Result<_>> = Vec::new();
        for &(c, k) in &selected {
            let label = crate::config::realisation_label(&c.label, k, n);
            let one = run_realisation(
                &exp,
                c,
                k,
                seed,
                &out,
                resume,
                StopAt {
                    after_blocks: None,
                    years: opts.stop_at_years,
                },
                &progress.bar(&label, years),
            );
            let go_on = match &one {
                Ok(_) => true,
                Err(e) => e.is::<Interrupted>() && !runner::stop_requested(),
            };
            r.push(one);
            if !go_on {
                break;
            }
        }
        (r, rayon::current_num_threads())
    })?;
    // `--stop-at-years` stops every case (a Ctrl-C stops the first and runs no other).
    if opts.stop_at_years.is_some() && !runner::stop_requested() {
        let mut stopped = Vec::new();
        for r in &results {
            match r {
                Err(e) => match e.downcast_ref::<Interrupted>() {
                    Some(i) => stopped.push(i.to_string()),
                    None => anyhow::bail!("{e:#}"),
                },
                Ok(r) => stopped.push(format!("case `{}` ran to its end", r.label)),
            }
        }
        return Err(StoppedAt(stopped.join("\n")).into());
    }
    let results = results.into_iter().collect::<anyhow::Result<Vec<_>>>()?;
    // Maps and profiles of the first realisation run of each case.
    let first: Vec<PlanetCaseResult> = results
        .iter()
        .filter(|r| {
            !results
                .iter()
                .any(|o| o.case_label == r.case_label && o.realisation < r.realisation)
        })
        .cloned()
        .collect();
    let mut maps: Vec<(String, Grid, Vector<2>)> = Vec::new();
    for r in &first {
        let Some(grid) = r.sigma_map.clone() else {
            return Err(no_map(file, &out, &r.label));
        };
        maps.push((
            format!("{}, t = {} yr", r.label, exp.physics.duration_years),
            grid,
            r.planet_position,
        ));
    }
    let peak = maps
        .iter()
        .flat_map(|m| m.1.value.iter())
        .fold(0.0_f64, |a, &b| a.max(b));
    if !(peak > 0.0 && peak.is_finite()) {
        anyhow::bail!(
            "{}: the Σ maps hold no positive finite value (peak {peak}): nothing to draw",
            file.display()
        );
    }
    let range = (peak.log10() - 3.0, peak.log10());
    crate::plots::register_font();
    let stem = out.join(&exp.experiment.name);
    let width = 130 + 520 * maps.len() as u32;
    // The SVG draws every cell as a rectangle: coarsened to at most 100 × 100 cells a
    // panel to keep the file small (the PNG has the full grid).
    let coarse: Vec<(String, Grid, Vector<2>)> = maps
        .iter()
        .map(|(t, g, p)| (t.clone(), coarsen(g, g.nx.div_ceil(100)), *p))
        .collect();
    crate::plots::png_and_svg(&stem, (width, 560), &|a| maps_on(a, &maps, range), &|a| {
        maps_on(a, &coarse, range)
    })?;
    let a = exp.planet.orbit_radius;
    let ends: Vec<(String, &diagnostics::profile::Profile)> = first
        .iter()
        .map(|r| (r.label.clone(), &r.profile_end))
        .collect();
    let (initial, caption) = (
        &first[0].profile_start,
        "Azimuthally averaged surface density",
    );
    crate::plots::png_and_svg(
        &out.join("profiles"),
        (1000, 600),
        &|area| profiles_on(area, initial, &ends, a, caption),
        &|area| profiles_on(area, initial, &ends, a, caption),
    )?;
    let md = markdown(&exp, &results, opts.scale);
    let md = crate::report::dash_undefined(&md);
    std::fs::write(out.join(format!("{}.md", exp.experiment.name)), &md)?;
    let identity: Vec<(&str, &str, usize, u64)> = results
        .iter()
        .map(|r| {
            (
                r.label.as_str(),
                r.case_label.as_str(),
                r.realisation,
                r.seed,
            )
        })
        .collect();
    let mut columns = crate::report::identity_columns(&identity);
    let number = |name: &str, value: &dyn Fn(&PlanetCaseResult) -> f64| {
        Column::new(name.into(), results.iter().map(value).collect::<Vec<f64>>())
    };
    let year_particles = exp.disc.particles as f64 * exp.physics.duration_years;
    columns.extend([
        number("gap_depth", &|r| r.numbers.gap_depth),
        number("gap_width_au", &|r| r.numbers.gap_width),
        number("gap_floor", &gap_floor),
        number("gap_width_half_depth_au", &width_half_depth),
        number("trough_inner", &|r| trough_of(r, |g| g.inner).0),
        number("trough_inner_radius_au", &|r| trough_of(r, |g| g.inner).1),
        number("trough_inner_particles", &|r| trough_of(r, |g| g.inner).2),
        number("trough_outer", &|r| trough_of(r, |g| g.outer).0),
        number("trough_outer_radius_au", &|r| trough_of(r, |g| g.outer).1),
        number("trough_outer_particles", &|r| trough_of(r, |g| g.outer).2),
        number("smoothing_length_at_orbit_au", &|r| {
            r.numbers.smoothing_length_at_orbit
        }),
        number("mean_multiplier_away", &|r| r.numbers.multiplier_away),
        number("mean_multiplier_wake", &|r| r.numbers.multiplier_wake),
        number("dissipation_linear_away", &|r| {
            r.numbers.dissipation_away.linear
        }),
        number("dissipation_quadratic_away", &|r| {
            r.numbers.dissipation_away.quadratic
        }),
        number("dissipation_quadratic_unswitched_away", &|r| {
            r.numbers.dissipation_away.quadratic_unswitched
        }),
        number("dissipation_linear_wake", &|r| {
            r.numbers.dissipation_wake.linear
        }),
        number("dissipation_quadratic_wake", &|r| {
            r.numbers.dissipation_wake.quadratic
        }),
        number("dissipation_quadratic_unswitched_wake", &|r| {
            r.numbers.dissipation_wake.quadratic_unswitched
        }),
        number("accreted_planet_msun", &|r| r.accreted_planet),
        number("accreted_star_msun", &|r| r.accreted_star),
        number("wall_time_s", &|r| r.wall_seconds),
        Column::new(
            "particles".into(),
            vec![exp.disc.particles as u64; results.len()],
        ),
        Column::new(
            "particle_updates".into(),
            results
                .iter()
                .map(|r| r.total_particle_updates)
                .collect::<Vec<_>>(),
        ),
        Column::new(
            "substeps".into(),
            results.iter().map(|r| r.total_substeps).collect::<Vec<_>>(),
        ),
        number("updates_per_particle_year", &|r| {
            r.total_particle_updates as f64 / year_particles
        }),
    ]);
    let mut frame = DataFrame::new_infer_height(columns)?;
    for (k, radius) in exp.output.wake_radii.iter().enumerate() {
        frame.with_column(Column::new(
            format!("wake_contrast_{radius}au").into(),
            results
                .iter()
                .map(|r| r.numbers.wake_contrast[k])
                .collect::<Vec<_>>(),
        ))?;
    }
    crate::report::write_frame(&mut frame, &out, &exp.experiment.name)?;
    let record = toml::toml! {
        experiment = (exp.experiment.name.clone())
        scale = (opts.scale.name())
        seed = (seed as i64)
        seeds = (n as i64)
        threads = (threads as i64)
        git_commit = (runner::git_commit())
        total_wall_seconds = (start.elapsed().as_secs_f64())
        phases = (sph_core::PhaseSeconds::NAMES.to_vec())
        case_labels = (results.iter().map(|r| r.label.clone()).collect::<Vec<_>>())
        case_wall_seconds = (results.iter().map(|r| r.wall_seconds).collect::<Vec<f64>>())
        case_particle_updates = (results.iter().map(|r| r.particle_updates as i64).collect::<Vec<i64>>())
        case_mean_active_fraction = (results.iter().map(|r| r.mean_active_fraction).collect::<Vec<f64>>())
        case_phase_seconds = (results.iter().map(|r| r.phase_seconds.to_vec()).collect::<Vec<_>>())
        case_timed_particle_updates = (results.iter().map(|r| r.timed_updates as i64).collect::<Vec<i64>>())
        case_resumed_from_years = (results.iter().map(|r| r.resumed_from_years.unwrap_or(0.0)).collect::<Vec<f64>>())
        step_criteria = (sph_core::StepCriteria::NAMES.to_vec())
        case_step_criteria_percent = (results.iter().map(|r| {
            let c = r.step_criteria;
            c.as_array().iter().map(|&n| 100.0 * c.share(n)).collect::<Vec<f64>>()
        }).collect::<Vec<_>>())
        experiment_file = text
    };
    std::fs::write(out.join("run.toml"), toml::to_string(&record)?)?;
    Ok((md, results))
}

/// Why realisation `label`, taken from its record under `out`, cannot be drawn: the record
/// has no Σ map beside it.
fn no_map(file: &Path, out: &Path, label: &str) -> anyhow::Error {
    let kept = record::path(out, label);
    anyhow::anyhow!(
        "{}: `{label}` comes from its record ({}), which has no Σ map beside it ({}: a record \
         written before maps were kept): the first realisation of each case must run here, \
         resume from its checkpoint, or come with its checkpoint or map from a --merge part",
        file.display(),
        kept.display(),
        record::map_path(&kept).display()
    )
}
