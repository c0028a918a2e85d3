//! Snapshots of any SPH code, read into one shape: the particles in our code units (au,
//! M_sun, G = 1, so time in yr/2π and velocity in 29.78 km/s), with what the file says of
//! itself. One reader per format behind [`SnapshotReader`]; [`read`] picks the reader
//! whose format the file's first bytes announce. A file that no reader takes, or that its
//! reader finds cut, damaged or foreign, is a one-line error naming the file and what is
//! wrong.
//!
//! Formats: our Parquet snapshots ([`parquet`], [`crate::snapshot`]) and Phantom's native
//! dumps ([`phantom`], parsed by [`phantom_dump`]).

pub mod parquet;
pub mod phantom;
pub mod phantom_dump;

use sph_core::Vector;
use sph_core::eos::SoundSpeed;
use std::path::{Path, PathBuf};

/// A snapshot's particles in our code units, whichever code wrote them.
#[derive(Debug, Clone)]
pub struct SnapshotParticles<const D: usize> {
    pub path: PathBuf,
    /// The format and what the file says of itself, for the summary.
    pub format: String,
    pub notes: Vec<String>,
    pub time_years: f64,
    pub position: Vec<Vector<D>>,
    /// `None` where the file holds no velocities (Phantom's small dumps).
    pub velocity: Option<Vec<Vector<D>>>,
    pub mass: Vec<f64>,
    pub smoothing_length: Vec<f64>,
    /// h / (m/ρ)^(1/D): the smoothing-length factor the writer's density solve used.
    pub hfact: f64,
    /// The gas's sound speed where the file gives it (isothermal equations of state), else
    /// a uniform 0.
    pub sound_speed: SoundSpeed,
    /// Particles the file holds but that are inactive (Phantom: h ≤ 0, accreted).
    pub inactive: usize,
}

/// A snapshot in the dimension it was written in.
#[derive(Debug, Clone)]
pub enum AnySnapshot {
    Two(SnapshotParticles<2>),
    Three(SnapshotParticles<3>),
}

impl AnySnapshot {
    pub fn dimensions(&self) -> usize {
        match self {
            AnySnapshot::Two(_) => 2,
            AnySnapshot::Three(_) => 3,
        }
    }
}

/// What the caller needs of the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wanted {
    /// Positions, velocities, masses and h.
    Everything,
    /// Positions, masses and h (a file without velocities is then read too).
    PositionsOnly,
}

/// One snapshot format.
pub trait SnapshotReader: Sync {
    /// The format's name, as error messages print it.
    fn format(&self) -> &'static str;
    /// Whether a file that begins with `head` (up to its first 64 bytes) is in this format.
    fn recognises(&self, head: &[u8]) -> bool;
    /// The file's particles in our code units.
    fn read(&self, path: &Path, wanted: Wanted) -> anyhow::Result<AnySnapshot>;
}

/// Every format we read, in the order [`read`] asks them.
pub const READERS: &[&dyn SnapshotReader] = &[&parquet::OurParquet, &phantom::Phantom];

/// Reads `path` with the reader whose format its first bytes announce.
pub fn read(path: &Path, wanted: Wanted) -> anyhow::Result<AnySnapshot> {
    use std::io::Read;
    let mut head = Vec::with_capacity(64);
    std::fs::File::open(path)
        .map_err(|e| anyhow::anyhow!("{}: cannot open: {e}", path.display()))?
        .take(64)
        .read_to_end(&mut head)
        .map_err(|e| anyhow::anyhow!("{}: cannot read: {e}", path.display()))?;
    match READERS.iter().find(|r| r.recognises(&head)) {
        Some(reader) => reader.read(path, wanted),
        None => anyhow::bail!(
            "{}: not a snapshot we read (formats: {})",
            path.display(),
            READERS
                .iter()
                .map(|r| r.format())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}
