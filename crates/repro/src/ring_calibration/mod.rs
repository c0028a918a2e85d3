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
//!
//! By idea: [`file`](mod@file) the experiment file, [`run`] one case's evolution and its ν,
//! [`tables`] the frames and the markdown, `figure` s²(t); this module runs a file's cases and
//! writes the folder.

use crate::runner::{self, Progress, RunOptions};
use anyhow::Context;
use std::path::Path;

mod figure;
pub mod file;
pub mod run;
pub mod tables;

use figure::series_on;
pub use file::*;
pub use run::*;
pub use tables::*;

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
    let md = crate::report::dash_undefined(&md);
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
