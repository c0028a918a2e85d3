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
