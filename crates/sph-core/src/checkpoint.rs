//! Checkpoints: the complete state of a [`Simulation`] at a synchronisation point, so that a
//! resumed run is bit-identical to an uninterrupted one.
//!
//! What is saved: every particle field, each particle's block level, step start and
//! half-step velocity, the integer clock, the work counters and the time spent in each
//! phase (so that a run's speed is known across resumes), the accreted gas, each
//! integrated body's mass and state, the switch's
//! own state, and the neighbour tree's topology (its boxes are recomputed from the positions:
//! the order in which neighbour sums run, and so their round-off, is the tree's). The engine
//! configuration, point masses and switch come from the experiment again; a
//! [`CheckpointKey`] is checked on reading: the caller's spelling of the parameters (e.g.
//! the experiment's text), so a checkpoint is never resumed under other parameters, and the
//! [`engine_digest`] of the code that wrote it, so it is never resumed by code whose
//! arithmetic differs (the continuation would match neither version's uninterrupted run).
//! Files of versions 1 and 2 predate the code digest; they are read on the parameters alone.
//!
//! Format: little-endian binary, a magic word, a version, D, N, then the fields, the magic
//! word again and a CRC-32 of all that: a damaged file is refused, never resumed. Files are
//! written to `<path>.tmp` and renamed, so a checkpoint on disk is always complete.

use crate::gravity::{Body, PointMass};
use crate::integrator::{Accretion, Simulation, SimulationConfig};
use crate::neighbours::Tree;
use crate::switch::ViscositySwitch;
use crate::{Matrix, Vector};
use std::io::Write;
use std::path::Path;
use thiserror::Error;

const MAGIC: &[u8; 8] = b"SPHAVCK1";
/// Version 2 added the integrated bodies' state, version 3 the code digest, version 4 the
/// time-step criterion counts, version 5 the checksum, version 6 the state of substepped
/// point-mass forces (each particle's substep level, SPH acceleration and pull, and the
/// substep count), version 7 the depth of the tick grid (which deepens by itself; before,
/// it was always `max_levels`); files of versions 1 to 6 are still read.
const VERSION: u32 = 7;

/// The first version whose files end with a CRC-32 (IEEE) of every byte before it.
const FIRST_CHECKSUMMED: u32 = 5;

/// What a checkpoint must match to be resumed.
#[derive(Debug, Clone, Copy)]
pub struct CheckpointKey<'a> {
    /// The run's parameters as the caller spells them (e.g. the experiment's text).
    pub parameters: &'a str,
    /// The arithmetic of the code: [`engine_digest`] for the run's kernel, step scheme and
    /// switch.
    pub code: u64,
}

/// FNV-1a over the bits of every particle's position, velocity, acceleration, smoothing
/// length, density and AV multiplier, and of every integrated body's position and velocity:
/// equal digests mean bit-identical states.
pub fn state_digest<const D: usize>(sim: &Simulation<D>) -> u64 {
    let p = &sim.particles;
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: f64| {
        for byte in x.to_bits().to_le_bytes() {
            hash = (hash ^ byte as u64).wrapping_mul(0x0100_0000_01b3);
        }
    };
    // In the order of the particles' ids, so that renumbering them (the engine's spatial
    // reorder) leaves the digest as it is: it sees the physics, not the memory layout.
    let mut by_id: Vec<usize> = (0..p.len()).collect();
    by_id.sort_unstable_by_key(|&i| p.id[i]);
    for i in by_id {
        p.position[i].iter().for_each(|&x| eat(x));
        p.velocity[i].iter().for_each(|&x| eat(x));
        p.acceleration[i].iter().for_each(|&x| eat(x));
        eat(p.smoothing_length[i]);
        eat(p.density[i]);
        eat(p.av_multiplier[i]);
    }
    for b in sim.bodies().iter().flatten() {
        b.position.iter().for_each(|&x| eat(x));
        b.velocity.iter().for_each(|&x| eat(x));
    }
    hash
}

/// The arithmetic of this build of the engine with `switch` and the kernel and step scheme of
/// `run` (its `kernel`, `point_mass_forces` and `courant_signal`; nothing else of it is read):
/// the [`state_digest`] after a small fixed run that goes through every phase of a step (400 particles
/// in 2D, 512 in 3D, on a jittered lattice in the unit box with shear and random
/// velocities, a locally isothermal sound speed, pressure and AV on, a softened body in the
/// middle that feels the gas, block steps, two blocks, the particles renumbered at each). A
/// change that alters any sum's order or rounding on these paths changes it; it costs
/// milliseconds.
pub fn engine_digest<const D: usize>(
    run: &SimulationConfig,
    switch: Box<dyn ViscositySwitch<D>>,
) -> Result<u64, crate::SphError> {
    let side: usize = if D == 3 { 8 } else { 20 };
    let count = side.pow(D as u32);
    let mut state: u64 = 0x5eed;
    let mut uniform = || {
        // SplitMix64.
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    let spacing = 1.0 / side as f64;
    let mut position = Vec::with_capacity(count);
    let mut velocity = Vec::with_capacity(count);
    for k in 0..count {
        let mut x = Vector::<D>::zeros();
        let mut r = k;
        for a in 0..D {
            x[a] = ((r % side) as f64 + 0.5 + 0.3 * (uniform() - 0.5)) * spacing;
            r /= side;
        }
        let mut v = Vector::<D>::from_fn(|_, _| 0.2 * (uniform() - 0.5));
        v[0] += 0.5 * (x[1] - 0.5);
        position.push(x);
        velocity.push(v);
    }
    let particles =
        crate::Particles::new(position, velocity, vec![1.0 / count as f64; count], 0.1)?;
    let config = SimulationConfig {
        kernel: run.kernel,
        point_mass_forces: run.point_mass_forces,
        courant_signal: run.courant_signal,
        neighbours: if D == 3 { 40.0 } else { 20.0 },
        pressure: true,
        // Locally isothermal, so that the power-law path is covered too (the uniform one
        // is a constant): c from about 2 in the corner at the origin to 0.4 across.
        sound_speed: crate::eos::SoundSpeed::PowerLaw {
            sound_speed: 0.5,
            reference_radius: 0.5,
            power: 0.5,
            radius: crate::eos::Radius::Cylindrical,
        },
        dt_max: 0.02,
        max_levels: 12,
        ..Default::default()
    };
    let mut middle = [0.0; 3];
    middle[..D.min(3)].fill(0.5);
    let centre = PointMass {
        mass: 0.05,
        softening: 0.05,
        motion: crate::gravity::Motion::Integrated {
            position: middle,
            velocity: [0.0; 3],
            feels_gas: true,
        },
        accretion_radius: 0.0,
    };
    // A switch may make this small run fail (CD10 with α = 1e-3 lets the gas fall through
    // the body almost without AV until a particle needs a step below the deepest level): it
    // then fails at the same step under the same arithmetic, so the state it reached and the
    // error's text fingerprint the arithmetic as well as a finished run would.
    let mut sim = match Simulation::new(particles, vec![centre], config, switch) {
        Ok(sim) => sim,
        Err(e) => return Ok(text_digest(&e.to_string())),
    };
    for _ in 0..2 {
        if let Err(e) = sim.advance_block() {
            return Ok(state_digest(&sim) ^ text_digest(&e.to_string()));
        }
    }
    Ok(state_digest(&sim))
}

/// FNV-1a of a text's bytes.
fn text_digest(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |hash, byte| {
        (hash ^ byte as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

/// Why a checkpoint could not be written or read.
#[derive(Debug, Error)]
pub enum CheckpointError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: not a valid checkpoint: {why}")]
    Format { path: String, why: String },
    #[error(
        "{path}: written for other parameters (fingerprint differs); remove it or run without --resume"
    )]
    Mismatch { path: String },
    #[error(
        "{path}: written by a build whose arithmetic differs (engine digest {saved:016x}, this build {now:016x}); a resumed run would match no uninterrupted one: rerun without --resume, or resume with the build that wrote it"
    )]
    CodeChanged { path: String, saved: u64, now: u64 },
    #[error("checkpoints are written at synchronisation points only")]
    NotSynchronised,
}

struct Enc(Vec<u8>);

impl Enc {
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        v.iter().for_each(|&x| self.f64(x));
    }
    fn bytes(&mut self, b: &[u8]) {
        self.u64(b.len() as u64);
        self.0.extend_from_slice(b);
    }
    fn vectors<const D: usize>(&mut self, v: &[Vector<D>]) {
        v.iter().for_each(|x| x.iter().for_each(|&c| self.f64(c)));
    }
    fn matrices<const D: usize>(&mut self, v: &[Matrix<D>]) {
        v.iter().for_each(|m| m.iter().for_each(|&c| self.f64(c)));
    }
}

struct Dec<'a> {
    data: &'a [u8],
    at: usize,
}

impl Dec<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], String> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.data.len());
        let end = end.ok_or_else(|| format!("truncated at byte {}", self.at))?;
        let s = &self.data[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }
    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    fn len(&mut self, limit: usize) -> Result<usize, String> {
        let n = self.u64()? as usize;
        if n > limit {
            return Err(format!("length {n} exceeds {limit}"));
        }
        Ok(n)
    }
    fn f64s(&mut self, limit: usize) -> Result<Vec<f64>, String> {
        let n = self.len(limit)?;
        (0..n).map(|_| self.f64()).collect()
    }
    fn bytes(&mut self) -> Result<Vec<u8>, String> {
        let n = self.len(self.data.len())?;
        Ok(self.take(n)?.to_vec())
    }
    fn vectors<const D: usize>(&mut self, n: usize) -> Result<Vec<Vector<D>>, String> {
        (0..n)
            .map(|_| {
                let mut v = Vector::<D>::zeros();
                for c in v.iter_mut() {
                    *c = self.f64()?;
                }
                Ok(v)
            })
            .collect()
    }
    fn matrices<const D: usize>(&mut self, n: usize) -> Result<Vec<Matrix<D>>, String> {
        (0..n)
            .map(|_| {
                let mut m = Matrix::<D>::zeros();
                for c in m.iter_mut() {
                    *c = self.f64()?;
                }
                Ok(m)
            })
            .collect()
    }
    fn scalars(&mut self, n: usize) -> Result<Vec<f64>, String> {
        (0..n).map(|_| self.f64()).collect()
    }
    fn u32s(&mut self, n: usize) -> Result<Vec<u32>, String> {
        (0..n).map(|_| self.u32()).collect()
    }
}

impl<const D: usize> Simulation<D> {
    /// Writes the state to `path` (atomically: `<path>.tmp`, then a rename). Only at a
    /// synchronisation point, i.e. between calls of [`Simulation::advance_block`].
    pub fn write_checkpoint(
        &self,
        path: &Path,
        key: &CheckpointKey<'_>,
    ) -> Result<(), CheckpointError> {
        let block = 1u64 << self.levels;
        if !self.tick.is_multiple_of(block) {
            return Err(CheckpointError::NotSynchronised);
        }
        let p = &self.particles;
        let n = p.len();
        let mut e = Enc(Vec::with_capacity(64 + n * (40 + 12 * D + 3 * D * D * 8)));
        e.0.extend_from_slice(MAGIC);
        e.u32(VERSION);
        e.u32(D as u32);
        e.u64(n as u64);
        e.bytes(key.parameters.as_bytes());
        e.u64(key.code);
        e.u64(self.tick);
        e.u32(self.levels);
        e.u32(self.refits_since_build);
        let s = &self.stats;
        e.u64(s.substeps);
        e.u64(s.particle_updates);
        e.u64(s.interactions);
        e.f64(s.av_dissipated);
        e.f64s(&s.phase_seconds.as_array());
        e.u64(s.untimed_updates);
        for count in s.step_criteria.as_array() {
            e.u64(count);
        }
        e.u64(self.accreted.len() as u64);
        for a in &self.accreted {
            e.u64(a.particles as u64);
            e.f64(a.mass);
            e.vectors(std::slice::from_ref(&a.momentum));
        }
        for (m, b) in self.point_masses.iter().zip(&self.bodies) {
            match b {
                None => e.u32(0),
                Some(b) => {
                    e.u32(1);
                    e.f64(m.mass);
                    e.vectors(&[b.position, b.velocity, b.velocity_half, b.acceleration]);
                    e.u32(b.level);
                    e.u64(b.step_start);
                }
            }
        }
        p.id.iter().for_each(|&v| e.u32(v));
        e.vectors(&p.position);
        e.vectors(&p.velocity);
        for field in [
            &p.mass,
            &p.smoothing_length,
            &p.density,
            &p.omega,
            &p.pressure,
            &p.sound_speed,
        ] {
            field.iter().for_each(|&v| e.f64(v));
        }
        e.vectors(&p.acceleration);
        p.av_heating.iter().for_each(|&v| e.f64(v));
        e.matrices(&p.velocity_gradient);
        e.matrices(&p.velocity_gradient_exact);
        e.matrices(&p.acceleration_gradient_exact);
        p.signal_speed.iter().for_each(|&v| e.f64(v));
        p.av_multiplier.iter().for_each(|&v| e.f64(v));
        p.neighbour_count.iter().for_each(|&v| e.u32(v));
        self.level.iter().for_each(|&v| e.u32(v));
        self.step_start.iter().for_each(|&v| e.u64(v));
        e.vectors(&self.velocity_half);
        e.f64s(&self.switch.state());
        let (order, links) = self.tree.topology();
        e.u64(order.len() as u64);
        order.iter().for_each(|&v| e.u32(v));
        e.u64(links.len() as u64);
        links.iter().flatten().for_each(|&v| e.u32(v));
        // Substepped point-mass forces: 1 and their state, else 0.
        if self.substep_level.is_empty() {
            e.u32(0);
        } else {
            e.u32(1);
            e.u64(s.point_mass_substeps);
            self.substep_level.iter().for_each(|&v| e.u32(v));
            e.vectors(&self.hydro_acceleration);
            e.vectors(&self.external_acceleration);
        }
        e.0.extend_from_slice(MAGIC);
        let checksum = crc32fast::hash(&e.0);
        e.u32(checksum);

        let name = path.display().to_string();
        let io = |source| CheckpointError::Io {
            path: name.clone(),
            source,
        };
        let tmp = path.with_extension("tmp");
        let mut f = std::fs::File::create(&tmp).map_err(io)?;
        f.write_all(&e.0).map_err(io)?;
        f.sync_all().map_err(io)?;
        std::fs::rename(&tmp, path).map_err(io)?;
        Ok(())
    }

    /// Reads a checkpoint written by [`Simulation::write_checkpoint`] and continues the run
    /// with `config`, `point_masses` and a freshly built `switch` (sized by the checkpoint).
    pub fn resume(
        path: &Path,
        key: &CheckpointKey<'_>,
        point_masses: Vec<PointMass>,
        config: SimulationConfig,
        mut switch: Box<dyn ViscositySwitch<D>>,
    ) -> Result<Self, CheckpointError> {
        let name = path.display().to_string();
        let data = std::fs::read(path).map_err(|source| CheckpointError::Io {
            path: name.clone(),
            source,
        })?;
        let bad = |why: String| CheckpointError::Format {
            path: name.clone(),
            why,
        };
        config.validate().map_err(|e| bad(e.to_string()))?;
        let domain = crate::integrator::domain_of::<D>(&config).map_err(|e| bad(e.to_string()))?;
        let mut d = Dec { data: &data, at: 0 };
        if d.take(8).map_err(&bad)? != MAGIC {
            return Err(bad("wrong magic word".into()));
        }
        let version = d.u32().map_err(&bad)?;
        let dim = d.u32().map_err(&bad)?;
        if !(1..=VERSION).contains(&version) || dim as usize != D {
            return Err(bad(format!(
                "version {version}, dimension {dim}; expected 1 to {VERSION}, {D}"
            )));
        }
        let data = if version >= FIRST_CHECKSUMMED {
            let (body, tail) = data.split_at(data.len().saturating_sub(4).max(d.at));
            let saved = tail
                .try_into()
                .map(u32::from_le_bytes)
                .map_err(|_| bad("truncated: no checksum".into()))?;
            let now = crc32fast::hash(body);
            if saved != now {
                return Err(bad(format!(
                    "damaged: checksum {saved:08x} in the file, {now:08x} of its contents"
                )));
            }
            body
        } else {
            &data[..]
        };
        let mut d = Dec { data, at: d.at };
        let n = d.u64().map_err(&bad)? as usize;
        if n == 0 || n.saturating_mul(8) > data.len() {
            return Err(bad(format!("particle count {n} does not fit the file")));
        }
        if d.bytes().map_err(&bad)? != key.parameters.as_bytes() {
            return Err(CheckpointError::Mismatch { path: name });
        }
        if version >= 3 {
            let saved = d.u64().map_err(&bad)?;
            if saved != key.code {
                return Err(CheckpointError::CodeChanged {
                    path: name,
                    saved,
                    now: key.code,
                });
            }
        }
        let mut sim = (|| -> Result<Self, String> {
            let tick = d.u64()?;
            let levels = if version >= 7 {
                d.u32()?
            } else {
                config.max_levels
            };
            if levels < config.max_levels
                || levels > crate::integrator::MAX_DEPTH
                || config.level_cap.is_some_and(|cap| levels > cap)
                || !tick.is_multiple_of(1u64 << levels)
            {
                return Err(format!(
                    "a tick grid of {levels} levels at tick {tick} does not fit max_levels {} and level_cap {:?}",
                    config.max_levels, config.level_cap
                ));
            }
            let refits_since_build = d.u32()?;
            let mut stats = crate::StepStats {
                substeps: d.u64()?,
                particle_updates: d.u64()?,
                interactions: d.u64()?,
                av_dissipated: d.f64()?,
                ..Default::default()
            };
            if version >= 3 {
                let seconds = d.f64s(7)?;
                stats.phase_seconds = crate::PhaseSeconds::from_array(
                    seconds
                        .try_into()
                        .map_err(|_| "phase times: 7 values expected")?,
                );
                stats.untimed_updates = d.u64()?;
                if version >= 4 {
                    let mut counts = [0u64; 5];
                    for c in counts.iter_mut() {
                        *c = d.u64()?;
                    }
                    stats.step_criteria = crate::StepCriteria::from_array(counts);
                }
            } else {
                // Older files kept no timings: the updates so far were not timed.
                stats.untimed_updates = stats.particle_updates;
            }
            let masses = d.len(point_masses.len())?;
            if masses != point_masses.len() {
                return Err(format!(
                    "{masses} point masses in the file, {} in the experiment",
                    point_masses.len()
                ));
            }
            let mut accreted = Vec::new();
            for _ in 0..masses {
                let particles = d.u64()? as usize;
                let mass = d.f64()?;
                let momentum = d.vectors::<D>(1)?[0];
                accreted.push(Accretion {
                    particles,
                    mass,
                    momentum,
                });
            }
            let mut point_masses = point_masses;
            let mut bodies = Vec::with_capacity(masses);
            for (k, m) in point_masses.iter_mut().enumerate() {
                let saved = if version >= 2 { d.u32()? } else { 0 };
                let Some(mut body) = Body::<D>::of(m) else {
                    if saved != 0 {
                        return Err(format!("point mass {k} is integrated in the file only"));
                    }
                    bodies.push(None);
                    continue;
                };
                if saved != 1 {
                    return Err(format!(
                        "point mass {k}: integrated, but no state in the file"
                    ));
                }
                m.mass = d.f64()?;
                let v = d.vectors::<D>(4)?;
                (body.position, body.velocity) = (v[0], v[1]);
                (body.velocity_half, body.acceleration) = (v[2], v[3]);
                body.level = d.u32()?;
                if body.level > levels {
                    return Err("a block level exceeds the tick grid's depth".into());
                }
                body.step_start = d.u64()?;
                bodies.push(Some(body));
            }
            let id = d.u32s(n)?;
            let position = d.vectors(n)?;
            let velocity = d.vectors(n)?;
            let mass = d.scalars(n)?;
            let mut particles =
                crate::Particles::new(position, velocity, mass, 1.0).map_err(|e| e.to_string())?;
            particles.id = id;
            particles.smoothing_length = d.scalars(n)?;
            particles.density = d.scalars(n)?;
            particles.omega = d.scalars(n)?;
            particles.pressure = d.scalars(n)?;
            particles.sound_speed = d.scalars(n)?;
            particles.acceleration = d.vectors(n)?;
            particles.av_heating = d.scalars(n)?;
            particles.velocity_gradient = d.matrices(n)?;
            particles.velocity_gradient_exact = d.matrices(n)?;
            particles.acceleration_gradient_exact = d.matrices(n)?;
            particles.signal_speed = d.scalars(n)?;
            particles.av_multiplier = d.scalars(n)?;
            particles.neighbour_count = d.u32s(n)?;
            let level = d.u32s(n)?;
            if level.iter().any(|&l| l > levels) {
                return Err("a block level exceeds the tick grid's depth".into());
            }
            let step_start = (0..n).map(|_| d.u64()).collect::<Result<Vec<_>, _>>()?;
            let velocity_half = d.vectors(n)?;
            let state = d.f64s(data.len() / 8)?;
            let order_len = d.len(n)?;
            let order = d.u32s(order_len)?;
            let links_len = d.len(data.len() / 16)?;
            let flat = d.u32s(4 * links_len)?;
            let links: Vec<[u32; 4]> = flat
                .chunks_exact(4)
                .map(|c| [c[0], c[1], c[2], c[3]])
                .collect();
            let substepped = version >= 6 && d.u32()? == 1;
            let wanted = config.point_mass_forces == crate::integrator::PointMassForces::Substepped;
            if substepped != wanted {
                return Err(format!(
                    "the point masses' pull is {} in the file and {} in the configuration",
                    if substepped {
                        "substepped"
                    } else {
                        "in the SPH step"
                    },
                    if wanted {
                        "substepped"
                    } else {
                        "in the SPH step"
                    },
                ));
            }
            let (mut substep_level, mut hydro_acceleration, mut external_acceleration) =
                (Vec::new(), Vec::new(), Vec::new());
            if substepped {
                stats.point_mass_substeps = d.u64()?;
                substep_level = d.u32s(n)?;
                if substep_level
                    .iter()
                    .zip(&level)
                    .any(|(&s, &l)| s > levels || s < l)
                {
                    return Err(
                        "a substep level exceeds the tick grid's depth or is below its level"
                            .into(),
                    );
                }
                hydro_acceleration = d.vectors(n)?;
                external_acceleration = d.vectors(n)?;
            }
            if d.take(8)? != MAGIC {
                return Err("missing end marker".into());
            }
            let tree = if links.is_empty() {
                Tree::default()
            } else {
                Tree::from_topology(
                    order,
                    &links,
                    &particles.position,
                    &particles.smoothing_length,
                )
                .ok_or("tree topology does not fit the particles")?
            };
            switch.init(n);
            switch.restore(&state)?;
            let pair_factors = (0..n)
                .map(|i| crate::particles::pair_factors(&particles, i))
                .collect();
            Ok(Simulation {
                predicted: velocity_half.clone(),
                neighbours: vec![Vec::new(); n],
                pair_factors,
                // As every block starts it (see `Simulation::smoothing_length_rate`).
                smoothing_length_rate: vec![0.0; n],
                particles,
                point_masses,
                config,
                switch,
                tick,
                levels,
                level,
                step_start,
                velocity_half,
                tree,
                refits_since_build,
                stats,
                accreted,
                bodies,
                domain,
                substep_level,
                hydro_acceleration,
                external_acceleration,
            })
        })()
        .map_err(bad)?;
        // The neighbour lists are rebuilt for every particle that becomes active; inactive
        // particles' lists are never read.
        sim.neighbours.shrink_to_fit();
        Ok(sim)
    }
}
