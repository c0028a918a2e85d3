//! `cargo xtask slurm`: an experiment's cases as a SLURM job array, and a merge job that
//! waits for it.
//!
//! For each experiment three plain files are written: `<name>.array.sbatch` (one task per
//! case, each running `cargo xtask repro NAME --case LABEL --resume` into its own part
//! folder `<out>/parts/<task>`; `--requeue`, and SIGINT five minutes before the time limit,
//! which stops the task through the Ctrl-C path: a planet-disc task writes its checkpoint
//! and continues from it when requeued, a ring task keeps nothing of an unfinished case),
//! `<name>.merge.sbatch` (`cargo xtask repro NAME --merge <each part>` into `<out>`), and
//! `<name>.submit.sh` (builds once, submits the array, then the merge with
//! `--dependency=afterok`). Kinds without cases are an array of one task.

use anyhow::{Context, bail};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What the command line asked for.
#[derive(clap::Args)]
pub struct SlurmOptions {
    /// Experiment names (file stems in experiments/) or paths to .toml files.
    #[arg(required = true)]
    pub names: Vec<String>,
    #[arg(long, default_value = "paper")]
    pub scale: repro::Scale,
    #[arg(long)]
    pub seed: Option<u64>,
    /// Realisations of each case (replaces `[experiment] seeds`); each is a task of its own.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=repro::config::MAX_SEEDS as i64))]
    pub seeds: Option<u32>,
    #[arg(long)]
    pub partition: Option<String>,
    /// Each task's time limit, HH:MM:SS.
    #[arg(long, default_value = "24:00:00")]
    pub time: String,
    /// Threads per task, 1 to 1024.
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..=repro::validate::MAX_THREADS as i64))]
    pub cpus_per_task: u32,
    /// The merged results (default results/NAME); parts go to <out>/parts/<task>.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Where the scripts are written (default <out>/slurm).
    #[arg(long)]
    pub script_dir: Option<PathBuf>,
    /// Submit with sbatch after writing.
    #[arg(long)]
    pub submit: bool,
}

/// A word for bash, in single quotes.
fn quoted(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

fn check_time(t: &str) -> anyhow::Result<()> {
    let parts: Vec<&str> = t.split(':').collect();
    let ok = parts.len() == 3
        && parts
            .iter()
            .all(|p| !p.is_empty() && p.chars().all(|c| c.is_ascii_digit()))
        && parts[1].parse::<u32>().is_ok_and(|m| m < 60)
        && parts[2].parse::<u32>().is_ok_and(|s| s < 60);
    if !ok {
        bail!("--time {t}: allowed HH:MM:SS (minutes and seconds below 60)");
    }
    Ok(())
}

fn absolute(p: &Path) -> anyhow::Result<PathBuf> {
    Ok(if p.is_absolute() {
        p.to_owned()
    } else {
        std::env::current_dir()?.join(p)
    })
}

/// Writes the scripts for every file and, with `submit`, submits them. Returns the paths of
/// the submit scripts.
pub fn write(root: &Path, files: &[PathBuf], o: &SlurmOptions) -> anyhow::Result<Vec<PathBuf>> {
    check_time(&o.time)?;
    if let Some(p) = &o.partition
        && (p.is_empty()
            || !p
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c)))
    {
        bail!("--partition {p:?}: allowed a partition name (letters, digits, _ - .)");
    }
    let mut submits = Vec::new();
    for file in files {
        let text =
            std::fs::read_to_string(file).with_context(|| format!("reading {}", file.display()))?;
        let checked = repro::kinds::check_text(&text, file)?;
        let seeds = o.seeds.map_or(checked.seeds, |n| n as usize);
        if seeds > 1 && !repro::config::ENSEMBLE_KINDS.contains(&checked.kind.as_str()) {
            bail!(
                "{}: --seeds: kind `{}` runs one realisation",
                file.display(),
                checked.kind
            );
        }
        // One task per realisation of each case. The cross-code ring (under a minute on one
        // core) and the viscosity calibration (whose cases are measured against its α = 0
        // run) run as one task, which their merge takes whole.
        let cases = checked.cases.filter(|_| {
            !matches!(
                checked.kind.as_str(),
                "cross_code_ring" | "viscosity_calibration"
            )
        });
        let labels = cases.map(|labels| {
            labels
                .iter()
                .flat_map(|l| {
                    (0..seeds).map(move |k| repro::config::realisation_label(l, k, seeds))
                })
                .collect::<Vec<_>>()
        });
        let mut out = match &o.out {
            Some(dir) if files.len() > 1 => dir.join(&checked.name),
            Some(dir) => dir.clone(),
            None => root.join("results").join(&checked.name),
        };
        out = absolute(&out)?;
        let scripts = absolute(&o.script_dir.clone().unwrap_or_else(|| out.join("slurm")))?;
        std::fs::create_dir_all(&scripts)
            .with_context(|| format!("creating {}", scripts.display()))?;
        std::fs::create_dir_all(out.join("parts"))?;
        let tasks = labels.as_ref().map_or(1, Vec::len);
        let file_abs = absolute(file)?;
        let mut common = format!(" --scale {}", o.scale.name());
        if let Some(seed) = o.seed {
            write!(common, " --seed {seed}")?;
        }
        if let Some(n) = o.seeds {
            write!(common, " --seeds {n}")?;
        }
        let name = &checked.name;
        let header = |job: &str, output: &str| {
            let mut h = format!(
                "#!/bin/bash\n#SBATCH --job-name={job}\n#SBATCH --cpus-per-task={}\n#SBATCH --time={}\n#SBATCH --output={output}\n",
                o.cpus_per_task, o.time
            );
            if let Some(p) = &o.partition {
                h.push_str(&format!("#SBATCH --partition={p}\n"));
            }
            h
        };

        let mut array = header(
            &format!("sph-av-{name}"),
            &out.join("parts/slurm-%A_%a.out").display().to_string(),
        );
        writeln!(array, "#SBATCH --array=0-{}", tasks - 1)?;
        array.push_str("#SBATCH --requeue\n#SBATCH --signal=B:INT@300\n");
        writeln!(
            array,
            "# One task per case of {} ({tasks} task(s)). SIGINT 5 minutes before the time limit\n# stops a task through the Ctrl-C path (a planet-disc case writes its checkpoint;\n# --resume continues it when the task is requeued).\nset -euo pipefail\ncd {}",
            file.display(),
            quoted(&root.display().to_string())
        )?;
        let case_arg = match &labels {
            Some(labels) => {
                let words: Vec<String> = labels.iter().map(|l| quoted(l)).collect();
                writeln!(array, "labels=({})", words.join(" "))?;
                " --case \"${labels[$SLURM_ARRAY_TASK_ID]}\"".to_owned()
            }
            None => String::new(),
        };
        writeln!(
            array,
            "exec cargo xtask repro {}{common} --threads \"$SLURM_CPUS_PER_TASK\"{case_arg} --resume \\\n    --out {}/\"$SLURM_ARRAY_TASK_ID\"",
            quoted(&file_abs.display().to_string()),
            quoted(&out.join("parts").display().to_string())
        )?;

        let mut merge = header(
            &format!("sph-av-{name}-merge"),
            &out.join("slurm-merge-%j.out").display().to_string(),
        );
        writeln!(
            merge,
            "# Merges the parts of the array into {} (what one process would write).\nset -euo pipefail\ncd {}",
            out.display(),
            quoted(&root.display().to_string())
        )?;
        let parts: Vec<String> = (0..tasks)
            .map(|k| {
                format!(
                    "    --merge {}",
                    quoted(&out.join(format!("parts/{k}")).display().to_string())
                )
            })
            .collect();
        writeln!(
            merge,
            "exec cargo xtask repro {}{common} --threads \"$SLURM_CPUS_PER_TASK\" --out {} \\\n{}",
            quoted(&file_abs.display().to_string()),
            quoted(&out.display().to_string()),
            parts.join(" \\\n")
        )?;

        let array_path = scripts.join(format!("{name}.array.sbatch"));
        let merge_path = scripts.join(format!("{name}.merge.sbatch"));
        let submit_path = scripts.join(format!("{name}.submit.sh"));
        let submit = format!(
            "#!/bin/bash\n# Submits {name}: the job array, then the merge once every task has succeeded.\nset -euo pipefail\ncd {}\ncargo build --quiet -p xtask          # once, before the tasks share the binary\narray=$(sbatch --parsable {})\nmerge=$(sbatch --parsable --dependency=afterok:${{array%%;*}} {})\necho \"{name}: array job $array, merge job $merge; results in {}\"\n",
            quoted(&root.display().to_string()),
            quoted(&array_path.display().to_string()),
            quoted(&merge_path.display().to_string()),
            out.display()
        );
        for (path, body) in [
            (&array_path, &array),
            (&merge_path, &merge),
            (&submit_path, &submit),
        ] {
            std::fs::write(path, body).with_context(|| format!("writing {}", path.display()))?;
            #[cfg(unix)]
            {
                use std::os::unix::fs::PermissionsExt;
                std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755))?;
            }
        }
        println!(
            "{name}: {tasks} task(s); wrote {}, {} and {}",
            array_path.display(),
            merge_path.display(),
            submit_path.display()
        );
        if o.submit {
            let status = std::process::Command::new("bash")
                .arg(&submit_path)
                .status()
                .context("running bash for the submit script")?;
            if !status.success() {
                bail!("{}: {status}", submit_path.display());
            }
        }
        submits.push(submit_path);
    }
    Ok(submits)
}
