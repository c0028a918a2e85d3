//! A finished case on disk without its particles, `records/<label>.toml`: its numbers
//! (gap, wakes, AV multiplier), its Σ(R) profiles, accretion and costs, which is everything
//! the table, the CSV and the profile figure read. Only the Σ map needs the particles, and
//! it is drawn for the first realisation of each case alone.
//!
//! Every finished case writes its record. With `--resume` (and `--merge`, which brings a
//! part's records along with its checkpoints) a case that has a record but no checkpoint
//! is taken from the record instead of being run again. The records are small enough to
//! commit, so the realisations of an ensemble can be run on different days, by different
//! builds, and tabulated together.
//!
//! A record is keyed as a checkpoint is ([`CheckpointKey`]): by the run's parameters (the
//! experiment, the case and the seed) and the engine's arithmetic ([`engine_digest`] for the
//! kernel and switch), so it is refused under any other parameters, or by a build whose
//! arithmetic differs, and not merely by another commit.
//!
//! [`engine_digest`]: sph_core::checkpoint::engine_digest

use super::PlanetCaseResult;
use anyhow::Context;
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

/// Writes `result`'s record under `key` (through a temporary file, so that a record on disk
/// is always whole).
pub fn write(path: &Path, key: &CheckpointKey, result: &PlanetCaseResult) -> anyhow::Result<()> {
    let (parameters, engine) = key_strings(key);
    let text = toml::to_string(&Record {
        parameters,
        engine,
        result: result.clone(),
    })
    .with_context(|| format!("{}: the record does not serialise", path.display()))?;
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let tmp = path.with_extension("toml.tmp");
    std::fs::write(&tmp, text).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// The result a record holds, if it was written under `key`; an error that names the file
/// and what differs otherwise. The result has no particles (`final_position` and the other
/// particle fields are empty).
pub fn read(path: &Path, key: &CheckpointKey) -> anyhow::Result<PlanetCaseResult> {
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
    Ok(record.result)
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
