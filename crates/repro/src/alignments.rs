//! Particle alignments (Sect. 6.2): Table 3 (kind `alignments`) and Figure 3 (kind
//! `alignment_map`). Both run ring-spreading cases ([`crate::ring_spreading`]), which measure
//! δA± through the run when the file has an `[alignments]` table; the no-pressure rows of
//! Table 3 are the runs of Table 2, taken from the run cache in `repro all`.

use crate::paper;
use crate::ring_spreading::{self, RingExperiment};
use crate::ring_spreading::{RingCaseResult, measure_alignments, read_back_result};
use crate::runner::{RunOptions, RunRecord};
use anyhow::Context;
use diagnostics::alignment::{self, AlignmentParams, Alignments, Membership};
use plotters::coord::Shift;
use plotters::prelude::*;
use polars::prelude::*;
use sph_core::{PhaseSeconds, StepStats};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Runs the file's cases and writes `run.toml`.
fn run(
    file: &Path,
    root: &Path,
    opts: &RunOptions,
) -> anyhow::Result<(RingExperiment, Vec<RingCaseResult>, PathBuf)> {
    let (exp, results, out, seed, threads, total) =
        ring_spreading::run_ring_file(file, root, opts, &[])?;
    ring_spreading::run_record(file, root, opts, &exp, seed, threads, total, &results)?
        .write(&out)?;
    Ok((exp, results, out))
}

/// As [`run`], but cases that an earlier run of the same experiment file, scale and seed
/// left in `out` (its `run.toml` and `alignment_timeseries.parquet`), or in one of the
/// `merge_from` directories, are read back instead of run again (`repro table3 --resume
/// [--merge DIR]`): a table whose rows take hours can be completed across invocations or
/// machines. The record lists the read-back cases and the wall time of the runs they came
/// from.
fn run_resuming(
    file: &Path,
    root: &Path,
    opts: &RunOptions,
) -> anyhow::Result<(RingExperiment, Vec<RingCaseResult>, PathBuf)> {
    let exp = ring_spreading::prepare(file, opts)?;
    let seed = exp.experiment.seed;
    let out = opts.output_dir(root, &exp.experiment.name);
    let mut done = HashMap::new();
    let mut earlier_wall = 0.0;
    for dir in std::iter::once(&out).chain(&opts.merge_from) {
        let (rows, record) = read_finished(file, &exp, dir, opts.scale, seed)?;
        if opts.merge_from.contains(dir) && record.is_none() {
            anyhow::bail!(
                "{}: no run.toml and alignment_timeseries.parquet to merge",
                dir.display()
            );
        }
        let mut used = false;
        for (label, r) in rows {
            if let std::collections::hash_map::Entry::Vacant(e) = done.entry(label) {
                e.insert(r);
                used = true;
            }
        }
        if let Some(p) = record.filter(|_| used) {
            earlier_wall += p.total_wall_seconds + p.resumed_wall_seconds;
        }
    }
    let todo: Vec<String> = exp
        .cases
        .iter()
        .filter(|c| !done.contains_key(&c.label))
        .map(|c| c.label.clone())
        .collect();
    let (mut fresh, threads, total) = if todo.is_empty() {
        (Vec::new(), rayon::current_num_threads(), 0.0)
    } else {
        let sub = RunOptions {
            cases: Some(todo),
            ..opts.clone()
        };
        let kept: Vec<RingCaseResult> = done.values().cloned().collect();
        let (_, results, _, _, threads, total) =
            ring_spreading::run_ring_file(file, root, &sub, &kept)?;
        (results, threads, total)
    };
    let mut resumed = Vec::new();
    let mut results = Vec::new();
    for c in &exp.cases {
        if let Some(k) = fresh.iter().position(|r| r.label == c.label) {
            results.push(fresh.remove(k));
        } else if let Some(r) = done.remove(&c.label) {
            resumed.push(c.label.clone());
            results.push(r);
        }
    }
    let mut record =
        ring_spreading::run_record(file, root, opts, &exp, seed, threads, total, &results)?;
    record.resumed_cases = resumed;
    record.resumed_wall_seconds = earlier_wall;
    record.write(&out)?;
    Ok((exp, results, out))
}

/// The cases of an earlier run in `out` (see [`run_resuming`]), by label, and its record;
/// nothing if `out` holds no run. An earlier run of another file, scale or seed is an error.
fn read_finished(
    file: &Path,
    exp: &RingExperiment,
    out: &Path,
    scale: crate::Scale,
    seed: u64,
) -> anyhow::Result<(HashMap<String, RingCaseResult>, Option<RunRecord>)> {
    let record_path = out.join("run.toml");
    let series_path = out.join("alignment_timeseries.parquet");
    if !record_path.exists() || !series_path.exists() {
        return Ok((HashMap::new(), None));
    }
    let text = std::fs::read_to_string(&record_path)
        .with_context(|| format!("reading {}", record_path.display()))?;
    let record: RunRecord = toml::from_str(&text)
        .with_context(|| format!("{}: not a run record", record_path.display()))?;
    let current = std::fs::read_to_string(file)?;
    if record.experiment_file != current || record.scale != scale || record.seed != seed {
        anyhow::bail!(
            "{}: cannot resume from it: it records a run of another experiment file, scale or \
             seed than {} at scale `{scale:?}` with seed {seed}; run without --resume to start \
             afresh, or give another --out",
            record_path.display(),
            file.display()
        );
    }
    let frame = ParquetReader::new(
        std::fs::File::open(&series_path)
            .with_context(|| format!("opening {}", series_path.display()))?,
    )
    .finish()?;
    let column = |name: &str| -> anyhow::Result<Vec<f64>> {
        Ok(frame
            .column(name)
            .and_then(|c| c.f64().cloned())
            .map_err(|e| anyhow::anyhow!("{}: column `{name}`: {e}", series_path.display()))?
            .iter()
            .map(|v| v.unwrap_or(f64::NAN))
            .collect())
    };
    let labels: Vec<String> = frame
        .column("case")
        .and_then(|c| c.str().cloned())
        .map_err(|e| anyhow::anyhow!("{}: column `case`: {e}", series_path.display()))?
        .iter()
        .map(|s| s.unwrap_or_default().to_owned())
        .collect();
    let (t, p, m, p1, m1) = (
        column("t_yr")?,
        column("prograde_pct")?,
        column("retrograde_pct")?,
        column("prograde_pct_neighbours_only")?,
        column("retrograde_pct_neighbours_only")?,
    );
    let exact = [
        "prograde_pct_exact_count_h",
        "retrograde_pct_exact_count_h",
        "prograde_pct_neighbours_only_exact_count_h",
        "retrograde_pct_neighbours_only_exact_count_h",
    ]
    .map(|name| column(name).ok());
    // The measured fraction is not in the table; the reports do not use it.
    let reading = |prograde_percent, retrograde_percent| Alignments {
        prograde_percent,
        retrograde_percent,
        measured_percent: f64::NAN,
    };
    let mut done = HashMap::new();
    for case in &exp.cases {
        let Some(timing) = record.case.iter().find(|c| c.label == case.label) else {
            continue;
        };
        let rows: Vec<usize> = (0..labels.len())
            .filter(|&k| labels[k] == case.label)
            .collect();
        if rows.is_empty() {
            continue;
        }
        let stats = StepStats {
            substeps: timing.substeps,
            particle_updates: timing.particle_updates,
            point_mass_substeps: timing.point_mass_substeps,
            interactions: timing.interactions,
            av_dissipated: f64::NAN,
            phase_seconds: PhaseSeconds::from_array(timing.phase_seconds),
            untimed_updates: 0,
            step_criteria: timing.step_criteria,
        };
        let mut result = read_back_result(
            exp,
            case,
            rows.iter().map(|&k| t[k]).collect(),
            rows.iter()
                .map(|&k| [reading(p[k], m[k]), reading(p1[k], m1[k])])
                .collect(),
            timing.wall_seconds,
            stats,
        );
        if let [Some(xp), Some(xm), Some(xp1), Some(xm1)] = &exact {
            result.alignments_exact_count_h = rows
                .iter()
                .map(|&k| [reading(xp[k], xm[k]), reading(xp1[k], xm1[k])])
                .collect();
        }
        done.insert(case.label.clone(), result);
    }
    Ok((done, Some(record)))
}

/// One row per case: δA± at the end (both readings), at the start, and the paper's values.
pub fn table3_frame(results: &[RingCaseResult]) -> PolarsResult<DataFrame> {
    let last = |r: &RingCaseResult, k: usize| r.alignments.last().map(|a| a[k]);
    let first = |r: &RingCaseResult, k: usize| r.alignments.first().map(|a| a[k]);
    let col = |name: &str, f: &dyn Fn(&RingCaseResult) -> Option<f64>| -> Column {
        Column::new(name.into(), results.iter().map(f).collect::<Vec<_>>())
    };
    let paper_of = |r: &RingCaseResult| {
        (!r.ours && !r.av_only_where_converging)
            .then(|| paper::table3_alignments(r.alpha, r.pressure, &r.switch))
            .flatten()
    };
    let exact = |r: &RingCaseResult, k: usize| r.alignments_exact_count_h.first().map(|a| a[k]);
    let exact_end = |r: &RingCaseResult, k: usize| r.alignments_exact_count_h.last().map(|a| a[k]);
    let mut columns = ring_spreading::ring_identity_columns(results);
    columns.extend([
        col("alpha", &|r| Some(r.alpha)),
        Column::new(
            "pressure".into(),
            results.iter().map(|r| r.pressure).collect::<Vec<_>>(),
        ),
        Column::new(
            "switch".into(),
            results.iter().map(|r| r.switch.clone()).collect::<Vec<_>>(),
        ),
        col("prograde_pct", &|r| last(r, 0).map(|a| a.prograde_percent)),
        col("retrograde_pct", &|r| {
            last(r, 0).map(|a| a.retrograde_percent)
        }),
        col("prograde_pct_neighbours_only", &|r| {
            last(r, 1).map(|a| a.prograde_percent)
        }),
        col("retrograde_pct_neighbours_only", &|r| {
            last(r, 1).map(|a| a.retrograde_percent)
        }),
        col("initial_prograde_pct", &|r| {
            first(r, 0).map(|a| a.prograde_percent)
        }),
        col("initial_retrograde_pct", &|r| {
            first(r, 0).map(|a| a.retrograde_percent)
        }),
        col("prograde_pct_exact_count_h", &|r| {
            exact_end(r, 0).map(|a| a.prograde_percent)
        }),
        col("retrograde_pct_exact_count_h", &|r| {
            exact_end(r, 0).map(|a| a.retrograde_percent)
        }),
        col("initial_prograde_pct_exact_count_h", &|r| {
            exact(r, 0).map(|a| a.prograde_percent)
        }),
        col("initial_retrograde_pct_exact_count_h", &|r| {
            exact(r, 0).map(|a| a.retrograde_percent)
        }),
        col("paper_prograde_pct", &|r| paper_of(r).map(|p| p.0)),
        col("paper_retrograde_pct", &|r| paper_of(r).map(|p| p.1)),
        col("wall_time_s", &|r| Some(r.wall_seconds)),
    ]);
    DataFrame::new_infer_height(columns)
}

/// The markdown Table 3: ours (both readings) beside the paper's, one row per case (with
/// several realisations: mean ± standard error), the initial baseline under both definitions
/// of h, and the paper's orderings of the excess judged against the scatter.
pub fn table3_markdown(
    exp: &RingExperiment,
    results: &[RingCaseResult],
    scale: crate::Scale,
) -> String {
    use crate::ensemble::{cell, range, values};
    let groups = crate::ensemble::by_case(results);
    let n = groups.iter().map(Vec::len).max().unwrap_or(1);
    let mut s = format!(
        "# {} ({} particles, {} yr, scale `{}`, {} realisation{})\n\n",
        exp.experiment.description,
        exp.ring.particles,
        exp.physics.duration_years,
        scale.name(),
        n,
        if n == 1 { "" } else { "s" }
    );
    let f1 = |v: f64| format!("{v:.1}");
    // Every case of realisation k starts from the same ring: the baseline is the first case's.
    if let Some(g) = groups.first().filter(|g| !g[0].alignments.is_empty()) {
        let (p0, m0) = paper::TABLE3_INITIAL;
        let first = |k: usize, f: fn(&Alignments) -> f64| {
            values(g, |r: &RingCaseResult| {
                r.alignments.first().map_or(f64::NAN, |a| f(&a[k]))
            })
        };
        let exact = |k: usize, f: fn(&Alignments) -> f64| {
            values(g, |r: &RingCaseResult| {
                r.alignments_exact_count_h
                    .first()
                    .map_or(f64::NAN, |a| f(&a[k]))
            })
        };
        let pro = |a: &Alignments| a.prograde_percent;
        let retro = |a: &Alignments| a.retrograde_percent;
        s.push_str(&format!(
            "Initial random ring (paper: {p0} % prograde, {m0} % retrograde):\n\n\
             | h of the measurement | δA+ (particle in its group) | δA− | δA+ (neighbours only) | δA− |\n\
             |---|---|---|---|---|\n\
             | the engine's, from the density (h = η (m/ρ)^½) | {} | {} | {} | {} |\n\
             | exact count: 2h encloses {} neighbours | {} | {} | {} | {} |\n\n",
            cell(&first(0, pro), f1),
            cell(&first(0, retro), f1),
            cell(&first(1, pro), f1),
            cell(&first(1, retro), f1),
            exp.numerics.neighbours.round(),
            cell(&exact(0, pro), f1),
            cell(&exact(0, retro), f1),
            cell(&exact(1, pro), f1),
            cell(&exact(1, retro), f1),
        ));
    }
    s.push_str("| α | pressure | switch | δA+ paper | δA+ ours | δA− paper | δA− ours | excess paper | excess ours | excess range | δA+ / δA− exact-count h | excess exact-count h | δA+ / δA− neighbours only | wall (s) |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for g in &groups {
        let r = g[0];
        if r.alignments.is_empty() {
            continue;
        }
        let last = |k: usize, f: fn(&Alignments) -> f64| {
            values(g, |r: &RingCaseResult| {
                r.alignments.last().map_or(f64::NAN, |a| f(&a[k]))
            })
        };
        let excess = values(g, excess_of);
        let exact_last = |f: fn(&Alignments) -> f64| {
            values(g, |r: &RingCaseResult| {
                r.alignments_exact_count_h
                    .last()
                    .map_or(f64::NAN, |a| f(&a[0]))
            })
        };
        let paper = (!r.ours && !r.av_only_where_converging)
            .then(|| paper::table3_alignments(r.alpha, r.pressure, &r.switch))
            .flatten();
        let show = |v: Option<f64>| v.map_or("— (ours)".to_owned(), |v| format!("{v:.0}"));
        let switch = if r.av_only_where_converging {
            format!("{} (∇·v<0 only)", r.switch)
        } else {
            r.switch.clone()
        };
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        s.push_str(&format!(
            "| {:.1} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} / {} | {} | {:.1} / {:.1} | {:.0} |\n",
            r.alpha,
            if r.pressure { "yes" } else { "no" },
            switch,
            show(paper.map(|p| p.0)),
            cell(&last(0, |a| a.prograde_percent), f1),
            show(paper.map(|p| p.1)),
            cell(&last(0, |a| a.retrograde_percent), f1),
            paper.map_or("—".to_owned(), |p| format!("{:+.0}", p.0 - p.1)),
            cell(&excess, |v| format!("{v:+.1}")),
            range(&excess, |v| format!("{v:+.1}")),
            cell(&exact_last(|a| a.prograde_percent), f1),
            cell(&exact_last(|a| a.retrograde_percent), f1),
            cell(&values(g, excess_exact_count_h), |v| format!("{v:+.1}")),
            mean(&last(1, |a| a.prograde_percent)),
            mean(&last(1, |a| a.retrograde_percent)),
            mean(&values(g, |r: &RingCaseResult| r.wall_seconds)),
        ));
    }
    s.push_str(&format!(
        "\nδA± in % of all particles at the end of the run; a particle's group is the particle \
         and its neighbours within 0.5 h (columns \"ours\") or the neighbours only (last \
         column); cc > 0.5 prograde, cc < −0.5 retrograde. Excess = δA+ − δA−. \"Exact-count \
         h\": the same with 2h the distance to the {}th nearest neighbour instead of the \
         engine's density-based h.",
        exp.numerics.neighbours.round()
    ));
    if n > 1 {
        s.push_str(
            " With several realisations: mean ± standard error, the range the smallest and \
             largest excess; the neighbours-only column and the wall time are means.",
        );
    }
    s.push('\n');
    s.push_str(&crate::ensemble::orderings_markdown(
        results,
        paper::TABLE3_ORDERINGS,
        &[
            ("excess δA+ − δA− (points)", &excess_of),
            ("excess, exact-count h", &excess_exact_count_h),
        ],
        |v| format!("{v:.1}"),
    ));
    s
}

/// δA+ − δA− at the end of a run with h from the exact neighbour count (particle in its
/// group), NaN without that measurement.
fn excess_exact_count_h(r: &RingCaseResult) -> f64 {
    r.alignments_exact_count_h.last().map_or(f64::NAN, |a| {
        a[0].prograde_percent - a[0].retrograde_percent
    })
}

/// δA+ − δA− at the end of a run (particle in its group), NaN without measurements.
fn excess_of(r: &RingCaseResult) -> f64 {
    r.alignments.last().map_or(f64::NAN, |a| {
        a[0].prograde_percent - a[0].retrograde_percent
    })
}

/// Runs a Table 3 (`alignments`) experiment and writes table3.{csv,parquet,md}, the
/// alignment time series and the excess-against-time figure.
pub fn repro(file: &Path, root: &Path, opts: &RunOptions) -> anyhow::Result<String> {
    let (exp, results, out) = if opts.resume {
        run_resuming(file, root, opts)?
    } else {
        run(file, root, opts)?
    };
    let name = &exp.experiment.name;
    crate::report::write_frame(&mut table3_frame(&results)?, &out, name)?;
    crate::report::write_frame(
        &mut ring_spreading::alignment_time_series(&results)?,
        &out,
        "alignment_timeseries",
    )?;
    ring_spreading::plots::alignment_excess(&results, &out.join("excess_vs_time"))?;
    let md = table3_markdown(&exp, &results, opts.scale);
    let md = crate::report::dash_undefined(&md);
    std::fs::write(out.join(format!("{name}.md")), &md)?;
    Ok(md)
}

/// Draws the alignment map of Fig. 3: every particle in the window as a faint dot, prograde
/// groups as red crosses, retrograde as black circles (also `analyse`'s alignment figure).
pub(crate) fn map_on<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    window: &ring_spreading::MapWindow,
    points: &[(f64, f64, Option<f64>)],
    threshold: f64,
    title: &str,
) -> Result<(), Box<dyn std::error::Error>>
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(window.x[0]..window.x[1], window.y[0]..window.y[1])?;
    chart
        .configure_mesh()
        .x_desc("x (au)")
        .y_desc("y (au)")
        .label_style(("sans-serif", 13))
        .draw()?;
    let grey = RGBColor(190, 190, 190);
    chart.draw_series(
        points
            .iter()
            .map(|&(x, y, _)| Circle::new((x, y), 1, grey.filled())),
    )?;
    chart
        .draw_series(
            points
                .iter()
                .filter(|p| p.2.is_some_and(|c| c > threshold))
                .map(|&(x, y, _)| Cross::new((x, y), 3, RED.stroke_width(1))),
        )?
        .label("prograde (cc > 0.5)")
        .legend(|(x, y)| Cross::new((x, y), 4, RED.stroke_width(1)));
    chart
        .draw_series(
            points
                .iter()
                .filter(|p| p.2.is_some_and(|c| c < -threshold))
                .map(|&(x, y, _)| Circle::new((x, y), 3, BLACK.stroke_width(1))),
        )?
        .label("retrograde (cc < −0.5)")
        .legend(|(x, y)| Circle::new((x, y), 4, BLACK.stroke_width(1)));
    crate::plots::legend(&mut chart, SeriesLabelPosition::UpperRight, 13)?;
    Ok(())
}

/// Runs a Figure 3 (`alignment_map`) experiment: its one case, then the map of its final
/// state (the particle counted in its group), `fig3.{png,svg}` and `fig3.md` with the counts.
pub fn repro_map(file: &Path, root: &Path, opts: &RunOptions) -> anyhow::Result<String> {
    let (exp, results, out) = run(file, root, opts)?;
    let (Some(window), Some(settings), Some(r)) = (&exp.figure, &exp.alignments, results.first())
    else {
        anyhow::bail!(
            "{}: an alignment map needs [figure], [alignments] and one [[case]]",
            file.display()
        );
    };
    let prm = AlignmentParams {
        radius_factor: settings.radius_factor,
        threshold: settings.threshold,
        membership: Membership::IncludeSelf,
    };
    let cc = alignment::coefficients(
        &r.final_position,
        &r.final_smoothing_length,
        r.rotation_sense,
        &prm,
    );
    let inside = |x: &sph_core::Vector<2>| {
        x[0] >= window.x[0] && x[0] <= window.x[1] && x[1] >= window.y[0] && x[1] <= window.y[1]
    };
    let points: Vec<(f64, f64, Option<f64>)> = r
        .final_position
        .iter()
        .zip(&cc)
        .filter(|(x, _)| inside(x))
        .map(|(x, c)| (x[0], x[1], *c))
        .collect();
    let whole = measure_alignments(
        settings,
        &r.final_position,
        &r.final_smoothing_length,
        r.rotation_sense,
    );
    let n_win = points.len().max(1) as f64;
    let pct = |f: &dyn Fn(f64) -> bool| {
        100.0 * points.iter().filter(|p| p.2.is_some_and(f)).count() as f64 / n_win
    };
    let (win_pro, win_retro) = (pct(&|c| c > prm.threshold), pct(&|c| c < -prm.threshold));
    let title = format!(
        "{} after {} yr: {:.0} % prograde, {:.0} % retrograde (window)",
        r.label, exp.physics.duration_years, win_pro, win_retro
    );
    crate::plots::register_font();
    let stem = out.join(&exp.experiment.name);
    crate::plots::png_and_svg(
        &stem,
        (800, 800),
        &|a| map_on(&a, window, &points, prm.threshold, &title),
        &|a| map_on(&a, window, &points, prm.threshold, &title),
    )?;
    let md = format!(
        "# Figure 3: alignments in a portion of the ring ({} particles, {} yr, case `{}`, scale `{}`)\n\n\
         | where | particles | δA+ (%) | δA− (%) | excess |\n|---|---|---|---|---|\n\
         | window x ∈ [{}, {}], y ∈ [{}, {}] au | {} | {:.1} | {:.1} | {:+.1} |\n\
         | whole ring, particle in its group | {} | {:.1} | {:.1} | {:+.1} |\n\
         | whole ring, neighbours only | {} | {:.1} | {:.1} | {:+.1} |\n\n\
         The paper's Fig. 3 disc: 24 % prograde, 10 % retrograde (Sect. 6.2).\n",
        exp.ring.particles,
        exp.physics.duration_years,
        r.label,
        match opts.scale {
            crate::Scale::Ci => "ci",
            crate::Scale::Paper => "paper",
        },
        window.x[0],
        window.x[1],
        window.y[0],
        window.y[1],
        points.len(),
        win_pro,
        win_retro,
        win_pro - win_retro,
        r.final_position.len(),
        whole[0].prograde_percent,
        whole[0].retrograde_percent,
        whole[0].prograde_percent - whole[0].retrograde_percent,
        r.final_position.len(),
        whole[1].prograde_percent,
        whole[1].retrograde_percent,
        whole[1].prograde_percent - whole[1].retrograde_percent,
    );
    let md = crate::report::dash_undefined(&md);
    std::fs::write(out.join(format!("{}.md", exp.experiment.name)), &md)?;
    Ok(md)
}
