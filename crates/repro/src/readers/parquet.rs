//! Our Parquet snapshots ([`crate::snapshot`]) as a [`SnapshotReader`], in the dimension
//! their metadata gives.

use super::{AnySnapshot, SnapshotParticles, SnapshotReader, Wanted};
use crate::snapshot::ParticleSnapshot;
use sph_core::eos::SoundSpeed;
use std::path::Path;

/// Parquet snapshots with our columns (or any Parquet file with x, y (z), vx, vy (vz), h
/// and m).
pub struct OurParquet;

impl SnapshotReader for OurParquet {
    fn format(&self) -> &'static str {
        "sph-av Parquet snapshot"
    }

    fn recognises(&self, head: &[u8]) -> bool {
        head.starts_with(b"PAR1")
    }

    fn read(&self, path: &Path, _wanted: Wanted) -> anyhow::Result<AnySnapshot> {
        let snap = crate::snapshot::read(path)?;
        Ok(match snap.dimensions {
            2 => AnySnapshot::Two(particles::<2>(path, snap)?),
            _ => AnySnapshot::Three(particles::<3>(path, snap)?),
        })
    }
}

fn particles<const D: usize>(
    path: &Path,
    snap: ParticleSnapshot,
) -> anyhow::Result<SnapshotParticles<D>> {
    if snap.hfact <= 0.0 {
        anyhow::bail!(
            "{}: the metadata has no positive `hfact` (h / (m/ρ)^(1/D)), which the density solve needs",
            path.display()
        );
    }
    Ok(SnapshotParticles {
        path: path.to_path_buf(),
        format: format!("sph-av {}D Parquet snapshot ({})", D, snap.kernel),
        notes: vec![
            "Our snapshots do not record the sound speed: B's 10⁻⁴ c/h term is left out (c = 0)."
                .into(),
        ],
        time_years: snap.time_years,
        position: snap.positions::<D>(),
        velocity: Some(snap.velocities::<D>()),
        mass: snap.mass,
        smoothing_length: snap.smoothing_length,
        hfact: snap.hfact,
        sound_speed: SoundSpeed::Uniform { sound_speed: 0.0 },
        inactive: 0,
    })
}
