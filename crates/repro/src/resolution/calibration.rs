//! The gap floor against the analytic depth of Kanagawa et al. (2015), with each switch's
//! Shakura-Sunyaev α taken from our ring-spreading calibration (Table 2's ring lies at the
//! planet's orbit, 10 au, in the same gas).
//!
//! Two readings of "the switch's α_SS", both reported:
//! - as measured: the row's α_SS = ν_eff Ω/c² on the ring, at the ring's resolution h̄;
//! - at the disc's resolution: AV viscosity scales as ν = α c h/K (Table 2's K), so the
//!   row's α_SS times h(R_p)/h̄, with h(R_p) the member's smoothing length at the orbit.

use anyhow::Context;
use polars::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// `[study.calibration]`: where each switch's α_SS comes from.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Calibration {
    /// The ring experiment whose table holds the rows (`<results>/<table>/<table>.parquet`).
    pub table: String,
    /// For each case label of the members, the `case` of the table's row to use.
    pub rows: BTreeMap<String, String>,
}

/// One row of the calibration table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RingAlpha {
    /// α_SS = ν_eff Ω/c² on the ring.
    pub alpha_ss: f64,
    /// The ring's run-averaged mean smoothing length (au).
    pub smoothing_length: f64,
}

impl Calibration {
    /// Reads the rows the calibration names from `<results>/<table>/<table>.parquet`;
    /// an error names the file and the row it lacks.
    pub fn read(&self, results: &Path) -> anyhow::Result<BTreeMap<String, (String, RingAlpha)>> {
        let path = results
            .join(&self.table)
            .join(format!("{}.parquet", self.table));
        let file = std::fs::File::open(&path).with_context(|| {
            format!(
                "{}: no calibration table; run `cargo xtask repro {}` first",
                path.display(),
                self.table
            )
        })?;
        let frame = ParquetReader::new(file).finish()?;
        let case = frame.column("case")?.str()?.clone();
        let alpha = frame.column("alpha_ss")?.cast(&DataType::Float64)?;
        let h = frame
            .column("mean_smoothing_length_au")?
            .cast(&DataType::Float64)?;
        let (alpha, h) = (alpha.f64()?, h.f64()?);
        let mut out = BTreeMap::new();
        for (label, row) in &self.rows {
            let k = case
                .iter()
                .position(|c| c == Some(row.as_str()))
                .with_context(|| {
                    format!("{}: no row `{row}` (for case {label})", path.display())
                })?;
            out.insert(
                label.clone(),
                (
                    row.clone(),
                    RingAlpha {
                        alpha_ss: alpha.get(k).unwrap_or(f64::NAN),
                        smoothing_length: h.get(k).unwrap_or(f64::NAN),
                    },
                ),
            );
        }
        Ok(out)
    }
}

impl RingAlpha {
    /// α_SS at smoothing length `h` (au): the ring's, scaled by h/h̄.
    pub fn at_smoothing_length(&self, h: f64) -> f64 {
        self.alpha_ss * h / self.smoothing_length
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alpha_scales_with_the_smoothing_length() {
        let r = RingAlpha {
            alpha_ss: 4e-3,
            smoothing_length: 0.1,
        };
        assert!((r.at_smoothing_length(0.25) - 1e-2).abs() < 1e-15);
        assert_eq!(r.at_smoothing_length(0.1), 4e-3);
    }
}
