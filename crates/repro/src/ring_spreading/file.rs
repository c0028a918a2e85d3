//! A ring-layout file run end to end: load it at the options' scale, run its cases (through
//! the run cache, taking in `--merge`d parts), and write the table, time series, figures,
//! cases, snapshots and `run.toml`; after Ctrl-C, what had finished.

use super::table::{ring_frame, ring_time_series, table2_markdown};
use super::{RingCaseResult, RingExperiment};
use crate::report::write_frame;
use crate::runner::{self, CaseTiming, Progress, RunOptions, RunRecord};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What a ring-spreading run produced.
pub struct RingOutcome {
    pub markdown: String,
    pub results: Vec<RingCaseResult>,
    pub out_dir: PathBuf,
}

/// What [`run_ring_file`] returns: the experiment at its scale, the results, the output
/// directory, the seed, the thread count and the wall time.
pub type RingRun = (
    RingExperiment,
    Vec<RingCaseResult>,
    PathBuf,
    u64,
    usize,
    f64,
);

/// Loads a ring-layout file at the options' scale, keeps the selected cases, and runs them
/// (through the options' run cache) into the output directory it creates. After Ctrl-C it
/// writes the finished cases (with `kept`, rows an earlier run left that a resumed run
/// keeps) as `write_stopped` says, and returns a [`runner::Stopped`] that lists them.
pub fn run_ring_file(
    file: &Path,
    root: &Path,
    opts: &RunOptions,
    kept: &[RingCaseResult],
) -> anyhow::Result<RingRun> {
    let exp = super::prepare(file, opts)?;
    let seed = exp.experiment.seed;
    let out = opts.output_dir(root, &exp.experiment.name);
    crate::validate::writable_dir(&out)?;
    for dir in &opts.merge_from {
        crate::merge::check_part(dir, file, opts.scale, seed)?;
        super::cases::load_ring_cases(&exp, seed, dir, &opts.cache, &out)?;
    }
    let progress = Progress::new(opts.progress);
    let start = Instant::now();
    let (results, threads) = runner::with_threads(opts.threads, || {
        (
            super::run_all(&exp, seed, &progress, &opts.cache),
            rayon::current_num_threads(),
        )
    })?;
    let results = match results {
        Ok(r) => r,
        Err(e) => match e.downcast::<super::RingStopped>() {
            Ok(stop) => {
                let total = start.elapsed().as_secs_f64();
                let record = (file, root, opts, seed, threads, total);
                return Err(write_stopped(record, &exp, stop, kept, &out)?.into());
            }
            Err(other) => return Err(other),
        },
    };
    super::write_snapshots(&results, &out.join("snapshots"))?;
    super::cases::write_ring_cases(&results, &out.join("cases"))?;
    Ok((
        exp,
        results,
        out,
        seed,
        threads,
        start.elapsed().as_secs_f64(),
    ))
}

/// After Ctrl-C: writes the finished cases (and `kept`) into `out`, as `run.toml` and the
/// frames an alignment run's `--resume` reads back (`alignment_timeseries`) or a ring
/// run's table (`NAME` and `timeseries`); no markdown and no figures, which would look like
/// a finished table. Returns the message that says what was written.
fn write_stopped(
    (file, root, opts, seed, threads, total): (&Path, &Path, &RunOptions, u64, usize, f64),
    exp: &RingExperiment,
    stop: super::RingStopped,
    kept: &[RingCaseResult],
    out: &Path,
) -> anyhow::Result<runner::Stopped> {
    let mut rows: Vec<RingCaseResult> = kept.to_vec();
    rows.extend(stop.finished);
    rows.sort_by_key(|r| exp.cases.iter().position(|c| c.label == r.label));
    let stopped: Vec<String> = stop
        .stopped
        .iter()
        .map(|s| format!("`{}` at t = {} yr", s.label, s.years))
        .collect();
    let labels: Vec<String> = rows.iter().map(|r| format!("`{}`", r.label)).collect();
    if rows.is_empty() {
        return Ok(runner::Stopped(format!(
            "no case had finished, nothing was written; stopped: {}",
            stopped.join(", ")
        )));
    }
    super::write_snapshots(&rows, &out.join("snapshots"))?;
    // What `--merge` reads: a stopped part is a part like any other for its finished cases.
    super::cases::write_ring_cases(&rows, &out.join("cases"))?;
    let mut record = run_record(file, root, opts, exp, seed, threads, total, &rows)?;
    record.resumed_cases = kept.iter().map(|r| r.label.clone()).collect();
    record.write(out)?;
    let written = if exp.alignments.is_some() {
        write_frame(
            &mut super::table::alignment_time_series(&rows)?,
            out,
            "alignment_timeseries",
        )?;
        "run.toml, alignment_timeseries.csv/.parquet, cases/, snapshots/"
    } else {
        write_frame(&mut ring_frame(&rows)?, out, &exp.experiment.name)?;
        write_frame(&mut ring_time_series(&rows)?, out, "timeseries")?;
        "run.toml, the table's .csv/.parquet, timeseries.csv/.parquet, cases/ and snapshots/ (no markdown, no figures)"
    };
    let next = if exp.experiment.kind == "alignments" {
        "; `--resume` keeps them and runs the rest"
    } else {
        "; this kind has no checkpoints: rerun the rest, or run it elsewhere and `--merge` this folder"
    };
    Ok(runner::Stopped(format!(
        "finished case(s) {} written to {} ({written}); stopped and not written: {}{next}",
        labels.join(", "),
        out.display(),
        stopped.join(", ")
    )))
}

/// Runs a ring-spreading experiment file and writes everything into the output directory.
pub fn repro_ring(file: &Path, root: &Path, opts: &RunOptions) -> anyhow::Result<RingOutcome> {
    let (exp, results, out, seed, threads, total) = run_ring_file(file, root, opts, &[])?;
    let mut frame = ring_frame(&results)?;
    write_frame(&mut frame, &out, &exp.experiment.name)?;
    let mut series = ring_time_series(&results)?;
    write_frame(&mut series, &out, "timeseries")?;
    let md = table2_markdown(
        &results,
        opts.scale,
        exp.ring.particles,
        exp.physics.duration_years,
    );
    let md = crate::report::dash_undefined(&md);
    std::fs::write(out.join(format!("{}.md", exp.experiment.name)), &md)?;
    super::plots::sigma_max(&results, &out.join("sigma_max"))?;
    super::plots::profiles(&results, &out.join("profiles"))?;
    super::plots::variance(&results, &out.join("variance"))?;
    run_record(file, root, opts, &exp, seed, threads, total, &results)?.write(&out)?;
    Ok(RingOutcome {
        markdown: md,
        results,
        out_dir: out,
    })
}

/// What `run.toml` records (write it with [`RunRecord::write`]): what ran (file, scale, seed,
/// threads, commit) and how long each case took, with its work counters and phase timers.
#[allow(clippy::too_many_arguments)]
pub fn run_record(
    file: &Path,
    root: &Path,
    opts: &RunOptions,
    exp: &RingExperiment,
    seed: u64,
    threads: usize,
    total: f64,
    results: &[RingCaseResult],
) -> anyhow::Result<RunRecord> {
    Ok(RunRecord {
        experiment: exp.experiment.name.clone(),
        file: file
            .strip_prefix(root)
            .unwrap_or(file)
            .display()
            .to_string(),
        scale: opts.scale,
        seed,
        seeds: exp.experiment.seeds,
        threads,
        git_commit: runner::git_commit().to_owned(),
        total_wall_seconds: total,
        resumed_cases: Vec::new(),
        resumed_wall_seconds: 0.0,
        case: results
            .iter()
            .map(|r| CaseTiming {
                label: r.label.clone(),
                wall_seconds: r.wall_seconds,
                substeps: r.stats.substeps,
                particle_updates: r.stats.particle_updates,
                point_mass_substeps: r.stats.point_mass_substeps,
                interactions: r.stats.interactions,
                particle_updates_per_second: r.stats.particle_updates as f64 / r.wall_seconds,
                phase_seconds: r.stats.phase_seconds.as_array(),
                step_criteria: r.stats.step_criteria,
                step_criteria_percent: runner::CriterionPercent::of(&r.stats.step_criteria),
            })
            .collect(),
        experiment_file: std::fs::read_to_string(file)?,
    })
}
