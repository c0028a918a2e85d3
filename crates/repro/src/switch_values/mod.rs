//! Switch values on a Keplerian disc (Sects. 2, 3 and 7; Table 1): the Balsara factor B, the
//! Keplerian indicator NK and the Cullen-Dehnen α_loc measured on the random ring, on the ring
//! after it has settled under pressure and AV, and inside and outside a convergence zone.
//!
//! By idea: [`file`](mod@file) the experiment file, [`measure`](mod@measure) the switch values of one
//! snapshot, [`run`](mod@run) the settling and the sweeps, [`tables`] the frames and the markdown; this
//! module runs a file and writes the folder. [`map`] is the kind `switch_map` (Figs. 1 and 4):
//! the same measures on a map of the ring.

pub mod file;
pub mod map;
pub mod measure;
pub mod run;
pub mod tables;

pub use file::*;
pub use measure::*;
pub use run::*;
pub use tables::*;

/// Runs a `switch_values` experiment file and writes its outputs.
pub fn repro(
    file: &std::path::Path,
    root: &std::path::Path,
    opts: &crate::runner::RunOptions,
) -> anyhow::Result<(String, SwitchValuesResult)> {
    use anyhow::Context;
    let text =
        std::fs::read_to_string(file).with_context(|| format!("reading {}", file.display()))?;
    let exp = parse(&text, file)?.at_scale(opts.scale);
    let seed = opts.seed.unwrap_or(exp.experiment.seed);
    let out = opts.output_dir(root, &exp.experiment.name);
    std::fs::create_dir_all(&out)?;
    let progress = crate::runner::Progress::new(opts.progress);
    let start = std::time::Instant::now();
    let (res, threads) = crate::runner::with_threads(opts.threads, || {
        (run(&exp, seed, &progress), rayon::current_num_threads())
    })?;
    let res = res?;
    let total = start.elapsed().as_secs_f64();
    let mut frame = polars::prelude::DataFrame::new_infer_height(summary_columns(&res.regions))?;
    crate::report::write_frame(&mut frame, &out, &exp.experiment.name)?;
    let mut rob = robustness_frame(&res.robustness)?;
    crate::report::write_frame(&mut rob, &out, "robustness")?;
    for (name, snap) in &res.snapshots {
        snap.write(&out.join("snapshots").join(format!("{name}.parquet")))?;
    }
    let md = markdown(&exp, &res, opts.scale);
    let md = crate::report::dash_undefined(&md);
    std::fs::write(out.join(format!("{}.md", exp.experiment.name)), &md)?;
    let record = toml::toml! {
        experiment = (exp.experiment.name.clone())
        seed = (seed as i64)
        threads = (threads as i64)
        git_commit = (crate::runner::git_commit())
        scale = (opts.scale.name())
        total_wall_seconds = total
        settle_wall_seconds = (res.settle_wall_seconds)
        settle_accreted_particles = (res.settle_accreted as i64)
        experiment_file = text
    };
    std::fs::write(out.join("run.toml"), toml::to_string(&record)?)?;
    Ok((md, res))
}
