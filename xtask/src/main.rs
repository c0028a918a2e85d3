//! `cargo xtask`: the project's command line.
//!
//! - `cargo xtask list`: every experiment file with its one-line description;
//! - `cargo xtask check [NAME|FILE]...`: parse and validate experiment files (all when none
//!   is named) without running them;
//! - `cargo xtask repro NAME...|all [--scale ci|paper] [--threads N] [--seed S] [--out DIR]
//!   [--case LABEL]... [--resume [--merge DIR]...]`;
//! - `cargo xtask bench [--threads N] [--repeat N]`: engine throughput;
//! - `cargo xtask profile SNAPSHOT --r-min A --r-max B --bins N`: Σ(R) of a snapshot, CSV;
//! - `cargo xtask progress NAME PART... --out DIR`: the maps and gap numbers of a running
//!   planet-disc part's snapshots;
//! - `cargo xtask analyse FILE... [--out DIR]`: the paper's diagnostics on a Phantom dump or
//!   one of our snapshots;
//! - `cargo xtask slurm NAME... [--submit]`: a SLURM job array per experiment and its merge.

mod bench;
mod slurm;

use anyhow::{Context, bail};
use clap::{Parser, Subcommand};
use repro::Scale;
use repro::runner::RunOptions;
use std::path::{Path, PathBuf};

#[derive(Parser)]
#[command(
    name = "xtask",
    about = "Reproduce Cartwright & Stamatellos (2010) and benchmark the engine"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// List the experiment files.
    List,
    /// Parse and validate experiment files without running them (every file in experiments/
    /// when none is named); exits non-zero naming the file, the key, the value and the
    /// allowed range.
    Check {
        /// Experiment names (file stems in experiments/) or paths to .toml files.
        names: Vec<String>,
    },
    /// Run an experiment (or `all`) and write its tables and figures.
    Repro {
        /// Experiment names (file stems in experiments/), paths to .toml files, or `all`. Several names run in
        /// one process and share runs (a case already run is not run again).
        #[arg(required = true)]
        names: Vec<String>,
        /// `paper` (default) or `ci`.
        #[arg(long, default_value = "paper")]
        scale: Scale,
        /// Worker threads (default: all cores), 1 to 1024.
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=repro::validate::MAX_THREADS as i64))]
        threads: Option<u32>,
        /// Replace the experiment file's seed.
        #[arg(long)]
        seed: Option<u64>,
        /// Run every case with this many independent initial states drawn from the seed
        /// (replaces `[experiment] seeds`), 1 to 1000; realisation k of a case is labelled
        /// `LABEL #k`. Tables 2 and 3 and the planet disc (fig5 and its reduced files).
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=repro::config::MAX_SEEDS as i64))]
        seeds: Option<u32>,
        /// Output directory (default results/NAME).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Run only the case with this label (repeat for several). For the kinds with cases:
        /// the ring kinds (table2, table3, fig3), the planet disc (fig5 and its reduced
        /// files) and the Keplerian ring; the other kinds run as one.
        #[arg(long = "case")]
        cases: Vec<String>,
        /// Continue an earlier run in the output directory: from the last checkpoints
        /// (fig5), or keeping the rows already in the table (table3).
        #[arg(long)]
        resume: bool,
        /// Take the results of parts run elsewhere (each a folder written by `repro` for some
        /// of the cases, same file, scale, seed and build): their cases are not run again
        /// (repeat for several; `cargo xtask slurm` writes a job array that uses it).
        #[arg(long = "merge")]
        merge_from: Vec<PathBuf>,
        /// The planet disc (fig5 and its reduced files): stop each case at the first sample
        /// at or after this time (years), with a checkpoint that `--resume` continues; e.g.
        /// the evolved disc of `cargo xtask bench --case planet2d-evolved`.
        #[arg(long)]
        stop_at_years: Option<f64>,
    },
    /// Write SLURM scripts that run an experiment's cases as a job array and merge them into
    /// one folder (`--submit` also submits them).
    Slurm(slurm::SlurmOptions),
    /// The surface-density profile Σ(R) of a 2D particle snapshot (Parquet with x, y, m),
    /// as the experiments compute it: the mass in each of `bins` equal annuli over its area.
    /// Prints CSV: r_inner, r_outer (au), sigma (M_sun/au²).
    Profile {
        snapshot: PathBuf,
        /// Inner edge of the first annulus (au), ≥ 0.
        #[arg(long)]
        r_min: f64,
        /// Outer edge of the last annulus (au), > r_min.
        #[arg(long)]
        r_max: f64,
        /// Number of annuli, 1 to 100000.
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=100_000))]
        bins: u32,
    },
    /// Figure 5 as its runs go: the Σ maps, profiles and gap numbers of every snapshot that
    /// the running parts of a `planet_disc` experiment have written (`PART/snapshots/`),
    /// case beside case at each time on one colour scale, into --out.
    Progress {
        /// The experiment (a file stem in experiments/ or a path to a .toml file).
        name: String,
        /// The parts' output folders (each a `repro --out`).
        #[arg(required = true)]
        parts: Vec<PathBuf>,
        /// Output directory, e.g. results/fig5/progress.
        #[arg(long)]
        out: PathBuf,
        /// The parts' scale: `paper` (default) or `ci`.
        #[arg(long, default_value = "paper")]
        scale: Scale,
        /// The parts' seed, if not the file's.
        #[arg(long)]
        seed: Option<u64>,
    },
    /// The paper's diagnostics on snapshots of any SPH code: Phantom dumps (full or small)
    /// and our Parquet snapshots. Per file: Σ(R), h and ρ solved again beside the file's h,
    /// B and NK per particle with Table 1's statistics, the alignment fractions δA± of Table
    /// 3, as `<stem>.md`, `<stem>_profile.csv`, `<stem>_particles.parquet` and the figures
    /// `<stem>_balsara` (Fig. 1) and `<stem>_alignments` (Fig. 3), in --out.
    Analyse {
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Output directory (default target/analyse).
        #[arg(long, default_value = "target/analyse")]
        out: PathBuf,
        /// Inner edge of Σ(R)'s first annulus (au), ≥ 0 (default: the smallest radius).
        #[arg(long, requires = "r_max")]
        r_min: Option<f64>,
        /// Outer edge of the last annulus (au), > r_min (default: the largest radius).
        #[arg(long, requires = "r_min")]
        r_max: Option<f64>,
        /// Number of annuli, 1 to 100000.
        #[arg(long, default_value_t = 32, value_parser = clap::value_parser!(u32).range(1..=100_000))]
        bins: u32,
        /// Measure only what positions and h give (Σ, h, δA±): for Phantom's small dumps,
        /// which hold no velocities.
        #[arg(long)]
        positions_only: bool,
        /// Worker threads (default: all cores), 1 to 1024.
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=repro::validate::MAX_THREADS as i64))]
        threads: Option<u32>,
    },
    /// Measure particle updates and neighbour interactions per second.
    Bench {
        /// Worker threads (default: all cores), 1 to 1024.
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=repro::validate::MAX_THREADS as i64))]
        threads: Option<u32>,
        /// Fewer particles and steps, for a quick check.
        #[arg(long)]
        quick: bool,
        /// Run one case only (default: every case).
        #[arg(long, value_enum)]
        case: Option<bench::Case>,
        /// Run each case this many times and report the median (this machine's speed
        /// varies by a third between runs).
        #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=100))]
        repeat: u32,
        /// With `--case ring2d`: run the ring with this AV method (a switch kind of the
        /// experiment files, with its default parameters) instead of none, to compare the
        /// cost per update of the methods.
        #[arg(long)]
        switch: Option<String>,
        /// Where the point masses' pull is integrated (default: substepped, RESPA, the
        /// engine's default; in-step: the scheme before substepping).
        #[arg(long, value_enum, default_value_t = bench::Forces::Substepped)]
        point_mass_forces: bench::Forces,
        /// The Courant condition's signal speed (default: phantom, ≈ c; monaghan, ≈ 2c).
        #[arg(long, value_enum, default_value_t = bench::Signal::Phantom)]
        courant_signal: bench::Signal,
    },
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives in the workspace")
        .to_owned()
}

fn experiment_files(root: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let dir = root.join("experiments");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    Ok(files)
}

/// The experiment files that names (stems in experiments/, paths to .toml files, or `all`)
/// stand for.
fn resolve(root: &Path, names: &[String]) -> anyhow::Result<Vec<PathBuf>> {
    if names.iter().any(|n| n == "all") {
        return experiment_files(root);
    }
    let mut files = Vec::new();
    for name in names {
        // A path to a .toml file runs that file (your own experiment): as given, or under
        // the project root, or in experiments/; a bare name is a file stem in experiments/.
        let candidates = if name.ends_with(".toml") {
            vec![
                PathBuf::from(name),
                root.join(name),
                root.join("experiments").join(name),
            ]
        } else {
            vec![root.join("experiments").join(format!("{name}.toml"))]
        };
        let Some(file) = candidates.into_iter().find(|f| f.is_file()) else {
            let known: Vec<String> = experiment_files(root)?
                .iter()
                .filter_map(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
                .collect();
            let stem = name
                .trim_end_matches(".toml")
                .rsplit('/')
                .next()
                .unwrap_or(name);
            let nearest = known
                .iter()
                .min_by_key(|k| edit_distance(k, stem))
                .filter(|k| edit_distance(k, stem) <= 3)
                .map(|k| format!(" (did you mean `{k}`?)"))
                .unwrap_or_default();
            bail!(
                "no experiment `{name}`{nearest}: known are {}",
                known.join(", ")
            );
        };
        files.push(file);
    }
    Ok(files)
}

/// Levenshtein distance (insertions, deletions, substitutions), for "did you mean".
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut previous = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let substitute = previous + usize::from(ca != cb);
            previous = row[j + 1];
            row[j + 1] = substitute.min(row[j] + 1).min(row[j + 1] + 1);
        }
    }
    row[b.len()]
}

fn run_one(file: &Path, root: &Path, opts: &RunOptions) -> anyhow::Result<()> {
    let meta = repro::config::read_meta(file)?;
    if opts.seeds.is_some_and(|n| n > 1)
        && !repro::config::ENSEMBLE_KINDS.contains(&meta.kind.as_str())
    {
        bail!(
            "{}: --seeds: kind `{}` runs one realisation; ensembles are run by the kinds {:?}",
            file.display(),
            meta.kind,
            repro::config::ENSEMBLE_KINDS
        );
    }
    if let Some(years) = opts.stop_at_years {
        if meta.kind != "planet_disc" {
            bail!(
                "{}: --stop-at-years: kind `{}` runs to its end; the planet disc stops early",
                file.display(),
                meta.kind
            );
        }
        if !(years.is_finite() && years > 0.0) {
            bail!(
                "{}: --stop-at-years {years}: allowed a finite time > 0 years",
                file.display()
            );
        }
    }
    // A run is not lost at its end to an output folder it cannot write.
    let out = opts.output_dir(root, &meta.name);
    repro::validate::writable_dir(&out)?;
    // The kinds without cases run as one part: --merge takes its files.
    let one_part = matches!(
        meta.kind.as_str(),
        "switch_values"
            | "switch_map"
            | "b_periodicity"
            | "cross_code_ring"
            | "viscosity_calibration"
    );
    if one_part && !opts.merge_from.is_empty() {
        let md = match meta.kind.as_str() {
            "switch_values" => Some(format!("{}.md", meta.name)),
            "b_periodicity" => Some("periods.md".to_owned()),
            "cross_code_ring" | "viscosity_calibration" => Some(format!("{}.md", meta.name)),
            _ => None,
        };
        let seed = opts.seed.unwrap_or(meta.seed);
        println!(
            "{}",
            repro::merge::merge_whole(file, &out, opts, seed, md.as_deref())?
        );
        return Ok(());
    }
    let md = match meta.kind.as_str() {
        "ring_spreading" => repro::ring_spreading::repro_ring(file, root, opts)?.markdown,
        "switch_values" => repro::switch_values::repro(file, root, opts)?.0,
        "switch_map" => repro::switch_values::map::repro(file, root, opts)?,
        "alignments" => repro::alignments::repro(file, root, opts)?,
        "b_periodicity" => repro::periodicity::repro(file, root, opts)?.0,
        "planet_disc" => repro::planet_disc::repro(file, root, opts)?.0,
        "alignment_map" => repro::alignments::repro_map(file, root, opts)?,
        "resolution_study" => repro::resolution::repro(file, root, opts)?,
        "keplerian_ring" => repro::keplerian_ring::repro(file, root, opts)?.0,
        "cross_code_ring" => repro::cross_code::repro(file, root, opts)?.0,
        "viscosity_calibration" => repro::ring_calibration::repro(file, root, opts)?.0,
        other => bail!(
            "{}: experiment kind `{other}` has no runner yet",
            file.display()
        ),
    };
    println!("{md}");
    Ok(())
}

/// Errors print as one message (with its causes), never with a backtrace: they are about
/// the input or the machine, not bugs. A panic is a bug and keeps Rust's report. Ctrl-C's
/// stop exits with 130, the shell's code for an interrupt.
fn main() -> std::process::ExitCode {
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) if e.downcast_ref::<repro::planet_disc::StoppedAt>().is_some() => {
            println!("{e}");
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            if e.downcast_ref::<repro::runner::Stopped>().is_some() {
                std::process::ExitCode::from(130)
            } else {
                std::process::ExitCode::FAILURE
            }
        }
    }
}

fn run() -> anyhow::Result<()> {
    let cli = Cli::parse();
    let root = root();
    match cli.command {
        Command::List => {
            let metas = experiment_files(&root)?
                .iter()
                .map(|f| repro::config::read_meta(f))
                .collect::<Result<Vec<_>, _>>()?;
            let name_width = metas
                .iter()
                .map(|m| m.name.chars().count())
                .max()
                .unwrap_or(0);
            let kind_width = metas.iter().map(|m| m.kind.len()).max().unwrap_or(0);
            for m in &metas {
                println!(
                    "{:<name_width$}  {:<kind_width$}  {}",
                    m.name, m.kind, m.description
                );
            }
        }
        Command::Check { names } => {
            let files = if names.is_empty() {
                experiment_files(&root)?
            } else {
                resolve(&root, &names)?
            };
            for f in &files {
                let c = repro::kinds::check_file(f)?;
                let realisations = if c.seeds > 1 {
                    format!(" × {} realisations", c.seeds)
                } else {
                    String::new()
                };
                let cases = c
                    .cases
                    .map(|l| format!("{} case(s){realisations}", l.len()))
                    .unwrap_or_default();
                println!(
                    "ok  {:<40} {:<12} {:<16} {cases}",
                    f.display(),
                    c.name,
                    c.kind
                );
            }
        }
        Command::Repro {
            names,
            scale,
            threads,
            seed,
            seeds,
            out,
            cases,
            resume,
            merge_from,
            stop_at_years,
        } => {
            // Ctrl-C: runs stop at their next block; what is complete is written and the
            // final message says what (a second Ctrl-C ends the process at once).
            ctrlc::set_handler(|| {
                if repro::runner::stop_requested() {
                    eprintln!("\nsecond Ctrl-C: ending now, without writing anything more");
                    std::process::exit(130);
                }
                eprintln!("\nstopping at the next block boundary...");
                repro::runner::request_stop();
            })
            .context("installing the Ctrl-C handler")?;
            let opts = RunOptions {
                scale,
                threads: threads.map(|t| t as usize),
                seed,
                seeds: seeds.map(|n| n as usize),
                out,
                progress: true,
                cases: (!cases.is_empty()).then_some(cases),
                cache: Default::default(),
                resume,
                merge_from,
                stop_at_years,
            };
            let files = resolve(&root, &names)?;
            // Every file is checked before anything runs.
            for f in &files {
                repro::kinds::check_file(f)?;
            }
            for f in &files {
                // With several experiments, --out DIR holds one folder per experiment.
                let mut opts = opts.clone();
                if files.len() > 1
                    && let (Some(out), Some(stem)) = (&opts.out, f.file_stem())
                {
                    opts.out = Some(out.join(stem));
                }
                run_one(f, &root, &opts)?;
                if repro::runner::stop_requested() {
                    // Ctrl-C came after this experiment's last block: it is complete.
                    let rest = files.len() - 1 - files.iter().position(|g| g == f).unwrap_or(0);
                    return Err(repro::runner::Stopped(format!(
                        "{} had run its last block and was written completely; {rest} experiment(s) after it not run",
                        f.display()
                    ))
                    .into());
                }
            }
        }
        Command::Slurm(options) => {
            let files = resolve(&root, &options.names)?;
            slurm::write(&root, &files, &options)?;
        }
        Command::Profile {
            snapshot,
            r_min,
            r_max,
            bins,
        } => {
            if !(r_min.is_finite() && r_max.is_finite() && r_min >= 0.0 && r_min < r_max) {
                bail!("--r-min {r_min} --r-max {r_max}: allowed 0 ≤ r_min < r_max, both finite");
            }
            let (position, mass) = repro::snapshot::read_positions_and_masses(&snapshot)?;
            let p = diagnostics::profile::surface_density(
                &position,
                &mass,
                r_min,
                r_max,
                bins as usize,
            );
            println!("r_inner,r_outer,sigma");
            for (k, s) in p.sigma.iter().enumerate() {
                println!("{:e},{:e},{:e}", p.edges[k], p.edges[k + 1], s);
            }
        }
        Command::Progress {
            name,
            parts,
            out,
            scale,
            seed,
        } => {
            let file = &resolve(&root, std::slice::from_ref(&name))?[0];
            let meta = repro::config::read_meta(file)?;
            if meta.kind != "planet_disc" {
                bail!(
                    "{}: progress draws the snapshots of kind `planet_disc`, not `{}`",
                    file.display(),
                    meta.kind
                );
            }
            let text = std::fs::read_to_string(file)
                .with_context(|| format!("reading {}", file.display()))?;
            let exp = repro::planet_disc::PlanetExperiment::parse(&text, file)?.at_scale(scale);
            let seed = seed.unwrap_or(exp.experiment.seed);
            repro::validate::writable_dir(&out)?;
            let md = repro::planet_disc::progress::progress(&exp, seed, &parts, &out)?;
            std::fs::write(out.join("progress.md"), &md)?;
            println!("{md}");
        }
        Command::Analyse {
            files,
            out,
            r_min,
            r_max,
            bins,
            positions_only,
            threads,
        } => {
            let radii = match (r_min, r_max) {
                (Some(a), Some(b)) => {
                    if !(a.is_finite() && b.is_finite() && a >= 0.0 && a < b) {
                        bail!("--r-min {a} --r-max {b}: allowed 0 ≤ r_min < r_max, both finite");
                    }
                    Some((a, b))
                }
                _ => None,
            };
            let opts = repro::analyse::AnalyseOptions {
                radii,
                bins: bins as usize,
                positions_only,
                out,
                progress: std::io::IsTerminal::is_terminal(&std::io::stderr()),
            };
            for f in &files {
                let done = repro::runner::with_threads(threads.map(|t| t as usize), || {
                    repro::analyse::analyse_file(f, &opts)
                })??;
                println!(
                    "{}: {} particles ({}D) → {}",
                    f.display(),
                    done.particles,
                    done.dimensions,
                    done.summary.display()
                );
            }
        }
        Command::Bench {
            threads,
            quick,
            case,
            repeat,
            switch,
            point_mass_forces,
            courant_signal,
        } => {
            let switch = switch.map(|k| bench::switch_of_kind(&k)).transpose()?;
            bench::run(
                threads.map(|t| t as usize),
                bench::Options {
                    quick,
                    compare: false,
                    scheme: bench::Scheme {
                        forces: point_mass_forces.into(),
                        signal: courant_signal.into(),
                    },
                },
                case,
                repeat as usize,
                switch,
            )?
        }
    }
    Ok(())
}
