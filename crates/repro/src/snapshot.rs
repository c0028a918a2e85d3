//! Particle snapshots as Parquet, in the column names the field's Python tools read.
//!
//! Columns: `id`, `x`, `y` (and `z` in 3D), `vx`, `vy` (`vz`), `h`, `rho`, `m` (sarracen's
//! `SarracenDataFrame` recognises x, y, z, vx, vy, vz, h, m, rho), and `av_multiplier`, the
//! particle's AV multiplier f_i (α_i = f_i α). Units are the engine's code units, written
//! into the file's key-value metadata (`units`, `time_years`, `dimensions`, `kernel`,
//! `hfact`) and stated in README: lengths in au, masses in M_sun, G = 1, so velocities are in
//! units of 29.78 km/s and the time unit is 1 yr / 2π. Snapshots are not committed.

use polars::prelude::*;
use sph_core::{Simulation, Vector, units};
use std::path::Path;

/// The code units, as the metadata states them.
pub const UNITS: &str = "code units: length au, mass M_sun, G = 1; velocity unit 29.78 km/s (au per yr/2pi); density M_sun/au^D";

/// One state of the particles, ready to write.
#[derive(Debug, Clone)]
pub struct ParticleSnapshot {
    pub dimensions: usize,
    pub time_years: f64,
    /// "cubic_spline", ... (the engine's kernel, support 2h).
    pub kernel: String,
    /// h / (m/ρ)^(1/D) that the neighbour number implies, for tools that compute h from ρ.
    pub hfact: f64,
    pub id: Vec<u32>,
    /// One column per dimension.
    pub position: Vec<Vec<f64>>,
    pub velocity: Vec<Vec<f64>>,
    pub smoothing_length: Vec<f64>,
    pub density: Vec<f64>,
    pub mass: Vec<f64>,
    pub av_multiplier: Vec<f64>,
}

impl ParticleSnapshot {
    /// The simulation's particles now.
    pub fn of<const D: usize>(sim: &Simulation<D>) -> Self {
        let p = &sim.particles;
        let column = |f: &dyn Fn(usize) -> f64| (0..p.len()).map(f).collect::<Vec<f64>>();
        let hfact = if p.is_empty() {
            0.0
        } else {
            p.smoothing_length[0] / (p.mass[0] / p.density[0]).powf(1.0 / D as f64)
        };
        Self {
            dimensions: D,
            time_years: units::code_to_years(sim.time()),
            kernel: format!("{:?}", sim.config().kernel),
            hfact,
            id: p.id.clone(),
            position: (0..D).map(|k| column(&|i| p.position[i][k])).collect(),
            velocity: (0..D).map(|k| column(&|i| p.velocity[i][k])).collect(),
            smoothing_length: p.smoothing_length.clone(),
            density: p.density.clone(),
            mass: p.mass.clone(),
            av_multiplier: p.av_multiplier.clone(),
        }
    }

    /// The positions as vectors (the columns are one per dimension; `D` must be the
    /// snapshot's `dimensions`).
    pub fn positions<const D: usize>(&self) -> Vec<Vector<D>> {
        vectors(&self.position)
    }

    /// The velocities as vectors, as [`Self::positions`].
    pub fn velocities<const D: usize>(&self) -> Vec<Vector<D>> {
        vectors(&self.velocity)
    }

    /// The snapshot as a frame with the columns named above.
    pub fn frame(&self) -> PolarsResult<DataFrame> {
        const AXES: [&str; 3] = ["x", "y", "z"];
        const VELOCITIES: [&str; 3] = ["vx", "vy", "vz"];
        let mut columns = vec![Column::new("id".into(), self.id.clone())];
        for (k, c) in self.position.iter().enumerate() {
            columns.push(Column::new(AXES[k].into(), c.clone()));
        }
        for (k, c) in self.velocity.iter().enumerate() {
            columns.push(Column::new(VELOCITIES[k].into(), c.clone()));
        }
        columns.push(Column::new("h".into(), self.smoothing_length.clone()));
        columns.push(Column::new("rho".into(), self.density.clone()));
        columns.push(Column::new("m".into(), self.mass.clone()));
        columns.push(Column::new(
            "av_multiplier".into(),
            self.av_multiplier.clone(),
        ));
        DataFrame::new_infer_height(columns)
    }

    /// Writes the snapshot to `path` (through `<path>.tmp` and a rename, so that a file on
    /// disk is always whole), with the units and the time in its metadata.
    pub fn write(&self, path: &Path) -> anyhow::Result<()> {
        let mut frame = self.frame()?;
        let metadata = vec![
            ("units".into(), UNITS.into()),
            ("time_years".into(), format!("{}", self.time_years)),
            ("dimensions".into(), self.dimensions.to_string()),
            ("kernel".into(), self.kernel.clone()),
            ("hfact".into(), format!("{}", self.hfact)),
            ("writer".into(), "sph-av".into()),
        ];
        crate::report::write_parquet_with_metadata(path, &mut frame, metadata)?;
        Ok(())
    }
}

/// Reads a snapshot written by [`ParticleSnapshot::write`], or any Parquet file with the
/// columns x, y (z), vx, vy (vz), h and m (`id`, `rho` and `av_multiplier` are optional;
/// `hfact` and `time_years` come from the metadata where they are, 0 where not; `density`
/// and `av_multiplier` are empty where the file has no such column). Every value read must
/// be finite; a missing column or value is a one-line error naming the file and the column.
pub fn read(path: &Path) -> anyhow::Result<ParticleSnapshot> {
    let (frame, metadata) = crate::report::read_parquet_with_metadata(path, "snapshot")?;
    let column = |name: &str| -> anyhow::Result<Vec<f64>> {
        let c = frame
            .column(name)
            .map_err(|_| anyhow::anyhow!("{}: no column `{name}`", path.display()))?;
        let values = c
            .cast(&DataType::Float64)
            .map_err(|_| anyhow::anyhow!("{}: column `{name}` is not numeric", path.display()))?;
        values
            .f64()
            .expect("cast to f64")
            .iter()
            .map(|v| v.filter(|v| v.is_finite()))
            .collect::<Option<Vec<f64>>>()
            .ok_or_else(|| {
                anyhow::anyhow!(
                    "{}: column `{name}` has a missing or non-finite value",
                    path.display()
                )
            })
    };
    let optional = |name: &str| -> anyhow::Result<Option<Vec<f64>>> {
        match frame.column(name) {
            Ok(_) => column(name).map(Some),
            Err(_) => Ok(None),
        }
    };
    let dimensions = if frame.column("z").is_ok() { 3 } else { 2 };
    let axes = ["x", "y", "z"];
    let speeds = ["vx", "vy", "vz"];
    let position = axes[..dimensions]
        .iter()
        .map(|a| column(a))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let velocity = speeds[..dimensions]
        .iter()
        .map(|a| column(a))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let smoothing_length = column("h")?;
    let mass = column("m")?;
    let n = mass.len();
    let meta = |key: &str| -> anyhow::Result<Option<f64>> {
        metadata
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| {
                v.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| {
                        anyhow::anyhow!(
                            "{}: metadata `{key}` = `{v}` is not a finite number",
                            path.display()
                        )
                    })
            })
            .transpose()
    };
    let id = match optional("id")? {
        Some(v) => v.into_iter().map(|x| x as u32).collect(),
        None => (0..n as u32).collect(),
    };
    Ok(ParticleSnapshot {
        dimensions,
        time_years: meta("time_years")?.unwrap_or(0.0),
        kernel: metadata
            .iter()
            .find(|(k, _)| k == "kernel")
            .map(|(_, v)| v.clone())
            .unwrap_or_default(),
        hfact: meta("hfact")?.unwrap_or(0.0),
        id,
        position,
        velocity,
        smoothing_length,
        density: optional("rho")?.unwrap_or_default(),
        mass,
        av_multiplier: optional("av_multiplier")?.unwrap_or_default(),
    })
}

/// Reads the positions (x, y) and masses (m) of a 2D snapshot written by
/// [`ParticleSnapshot::write`] (or any Parquet file with the columns [`read`] needs).
pub fn read_positions_and_masses(path: &Path) -> anyhow::Result<(Vec<Vector<2>>, Vec<f64>)> {
    let snap = read(path)?;
    if snap.dimensions != 2 {
        anyhow::bail!("{}: a 3D snapshot; this reads 2D ones", path.display());
    }
    Ok((snap.positions::<2>(), snap.mass))
}

/// Per-dimension columns as one vector per particle.
fn vectors<const D: usize>(columns: &[Vec<f64>]) -> Vec<Vector<D>> {
    let n = columns.first().map_or(0, Vec::len);
    (0..n)
        .map(|i| Vector::<D>::from_fn(|k, _| columns[k][i]))
        .collect()
}
