//! A cross-code ring, kind `cross_code_ring`: another code's initial condition evolved by
//! our 3D engine and set beside that code's own evolution of it.
//!
//! The particles (positions, velocities, masses, h) come from a Phantom dump
//! ([`crate::readers::phantom_dump`], converted to our units), the sound speed from its equation of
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
//!
//! By idea: [`file`](mod@file) the experiment file, [`run`](mod@run) one case and the measures,
//! [`tables`] the frames and the markdown, `figure` Σ(R); this module runs a file and writes
//! the folder.

use crate::readers::phantom_dump::PhantomDump;
use crate::runner::{self, Progress, RunOptions};
use anyhow::Context;
use std::path::Path;

mod figure;
pub mod file;
pub mod run;
pub mod tables;
pub mod terms;

use figure::profiles_on;
pub use file::*;
pub use run::*;
pub use tables::*;
pub use terms::*;

pub fn repro(
    file: &Path,
    root: &Path,
    opts: &RunOptions,
) -> anyhow::Result<(String, Vec<CrossResult>, Vec<TermComparison>)> {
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
                    &progress.bar(
                        &c.label,
                        c.samples(&exp.numerics) as u64
                            * (1 + u64::from(exp.numerics.halved_steps)),
                    ),
                )
            })
            .collect();
        let terms = term_comparisons(&exp, &project, &initial);
        ((results, terms), rayon::current_num_threads())
    })?;
    let (results, terms) = (results.0?, results.1?);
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
    crate::report::write_frame(
        &mut comparison_frame(&start_state, &results)?,
        &out,
        "comparison",
    )?;
    if !terms.is_empty() {
        crate::report::write_frame(&mut terms_frame(&terms)?, &out, "terms")?;
    }
    let mut md = markdown(&exp, &start_state, &results, opts.scale);
    md.push('\n');
    md.push_str(&comparison_markdown(&start_state, &results));
    if !terms.is_empty() {
        md.push('\n');
        md.push_str(&terms_markdown(&terms));
    }
    let md = crate::report::dash_undefined(&md);
    std::fs::write(out.join(format!("{}.md", exp.experiment.name)), &md)?;
    crate::plots::register_font();
    crate::plots::png_and_svg(
        &out.join("sigma"),
        figure::size(&results),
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
    Ok((md, results, terms))
}
