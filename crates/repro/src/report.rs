//! Tables: the polars DataFrame of an experiment, CSV/Parquet, and the markdown table with the
//! paper's values beside ours.

use crate::ensemble::Realised;
use crate::paper;
use crate::ring_spreading::{self, RingCaseResult, RingExperiment};
use crate::runner::{self, CaseTiming, Progress, RunOptions, RunRecord};
use anyhow::Context;
use polars::prelude::*;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The frame of a ring experiment, one row per case.
pub fn ring_frame(results: &[RingCaseResult]) -> PolarsResult<DataFrame> {
    let col_f = |name: &str, f: &dyn Fn(&RingCaseResult) -> f64| -> Column {
        Column::new(name.into(), results.iter().map(f).collect::<Vec<f64>>())
    };
    let col_u = |name: &str, f: &dyn Fn(&RingCaseResult) -> u64| -> Column {
        Column::new(name.into(), results.iter().map(f).collect::<Vec<u64>>())
    };
    let paper: Vec<Option<f64>> = results
        .iter()
        .map(|r| {
            if r.ours {
                None
            } else {
                paper::table2_delta_sigma(r.alpha, &r.switch)
            }
        })
        .collect();
    let mut columns = ring_identity_columns(results);
    columns.extend([
        col_f("alpha", &|r| r.alpha),
        Column::new(
            "switch".into(),
            results.iter().map(|r| r.switch.clone()).collect::<Vec<_>>(),
        ),
        Column::new(
            "av_only_where_converging".into(),
            results
                .iter()
                .map(|r| r.av_only_where_converging)
                .collect::<Vec<_>>(),
        ),
        col_f("delta_sigma_pct", &|r| r.delta_sigma),
        col_f("delta_sigma_trend_pct", &|r| r.delta_sigma_trend),
        col_f("variance_growth_pct", &|r| r.variance_growth),
        col_f("nu_eff_au2_per_yr", &|r| r.effective_viscosity),
        col_f("viscosity_constant_k", &|r| r.viscosity_constant),
        col_f("alpha_ss", &|r| r.alpha_ss),
        col_f("mean_smoothing_length_au", &|r| {
            mean(&r.mean_smoothing_length)
        }),
        col_f("mean_av_multiplier", &|r| mean(&r.mean_multiplier)),
        col_f("av_dissipated", &|r| r.stats.av_dissipated),
        col_f("wall_time_s", &|r| r.wall_seconds),
        col_u("steps", &|r| r.stats.substeps),
        col_u("particle_updates", &|r| r.stats.particle_updates),
        Column::new("paper_delta_sigma_pct".into(), paper),
    ]);
    DataFrame::new_infer_height(columns)
}

/// The columns that say which run a row is: `case` (the run's label), `file_case` (the
/// file's case it realises), `realisation` (1-based) and `seed`; one row per
/// (label, file's case, 0-based realisation, seed).
pub fn identity_columns(rows: &[(&str, &str, usize, u64)]) -> Vec<Column> {
    vec![
        Column::new(
            "case".into(),
            rows.iter().map(|r| r.0.to_owned()).collect::<Vec<_>>(),
        ),
        Column::new(
            "file_case".into(),
            rows.iter().map(|r| r.1.to_owned()).collect::<Vec<_>>(),
        ),
        Column::new(
            "realisation".into(),
            rows.iter().map(|r| r.2 as u64 + 1).collect::<Vec<_>>(),
        ),
        Column::new("seed".into(), rows.iter().map(|r| r.3).collect::<Vec<_>>()),
    ]
}

/// [`identity_columns`] of ring results.
pub fn ring_identity_columns(results: &[RingCaseResult]) -> Vec<Column> {
    let rows: Vec<(&str, &str, usize, u64)> = results
        .iter()
        .map(|r| (r.label.as_str(), r.case_label(), r.realisation, r.seed))
        .collect();
    identity_columns(&rows)
}

/// The mean of a series (NaN when empty).
fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// The time series of every case in long form: case (the run's label), the file's case, the
/// realisation (1-based), t (yr), Σ_max/Σ_max(0), growth of the radial variance (%), mean AV
/// multiplier, mass-weighted mean h (au).
pub fn ring_time_series(results: &[RingCaseResult]) -> PolarsResult<DataFrame> {
    let (mut case, mut t, mut sigma, mut var, mut f) = (vec![], vec![], vec![], vec![], vec![]);
    let (mut file_case, mut realisation, mut h) = (vec![], vec![], vec![]);
    for r in results {
        let (s0, v0) = (r.sigma_max[0], r.radial_variance[0]);
        for k in 0..r.times_years.len() {
            case.push(r.label.clone());
            file_case.push(r.case_label().to_owned());
            realisation.push(r.realisation as u64 + 1);
            t.push(r.times_years[k]);
            sigma.push(r.sigma_max[k] / s0);
            var.push(100.0 * (r.radial_variance[k] - v0) / v0);
            f.push(r.mean_multiplier[k]);
            h.push(r.mean_smoothing_length.get(k).copied().unwrap_or(f64::NAN));
        }
    }
    DataFrame::new_infer_height(vec![
        Column::new("case".into(), case),
        Column::new("file_case".into(), file_case),
        Column::new("realisation".into(), realisation),
        Column::new("t_yr".into(), t),
        Column::new("sigma_max_ratio".into(), sigma),
        Column::new("variance_growth_pct".into(), var),
        Column::new("mean_av_multiplier".into(), f),
        Column::new("mean_smoothing_length_au".into(), h),
    ])
}

/// Writes `frame` as CSV and Parquet.
pub fn write_frame(frame: &mut DataFrame, dir: &Path, stem: &str) -> anyhow::Result<()> {
    let csv = dir.join(format!("{stem}.csv"));
    let mut f =
        std::fs::File::create(&csv).with_context(|| format!("creating {}", csv.display()))?;
    CsvWriter::new(&mut f).finish(frame)?;
    let pq = dir.join(format!("{stem}.parquet"));
    let f = std::fs::File::create(&pq).with_context(|| format!("creating {}", pq.display()))?;
    ParquetWriter::new(f).finish(frame)?;
    Ok(())
}

fn fmt(x: f64, digits: usize) -> String {
    format!("{x:.digits$}")
}

/// The markdown table of Table 2: the paper's δΣ beside ours, one row per case (with several
/// realisations: mean ± standard error and the range), the effective viscosity ν_eff, the
/// constant K of ν = α c h / K and the Shakura-Sunyaev α it amounts to; then the paper's
/// orderings judged against the scatter.
pub fn table2_markdown(
    results: &[RingCaseResult],
    scale: crate::Scale,
    particles: usize,
    years: f64,
) -> String {
    let groups = crate::ensemble::by_case(results);
    let n = groups.iter().map(Vec::len).max().unwrap_or(1);
    let mut s = String::new();
    s.push_str(&format!(
        "# Table 2: ring spreading, δΣ(%) ({} particles, {} yr, scale `{}`, {} realisation{})\n\n",
        particles,
        years,
        crate::merge::scale_name(scale),
        n,
        if n == 1 { "" } else { "s" }
    ));
    s.push_str("| α | switch | AV only where ∇·v<0 | δΣ paper | δΣ ours | δΣ range | ours − paper | δΣ trend | Δs²/s² (%) | ν_eff (au²/yr) | K | α_SS | mean f | steps | wall (s) |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    let f2 = |v: f64| fmt(v, 2);
    let e3 = |v: f64| format!("{v:.3e}");
    let g3 = |v: f64| significant_plain(v, 3);
    for g in &groups {
        let r = g[0];
        let of = |m: fn(&RingCaseResult) -> f64| crate::ensemble::values(g, m);
        let delta = of(|r| r.delta_sigma);
        let paper = if r.ours {
            None
        } else {
            paper::table2_delta_sigma(r.alpha, &r.switch)
        };
        let (p, d) = match paper {
            Some(v) => (fmt(v, 2), format!("{:+.2}", mean(&delta) - v)),
            None => ("— (ours)".to_owned(), "—".to_owned()),
        };
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.0} | {:.0} |\n",
            fmt(r.alpha, 1),
            r.switch,
            if r.av_only_where_converging {
                "yes"
            } else {
                "no"
            },
            p,
            crate::ensemble::cell(&delta, f2),
            crate::ensemble::range(&delta, f2),
            d,
            crate::ensemble::cell(&of(|r| r.delta_sigma_trend), f2),
            crate::ensemble::cell(&of(|r| r.variance_growth), f2),
            crate::ensemble::cell(&of(|r| r.effective_viscosity), e3),
            crate::ensemble::cell_to_error(&of(|r| r.viscosity_constant), g3),
            crate::ensemble::cell(&of(|r| r.alpha_ss), e3),
            fmt(mean(&of(|r| mean(&r.mean_multiplier))), 3),
            mean(&of(|r| r.stats.substeps as f64)),
            mean(&of(|r| r.wall_seconds)),
        ));
    }
    s.push_str("\nδΣ = 100 (Σ_max(0) − Σ_max(t_end))/Σ_max(0) over 100 radial bins (the paper's measure); ");
    s.push_str("δΣ trend from a least-squares line through Σ_max(t); Δs²/s² the growth of the mass-weighted radial ");
    s.push_str("variance (no bins); ν_eff = Δs²/(6t); K = α c h̄/ν_eff with the isothermal c and the run-averaged, ");
    s.push_str("mass-weighted mean h̄ (Murray 1996: K = 8 in 2D for AV on every pair, β = 0); α_SS = ν_eff Ω/c² at the ");
    s.push_str("ring's radius; mean f the run-averaged mean AV multiplier. ");
    if n > 1 {
        s.push_str("With several realisations: mean ± standard error; the range is the smallest and largest; steps and wall are means per realisation.");
    }
    s.push('\n');
    s.push_str(&crate::ensemble::orderings_markdown(
        results,
        paper::TABLE2_ORDERINGS,
        &[
            ("δΣ (%)", &|r: &RingCaseResult| r.delta_sigma),
            ("ν_eff (au²/yr)", &|r: &RingCaseResult| {
                r.effective_viscosity
            }),
        ],
        |v| significant_plain(v, 2),
    ));
    s
}

/// `x` to `digits` significant digits in plain or scientific notation, whichever is shorter
/// to read (|x| in [1e-3, 1e4) plain).
pub fn significant_plain(x: f64, digits: usize) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let magnitude = x.abs().log10().floor() as i32;
    if (-3..4).contains(&magnitude) {
        let decimals = (digits as i32 - 1 - magnitude).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{:.*e}", digits - 1, x)
    }
}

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
/// keeps) as [`write_stopped`] says, and returns a [`runner::Stopped`] that lists them.
pub fn run_ring_file(
    file: &Path,
    root: &Path,
    opts: &RunOptions,
    kept: &[RingCaseResult],
) -> anyhow::Result<RingRun> {
    let exp = ring_spreading::prepare(file, opts)?;
    let seed = exp.experiment.seed;
    let out = opts.output_dir(root, &exp.experiment.name);
    crate::validate::writable_dir(&out)?;
    for dir in &opts.merge_from {
        crate::merge::check_part(dir, file, opts.scale, seed)?;
        crate::merge::load_ring_cases(&exp, seed, dir, &opts.cache, &out)?;
    }
    let progress = Progress::new(opts.progress);
    let start = Instant::now();
    let (results, threads) = runner::with_threads(opts.threads, || {
        (
            ring_spreading::run_all(&exp, seed, &progress, &opts.cache),
            rayon::current_num_threads(),
        )
    })?;
    let results = match results {
        Ok(r) => r,
        Err(e) => match e.downcast::<ring_spreading::RingStopped>() {
            Ok(stop) => {
                let total = start.elapsed().as_secs_f64();
                let record = (file, root, opts, seed, threads, total);
                return Err(write_stopped(record, &exp, stop, kept, &out)?.into());
            }
            Err(other) => return Err(other),
        },
    };
    ring_spreading::write_snapshots(&results, &out.join("snapshots"))?;
    crate::merge::write_ring_cases(&results, &out.join("cases"))?;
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
    stop: ring_spreading::RingStopped,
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
    ring_spreading::write_snapshots(&rows, &out.join("snapshots"))?;
    // What `--merge` reads: a stopped part is a part like any other for its finished cases.
    crate::merge::write_ring_cases(&rows, &out.join("cases"))?;
    let mut record = run_record(file, root, opts, exp, seed, threads, total, &rows)?;
    record.resumed_cases = kept.iter().map(|r| r.label.clone()).collect();
    record.write(out)?;
    let written = if exp.alignments.is_some() {
        write_frame(
            &mut crate::alignments::alignment_time_series(&rows)?,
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
    std::fs::write(out.join(format!("{}.md", exp.experiment.name)), &md)?;
    crate::plots::sigma_max(&results, &out.join("sigma_max"))?;
    crate::plots::profiles(&results, &out.join("profiles"))?;
    crate::plots::variance(&results, &out.join("variance"))?;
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

/// Rounds to `digits` significant digits, for snapshots.
pub fn significant(x: f64, digits: usize) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    format!("{:.*e}", digits - 1, x)
}
