//! What every kind's outputs share: CSV/Parquet of a polars DataFrame, the columns that say
//! which run a row is, and the rounding of numbers for tables and snapshots. A kind's own
//! tables live in its module (Table 2's in `ring_spreading::table`).

use anyhow::Context;
use polars::prelude::*;
use std::path::Path;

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

/// Writes `frame` to the Parquet file `path` with `metadata` as its key-value metadata,
/// through a temporary file, so that a file on disk is always whole.
pub fn write_parquet_with_metadata(
    path: &Path,
    frame: &mut DataFrame,
    metadata: Vec<(String, String)>,
) -> anyhow::Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let tmp = path.with_extension("tmp");
    let file = std::fs::File::create(&tmp).with_context(|| format!("writing {}", tmp.display()))?;
    ParquetWriter::new(file)
        .with_key_value_metadata(Some(KeyValueMetadata::from_static(metadata)))
        .finish(frame)
        .map_err(|e| anyhow::anyhow!("writing {}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// The frame of the Parquet file `path` and its key-value metadata (keys without a value
/// left out); a file that is not Parquet is an error naming it as "not a Parquet {what}".
pub fn read_parquet_with_metadata(
    path: &Path,
    what: &str,
) -> anyhow::Result<(DataFrame, Vec<(String, String)>)> {
    let file = std::fs::File::open(path).with_context(|| format!("reading {}", path.display()))?;
    let mut reader = ParquetReader::new(file);
    let metadata: Vec<(String, String)> = reader
        .get_metadata()
        .ok()
        .and_then(|m| m.key_value_metadata().clone())
        .unwrap_or_default()
        .into_iter()
        .filter_map(|kv| kv.value.map(|v| (kv.key, v)))
        .collect();
    let frame = reader
        .finish()
        .map_err(|e| anyhow::anyhow!("{}: not a Parquet {what}: {e}", path.display()))?;
    Ok((frame, metadata))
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

/// Rounds to `digits` significant digits, for snapshots.
pub fn significant(x: f64, digits: usize) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    format!("{:.*e}", digits - 1, x)
}
