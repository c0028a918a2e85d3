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

/// Writes `frame` as CSV and Parquet. An undefined value (NaN: no zone, a ring that never
/// broke, a 0/0 share) is written as a null: an empty CSV cell, a Parquet null. Readers
/// of our tables take a null back as NaN.
pub fn write_frame(frame: &mut DataFrame, dir: &Path, stem: &str) -> anyhow::Result<()> {
    nan_to_null(frame)?;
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

/// Every NaN of the frame's f64 columns made a null.
pub fn nan_to_null(frame: &mut DataFrame) -> PolarsResult<()> {
    let floats: Vec<PlSmallStr> = frame
        .columns()
        .iter()
        .filter(|c| c.dtype() == &DataType::Float64)
        .map(|c| c.name().clone())
        .collect();
    for name in floats {
        let values = frame.column(&name)?.f64()?.clone();
        if !values.iter().any(|v| v.is_some_and(f64::is_nan)) {
            continue;
        }
        let mut nulled: Float64Chunked = values.iter().map(|v| v.filter(|x| !x.is_nan())).collect();
        nulled.rename(name);
        frame.with_column(nulled.into_column())?;
    }
    Ok(())
}

/// A markdown table's undefined cells as "—": every cell of a table row (a line that starts
/// with `|`) that holds nothing but `NaN`, `±`, `%` and spaces (e.g. `NaN`, `NaN ± NaN`).
pub fn dash_undefined(md: &str) -> String {
    let mut out = String::with_capacity(md.len());
    for line in md.split_inclusive('\n') {
        let body = line.trim_end_matches(['\n', '\r']);
        if !body.starts_with('|') || !body.contains("NaN") {
            out.push_str(line);
            continue;
        }
        let cells: Vec<String> = body
            .split('|')
            .map(|cell| {
                let t = cell.trim();
                let undefined = t.contains("NaN")
                    && t.replace("NaN", "")
                        .chars()
                        .all(|c| c.is_whitespace() || c == '±' || c == '%');
                if undefined {
                    " — ".to_owned()
                } else {
                    cell.to_owned()
                }
            })
            .collect();
        out.push_str(&cells.join("|"));
        out.push_str(&line[body.len()..]);
    }
    out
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn undefined_cells_become_dashes_and_nothing_else_changes() {
        let md = "NaN in prose stays\n| a | b | c |\n|---|---|---|\n| NaN | 0.5 ± NaN | NaN ± NaN |\n| 1 | NaN% | x |\n";
        let want = "NaN in prose stays\n| a | b | c |\n|---|---|---|\n| — | 0.5 ± NaN | — |\n| 1 | — | x |\n";
        assert_eq!(dash_undefined(md), want);
    }

    #[test]
    fn nan_is_written_as_an_empty_cell_and_read_back_as_null() {
        let dir = std::env::temp_dir().join(format!("sph-av-nan-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut frame = DataFrame::new_infer_height(vec![
            Column::new("case".into(), vec!["a", "b"]),
            Column::new("k".into(), vec![f64::NAN, 2.5]),
        ])
        .unwrap();
        write_frame(&mut frame, &dir, "t").unwrap();
        let csv = std::fs::read_to_string(dir.join("t.csv")).unwrap();
        assert_eq!(csv, "case,k\na,\nb,2.5\n");
        let back = ParquetReader::new(std::fs::File::open(dir.join("t.parquet")).unwrap())
            .finish()
            .unwrap();
        let k = back.column("k").unwrap().f64().unwrap().clone();
        assert_eq!(k.get(0), None);
        assert_eq!(k.get(1), Some(2.5));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
