//! Results made elsewhere, merged into one folder (`repro NAME --merge DIR...`): the parts
//! of an experiment run as separate processes (a SLURM job array, other machines), each
//! into its own folder, become what one process would have written for the same file,
//! scale and seed, bit for bit but for wall times.
//!
//! A part is accepted only if its `run.toml` records the same experiment file text, scale
//! and seed, and (but for the planet disc) the same build (commit) as the merging binary.
//! How a part is taken in depends on the kind: ring kinds read each finished case's full
//! result back into the run cache (`cases/<label>.toml`, written by every ring run), so the
//! merging process runs none of them again; the planet disc takes each case's final
//! checkpoint and tabulates from it (`--resume`), or, without one, its record
//! (`records/<label>.toml`); both are keyed by the engine's arithmetic, so a part of another
//! build is taken if that arithmetic is the same; the kinds without cases take the part's
//! files as they are.

use anyhow::{Context, bail};
use std::path::Path;

/// Checks that `dir` holds a part of this experiment (`file`'s text at `scale` with `seed`)
/// made by this build.
pub fn check_part(dir: &Path, file: &Path, scale: crate::Scale, seed: u64) -> anyhow::Result<()> {
    let record = check_part_of(dir, file, scale, seed)?;
    let commit = crate::runner::git_commit();
    let made_by = record
        .get("git_commit")
        .and_then(|v| v.as_str())
        .unwrap_or("");
    if made_by != commit {
        bail!(
            "--merge {}: made by build {made_by}, this is {commit}: rerun the part with this build",
            dir.display(),
        );
    }
    Ok(())
}

/// Checks that `dir` holds a part of this experiment (`file`'s text at `scale` with `seed`),
/// by whichever build, and returns its `run.toml`: for a kind whose parts carry their own
/// key of the engine's arithmetic (the planet disc's checkpoints and records).
pub fn check_part_of(
    dir: &Path,
    file: &Path,
    scale: crate::Scale,
    seed: u64,
) -> anyhow::Result<toml::Table> {
    let path = dir.join("run.toml");
    let text = std::fs::read_to_string(&path).with_context(|| {
        format!(
            "--merge {}: no run.toml (not a finished part)",
            dir.display()
        )
    })?;
    let record: toml::Table =
        toml::from_str(&text).with_context(|| format!("{}: unreadable", path.display()))?;
    let experiment = std::fs::read_to_string(file)?;
    let get_str = |key: &str| record.get(key).and_then(|v| v.as_str()).unwrap_or("");
    if get_str("experiment_file") != experiment {
        bail!(
            "--merge {}: a part of another experiment file (its run.toml holds other text than {})",
            dir.display(),
            file.display()
        );
    }
    if get_str("scale") != scale.name() {
        bail!(
            "--merge {}: run at scale `{}`, this run is at `{}`",
            dir.display(),
            get_str("scale"),
            scale.name()
        );
    }
    let part_seed = record.get("seed").and_then(|v| v.as_integer());
    if part_seed != Some(seed as i64) {
        let part_seed = part_seed.map_or("none".to_owned(), |s| s.to_string());
        bail!(
            "--merge {}: seed {part_seed}, this run's is {seed}",
            dir.display()
        );
    }
    Ok(record)
}

/// Copies every file under `from` into `to`, keeping the tree (for the planet disc's
/// checkpoints and the kinds without cases).
pub fn copy_tree(from: &Path, to: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(to).with_context(|| format!("creating {}", to.display()))?;
    for entry in std::fs::read_dir(from).with_context(|| format!("reading {}", from.display()))? {
        let entry = entry?;
        let target = to.join(entry.file_name());
        if entry.file_type()?.is_dir() {
            copy_tree(&entry.path(), &target)?;
        } else {
            std::fs::copy(entry.path(), &target).with_context(|| {
                format!("copying {} to {}", entry.path().display(), target.display())
            })?;
        }
    }
    Ok(())
}

/// `--merge` for a kind without cases (`switch_values`, `switch_map`, `b_periodicity`): its
/// one part is the whole run; its files are taken as they are. Returns the markdown the
/// part wrote (`md_name`, for the kinds that write one).
pub fn merge_whole(
    file: &Path,
    out: &Path,
    opts: &crate::runner::RunOptions,
    seed: u64,
    md_name: Option<&str>,
) -> anyhow::Result<String> {
    let [dir] = opts.merge_from.as_slice() else {
        bail!(
            "{}: this kind runs as one part; --merge takes exactly one folder, not {}",
            file.display(),
            opts.merge_from.len()
        );
    };
    check_part(dir, file, opts.scale, seed)?;
    copy_tree(dir, out)?;
    match md_name {
        Some(md) => std::fs::read_to_string(out.join(md))
            .with_context(|| format!("--merge {}: no {md} (not a finished part)", dir.display())),
        None => Ok(format!("merged {} into {}", dir.display(), out.display())),
    }
}
