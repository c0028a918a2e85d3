//! The experiment kinds: the one module that knows them all. It checks a file of any kind
//! (each kind's own parser validates it) and lists the kinds; the shared layers (`config`,
//! `validate`, `runner`, `report`, `plots`) import no kind, and a kind imports no other
//! kind but through its public API (Table 3's kinds run Table 2's ring cases, the
//! resolution study reads the planet disc's folders).

use crate::config::ConfigError;
use std::path::Path;

/// What a checked file is.
#[derive(Debug, Clone)]
pub struct Checked {
    pub name: String,
    pub kind: String,
    /// The labels of the `[[case]]`s, for the kinds that have them.
    pub cases: Option<Vec<String>>,
    /// `[experiment] seeds`: realisations of each case.
    pub seeds: usize,
}

/// Parses and validates any experiment file, at both scales, without running it.
pub fn check_file(file: &Path) -> Result<Checked, ConfigError> {
    check_text(&crate::config::read(file)?, file)
}

/// [`check_file`] on text already read (`file` names it in errors).
pub fn check_text(text: &str, file: &Path) -> Result<Checked, ConfigError> {
    let meta = crate::config::parse_meta(text, file)?;
    let cases = match meta.kind.as_str() {
        k if crate::ring_spreading::RING_KINDS.contains(&k) => Some(
            crate::ring_spreading::parse_ring(text, file)?
                .cases
                .into_iter()
                .map(|c| c.label)
                .collect(),
        ),
        "switch_values" => {
            crate::switch_values::parse(text, file)?;
            None
        }
        "switch_map" => {
            crate::switch_values::map::parse(text, file)?;
            None
        }
        "b_periodicity" => {
            crate::periodicity::PeriodicityExperiment::parse(text, file)?;
            None
        }
        "resolution_study" => {
            crate::resolution::parse(text, file)?;
            None
        }
        "keplerian_ring" => Some(
            crate::keplerian_ring::KeplerianRingExperiment::parse(text, file)?
                .cases
                .into_iter()
                .map(|c| c.label)
                .collect(),
        ),
        "cross_code_ring" => Some(
            crate::cross_code::CrossCodeExperiment::parse(text, file)?
                .cases
                .into_iter()
                .map(|c| c.label)
                .collect(),
        ),
        "viscosity_calibration" => Some(
            crate::ring_calibration::CalibrationExperiment::parse(text, file)?
                .cases
                .into_iter()
                .map(|c| c.label)
                .collect(),
        ),
        "planet_disc" => Some(
            crate::planet_disc::PlanetExperiment::parse(text, file)?
                .cases
                .into_iter()
                .map(|c| c.label)
                .collect(),
        ),
        other => {
            return Err(crate::validate::Checker::new(file).invalid(
                "experiment.kind",
                format!("{other:?}"),
                format!("one of {:?}", KINDS),
            ));
        }
    };
    Ok(Checked {
        seeds: meta.seeds,
        name: meta.name,
        kind: meta.kind,
        cases,
    })
}

/// Every experiment kind this build runs.
pub const KINDS: &[&str] = &[
    "ring_spreading",
    "alignments",
    "alignment_map",
    "switch_values",
    "switch_map",
    "b_periodicity",
    "planet_disc",
    "resolution_study",
    "keplerian_ring",
    "cross_code_ring",
    "viscosity_calibration",
];
