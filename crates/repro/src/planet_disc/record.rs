//! A finished case on disk without its particles: `records/<label>.toml`, its numbers
//! (gap, wakes, AV multiplier), its Σ(R) profiles, accretion and costs, which is everything
//! the table, the CSV and the profile figure read; and `records/<label>.map.parquet`, its Σ
//! map at the end on the experiment's grid, which the map figure reads. Together they are
//! everything a folder is drawn from, so a folder merged from records alone equals, byte
//! for byte but the wall times, the one its runs wrote.
//!
//! Every finished case writes its record. With `--resume` (and `--merge`, which brings a
//! part's records along with its checkpoints) a case that has a record but no checkpoint
//! is taken from the record instead of being run again. The records are small enough to
//! commit (a map is 300 × 300 values at the paper's scale, under 1 MB), so the realisations
//! of an ensemble can be run on different days, on machines that do not keep their
//! checkpoints, by different builds, and tabulated together. A record written before maps
//! were kept has no map file: it still gives the numbers and profiles, not the map.
//!
//! A record is keyed as a checkpoint is ([`CheckpointKey`]): by the run's parameters (the
//! experiment, the case and the seed) and the engine's arithmetic ([`engine_digest`] for the
//! kernel and switch), so it is refused under any other parameters, or by a build whose
//! arithmetic differs, and not merely by another commit.
//!
//! [`engine_digest`]: sph_core::checkpoint::engine_digest

use super::PlanetCaseResult;
use anyhow::Context;
use diagnostics::map::Grid;
use polars::prelude::*;
use serde::{Deserialize, Serialize};
use sph_core::checkpoint::CheckpointKey;
use std::path::{Path, PathBuf};

/// The folder of the records under a run's output folder.
pub const FOLDER: &str = "records";

/// What the file holds: the key, then the result (its particle fields left out).
#[derive(Serialize, Deserialize)]
struct Record {
    /// FNV-1a (64 bit) of the parameters as the checkpoint key spells them, in hex.
    parameters: String,
    /// The engine digest of the case's kernel and switch, in hex.
    engine: String,
    result: PlanetCaseResult,
}

/// FNV-1a over the bytes of `text`.
fn fnv1a(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

fn key_strings(key: &CheckpointKey) -> (String, String) {
    (
        format!("{:016x}", fnv1a(key.parameters)),
        format!("{:016x}", key.code),
    )
}

/// Where the record of the case labelled `label` lives under `out`.
pub fn path(out: &Path, label: &str) -> PathBuf {
    out.join(FOLDER)
        .join(format!("{}.toml", crate::validate::file_label(label)))
}

/// Where the Σ map of the record at `record` lives: beside it, `<label>.map.parquet`.
pub fn map_path(record: &Path) -> PathBuf {
    record.with_extension("map.parquet")
}

/// Writes `result`'s record under `key`, with its Σ map where it has one (each through a
/// temporary file, the map first, so that a record on disk is always whole and never newer
/// than its map).
pub fn write(path: &Path, key: &CheckpointKey, result: &PlanetCaseResult) -> anyhow::Result<()> {
    let (parameters, engine) = key_strings(key);
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    if let Some(grid) = &result.sigma_map {
        write_map(&map_path(path), &parameters, &engine, grid)?;
    }
    let text = toml::to_string(&Record {
        parameters,
        engine,
        result: result.clone(),
    })
    .with_context(|| format!("{}: the record does not serialise", path.display()))?;
    let tmp = path.with_extension("toml.tmp");
    std::fs::write(&tmp, text).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// The result a record holds, if it was written under `key`; an error that names the file
/// and what differs otherwise. The result has no particles (`final_position` and the other
/// particle fields are empty); its Σ map is read from the map file beside the record, on
/// the grid `grid` spans (`None` where the record has no map file).
pub fn read(path: &Path, key: &CheckpointKey, grid: &Grid) -> anyhow::Result<PlanetCaseResult> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let record: Record = toml::from_str(&text)
        .with_context(|| format!("{}: not a planet-disc case record", path.display()))?;
    let (parameters, engine) = key_strings(key);
    if record.parameters != parameters {
        anyhow::bail!(
            "{}: recorded under other parameters (digest {}, this run's is {parameters}); \
             delete it to run the case again",
            path.display(),
            record.parameters
        );
    }
    if record.engine != engine {
        anyhow::bail!(
            "{}: recorded by an engine of other arithmetic (digest {}, this build's is {engine}); \
             delete it to run the case again",
            path.display(),
            record.engine
        );
    }
    let mut result = record.result;
    let map = map_path(path);
    if map.exists() {
        result.sigma_map = Some(read_map(&map, &parameters, &engine, grid)?);
    }
    Ok(result)
}

const SIGMA: &str = "sigma_msun_per_au2";

/// Writes `grid` as a Parquet file of one row per cell (row-major from the grid's lower
/// left corner): the cell centre `x_au`, `y_au` and Σ, with the record's key and the grid's
/// extent and cell counts in its metadata.
fn write_map(path: &Path, parameters: &str, engine: &str, grid: &Grid) -> anyhow::Result<()> {
    let (x, y): (Vec<f64>, Vec<f64>) = (0..grid.ny)
        .flat_map(|iy| (0..grid.nx).map(move |ix| grid.centre(ix, iy)))
        .unzip();
    let mut frame = DataFrame::new_infer_height(vec![
        Column::new("x_au".into(), x),
        Column::new("y_au".into(), y),
        Column::new(SIGMA.into(), grid.value.clone()),
    ])?;
    let metadata = vec![
        ("parameters".into(), parameters.to_owned()),
        ("engine".into(), engine.to_owned()),
        ("extent_au".into(), format!("{:?} {:?}", grid.x, grid.y)),
        ("cells".into(), format!("{} {}", grid.nx, grid.ny)),
        ("units".into(), "au, M_sun".into()),
        ("writer".into(), "sph-av".into()),
    ];
    crate::report::write_parquet_with_metadata(path, &mut frame, metadata)?;
    Ok(())
}

/// The map a file written by [`write_map`] holds, on `grid`'s extent and cells, if it was
/// written under the record's key and has one finite value per cell.
fn read_map(path: &Path, parameters: &str, engine: &str, grid: &Grid) -> anyhow::Result<Grid> {
    let (frame, metadata) = crate::report::read_parquet_with_metadata(path, "Σ map")?;
    let meta = |k: &str| metadata.iter().find(|(key, _)| key == k).map(|(_, v)| v);
    if meta("parameters").map(String::as_str) != Some(parameters)
        || meta("engine").map(String::as_str) != Some(engine)
    {
        anyhow::bail!(
            "{}: a Σ map of another run than its record's (other parameters or engine \
             arithmetic); delete it and its record to run the case again",
            path.display()
        );
    }
    let value: Vec<f64> = frame
        .column(SIGMA)
        .map_err(|_| anyhow::anyhow!("{}: no column `{SIGMA}`", path.display()))?
        .f64()
        .map_err(|_| anyhow::anyhow!("{}: column `{SIGMA}` is not f64", path.display()))?
        .iter()
        .map(|v| v.filter(|v| v.is_finite()))
        .collect::<Option<_>>()
        .ok_or_else(|| {
            anyhow::anyhow!(
                "{}: column `{SIGMA}` has a missing or non-finite value",
                path.display()
            )
        })?;
    if value.len() != grid.nx * grid.ny {
        anyhow::bail!(
            "{}: {} cells, where the experiment's map has {} × {}",
            path.display(),
            value.len(),
            grid.nx,
            grid.ny
        );
    }
    Ok(Grid {
        value,
        ..grid.clone()
    })
}

/// The result a record holds, whatever its key: for reading a finished folder's numbers and
/// profiles (the resolution study's plots), never for resuming a run.
pub fn read_any(path: &Path) -> anyhow::Result<PlanetCaseResult> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let record: Record = toml::from_str(&text)
        .with_context(|| format!("{}: not a planet-disc case record", path.display()))?;
    Ok(record.result)
}

/// `Vector<2>` as `[x, y]` (nalgebra is built without serde here).
pub(super) mod xy {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};
    use sph_core::Vector;

    pub fn serialize<S: Serializer>(v: &Vector<2>, s: S) -> Result<S::Ok, S::Error> {
        [v[0], v[1]].serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vector<2>, D::Error> {
        let [x, y] = <[f64; 2]>::deserialize(d)?;
        Ok(Vector::<2>::new(x, y))
    }
}

#[cfg(test)]
mod tests {
    use super::fnv1a;

    #[test]
    fn fnv1a_matches_its_reference_values() {
        // The published FNV-1a 64-bit test vectors.
        assert_eq!(fnv1a(""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a("a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a("foobar"), 0x8594_4171_f739_67e8);
    }
}
