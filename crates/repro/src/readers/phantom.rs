//! Phantom's native dumps (full and small) as a [`SnapshotReader`]: the dump parsed by
//! [`super::phantom_dump`], its units converted to ours, with the notes a summary prints
//! (the units, the star as an external potential, sink particles, the equation of state).

use super::phantom_dump::{DumpKind, PhantomDump};
use super::{AnySnapshot, SnapshotParticles, SnapshotReader, Wanted};
use sph_core::eos::SoundSpeed;
use std::path::Path;

/// Phantom's dumps.
pub struct Phantom;

/// A Fortran record's length marker as Phantom's first record has it: the capture pattern
/// `int1, r1, int2, iversion, int3` with 4- or 8-byte integers and reals (20, 24, 36 or 40
/// bytes), followed by int1 = 60769, in either byte order.
fn capture_pattern_starts(head: &[u8], big_endian: bool) -> bool {
    let word = |b: &[u8]| -> Option<u64> {
        let a: [u8; 4] = b.get(..4)?.try_into().ok()?;
        Some(if big_endian {
            u32::from_be_bytes(a)
        } else {
            u32::from_le_bytes(a)
        } as u64)
    };
    let Some(length) = word(head) else {
        return false;
    };
    if ![20, 24, 36, 40].contains(&length) {
        return false;
    }
    // int1 in the record's first 4 bytes (a 4-byte integer, or the low half of an 8-byte one
    // in little-endian order, the high half of it in big-endian order).
    let first = word(&head[4..]);
    let second = word(head.get(8..).unwrap_or(&[]));
    let int_bytes_8 = length == 36 || length == 40;
    match (big_endian, int_bytes_8) {
        (false, _) => first == Some(60769),
        (true, false) => first == Some(60769),
        (true, true) => first == Some(0) && second == Some(60769),
    }
}

impl SnapshotReader for Phantom {
    fn format(&self) -> &'static str {
        "Phantom dump"
    }

    fn recognises(&self, head: &[u8]) -> bool {
        capture_pattern_starts(head, false) || capture_pattern_starts(head, true)
    }

    fn read(&self, path: &Path, wanted: Wanted) -> anyhow::Result<AnySnapshot> {
        Ok(AnySnapshot::Three(read(path, wanted)?))
    }
}

/// A Phantom dump's particles (3D), with the notes its summary prints.
pub fn read(path: &Path, wanted: Wanted) -> anyhow::Result<SnapshotParticles<3>> {
    let dump = PhantomDump::read(path)?;
    let p = dump.particles(wanted == Wanted::Everything).map_err(|e| {
        if dump.kind == DumpKind::Small {
            anyhow::anyhow!("{e}; --positions-only measures Σ(R), h and δA± alone")
        } else {
            e.into()
        }
    })?;
    let (l, m, t) = p.to_ours;
    let mut notes = vec![format!(
        "Phantom's units (udist {:.6e} cm, umass {:.6e} g) are converted to ours (au, M_sun, G = 1) by ×{l:.9} in length, ×{m:.9} in mass and ×{t:.9} in time.",
        dump.header_real("udist")?,
        dump.header_real("umass")?
    )];
    if p.external_force != 0 {
        notes.push(format!(
            "iexternalforce = {}: the star is an external potential, not a particle of the dump.",
            p.external_force
        ));
    }
    for s in &p.sinks {
        notes.push(format!(
            "sink particle of {:.6} M_sun at ({:.4}, {:.4}, {:.4}) au, accretion radius {:.4} au",
            s.mass, s.position[0], s.position[1], s.position[2], s.accretion_radius
        ));
    }
    let sound_speed = p.sound_speed.unwrap_or_else(|| {
        notes.push(
            "The equation of state is not isothermal: B's 10⁻⁴ c/h term is left out (c = 0)."
                .into(),
        );
        SoundSpeed::Uniform { sound_speed: 0.0 }
    });
    Ok(SnapshotParticles {
        path: path.to_path_buf(),
        format: format!(
            "Phantom {} dump (`{}`), default real of {} bytes",
            match dump.kind {
                DumpKind::Full => "full",
                DumpKind::Small => "small",
            },
            dump.file_identifier,
            dump.real_bytes
        ),
        notes,
        time_years: p.time_years,
        position: p.position,
        velocity: p.velocity,
        mass: p.mass,
        smoothing_length: p.smoothing_length,
        hfact: p.hfact,
        sound_speed,
        inactive: p.inactive,
    })
}
