//! A ring run's finished cases on disk (`cases/<label>.toml`, the full result of each): what
//! every ring run writes and what `--merge` reads back into the run cache, so a part run
//! elsewhere is not run again.

use super::{RingCaseResult, RingExperiment};
use crate::runner::RunCache;
use anyhow::Context;
use std::path::Path;

/// Writes each case's full result to `dir/<label>.toml` (what [`load_ring_cases`] reads).
pub fn write_ring_cases(results: &[RingCaseResult], dir: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    for r in results {
        let path = dir.join(format!("{}.toml", crate::validate::file_label(&r.label)));
        std::fs::write(&path, toml::to_string(r)?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

/// Reads the cases of a part (`dir/cases/*.toml`) into the run cache under the keys this
/// experiment's cases have, and copies the part's snapshots into `out`. Returns the labels
/// taken.
pub fn load_ring_cases(
    exp: &RingExperiment,
    seed: u64,
    dir: &Path,
    cache: &RunCache,
    out: &Path,
) -> anyhow::Result<Vec<String>> {
    let mut taken = Vec::new();
    for case in &exp.cases {
        let stem = crate::validate::file_label(&case.label);
        let path = dir.join("cases").join(format!("{stem}.toml"));
        if !path.exists() {
            continue;
        }
        let text = std::fs::read_to_string(&path)?;
        let result: RingCaseResult = toml::from_str(&text)
            .with_context(|| format!("{}: unreadable case result", path.display()))?;
        super::cache_result(cache, exp, case, seed, result)?;
        let snapshot = dir.join("snapshots").join(format!("{stem}.parquet"));
        if snapshot.exists() {
            std::fs::create_dir_all(out.join("snapshots"))?;
            std::fs::copy(
                &snapshot,
                out.join("snapshots").join(format!("{stem}.parquet")),
            )?;
        }
        taken.push(case.label.clone());
    }
    Ok(taken)
}
