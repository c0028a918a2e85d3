//! Phantom's native dump format, read without Phantom (Price et al. 2018, PASA 35, e031;
//! the format is the one sarracen's `read_phantom` and splash read).
//!
//! A dump is a Fortran unformatted sequential file: every record is framed by a 4-byte
//! marker holding its length in bytes, before and after. In order:
//!
//! 1. the capture pattern `int1, r1, int2, iversion, int3` with int1 = 60769, int2 = 60878,
//!    r1 = int2 as a default real, int3 = 690706: it gives the byte order and the sizes of
//!    the default integer and real (4 or 8 bytes each);
//! 2. the file identifier (100 characters; `F…` a full dump, `S…` a small one);
//! 3. the header: for each of the eight types (default int, int1, int2, int4, int8, default
//!    real, real4, real8) a record with the number of values, then, if it is not zero, a
//!    record of 16-character tags and a record of the values;
//! 4. the number of array blocks; per MPI process, one record per block with its particle
//!    count (int8) and its number of arrays of each type (8 × int4), then, block by block
//!    and type by type, each array as a tag record and a data record. The second block of
//!    each process holds the sink particles (as splash and sarracen read it).
//!
//! A small dump holds single-precision positions and h only (`nfulldump` > 1 writes them
//! between full dumps). A particle with h ≤ 0 has been accreted or killed: it is counted
//! and left out.
//!
//! [`PhantomDump::read`] checks every record's markers against each other and against the
//! length the format implies, so a file that is not a dump, a truncated file or a damaged
//! record gives one [`DumpError`] naming the file and what is wrong, never a panic.

use nalgebra::SVector;
use sph_core::eos::{Radius, SoundSpeed};
use sph_core::units;
use std::fmt;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

/// Why a file could not be read as a Phantom dump: the file and what is wrong with it, on
/// one line.
#[derive(Debug, Clone, PartialEq)]
pub struct DumpError {
    pub path: PathBuf,
    pub what: String,
}

impl fmt::Display for DumpError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path.display(), self.what)
    }
}

impl std::error::Error for DumpError {}

/// A value of the header: Phantom's integers and reals of every width, widened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HeaderValue {
    Int(i64),
    Real(f64),
}

impl HeaderValue {
    pub fn as_f64(self) -> f64 {
        match self {
            HeaderValue::Int(i) => i as f64,
            HeaderValue::Real(x) => x,
        }
    }
}

/// One particle array, widened to 64 bits (a real4 array is exact in f64).
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    Int(Vec<i64>),
    Real(Vec<f64>),
}

impl Column {
    fn len(&self) -> usize {
        match self {
            Column::Int(v) => v.len(),
            Column::Real(v) => v.len(),
        }
    }

    fn extend(&mut self, other: Column) -> bool {
        match (self, other) {
            (Column::Int(a), Column::Int(b)) => a.extend(b),
            (Column::Real(a), Column::Real(b)) => a.extend(b),
            _ => return false,
        }
        true
    }
}

/// The arrays of one kind of particle (gas, or sinks), by tag in file order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Arrays {
    pub len: usize,
    pub columns: Vec<(String, Column)>,
}

impl Arrays {
    /// The array with this tag, if the dump has it.
    pub fn column(&self, tag: &str) -> Option<&Column> {
        self.columns.iter().find(|(t, _)| t == tag).map(|(_, c)| c)
    }

    /// A real array (an integer one is widened), if the dump has it.
    pub fn real(&self, tag: &str) -> Option<Vec<f64>> {
        self.column(tag).map(|c| match c {
            Column::Real(v) => v.clone(),
            Column::Int(v) => v.iter().map(|&i| i as f64).collect(),
        })
    }

    /// Appends another process's block of the same kind (same tags, same types).
    fn append(&mut self, other: Arrays) -> Result<(), String> {
        if self.columns.is_empty() {
            *self = other;
            return Ok(());
        }
        for (tag, column) in other.columns {
            let Some((_, mine)) = self.columns.iter_mut().find(|(t, _)| *t == tag) else {
                return Err(format!("array `{tag}` is in one process's block only"));
            };
            if !mine.extend(column) {
                return Err(format!("array `{tag}` changes type between blocks"));
            }
        }
        self.len += other.len;
        if self.columns.iter().any(|(_, c)| c.len() != self.len) {
            return Err("the processes' blocks hold different arrays".into());
        }
        Ok(())
    }
}

/// Full dump (every array) or small dump (single-precision positions and h only).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DumpKind {
    Full,
    Small,
}

/// A Phantom dump as the file holds it, in Phantom's code units.
#[derive(Debug, Clone, PartialEq)]
pub struct PhantomDump {
    pub path: PathBuf,
    pub file_identifier: String,
    pub kind: DumpKind,
    /// Bytes of the default integer and real (4 or 8).
    pub int_bytes: usize,
    pub real_bytes: usize,
    pub big_endian: bool,
    /// Every header value by tag, in file order (a tag may repeat: `npartoftype` is one
    /// value per particle type, and some tags are written as int4 and int8).
    pub header: Vec<(String, HeaderValue)>,
    pub gas: Arrays,
    pub sinks: Arrays,
}

/// Phantom's code units, in cgs (the header's `udist`, `umass`, `utime`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhantomUnits {
    pub udist_cm: f64,
    pub umass_g: f64,
    pub utime_s: f64,
}

impl PhantomUnits {
    /// Factors from Phantom's code units to ours (au, M_sun, G = 1): length, mass and
    /// time. Both codes set G = 1, so the time factor is sqrt(L³/M): a state converted
    /// with these factors evolves in our units exactly as it does in Phantom's, whatever
    /// the two codes' values of au, M_sun and G in cgs (Phantom's au and M_sun are 1.4e-5
    /// and 3.2e-4 above the IAU values ours use).
    pub fn to_ours(&self) -> (f64, f64, f64) {
        let length = self.udist_cm * 1e-2 / units::AU_M;
        let mass = self.umass_g * 1e-3 / units::MSUN_KG;
        (length, mass, (length.powi(3) / mass).sqrt())
    }

    /// Newton's constant the three units imply, G = udist³ / (umass utime²), in SI.
    pub fn implied_gravitational_constant_si(&self) -> f64 {
        let (l, m, t) = (self.udist_cm * 1e-2, self.umass_g * 1e-3, self.utime_s);
        l.powi(3) / (m * t * t)
    }
}

/// A dump's particles in our code units (au, M_sun, G = 1), in the column order of the file.
#[derive(Debug, Clone, PartialEq)]
pub struct DumpParticles {
    /// Time (code units) and in years.
    pub time: f64,
    pub time_years: f64,
    pub position: Vec<SVector<f64, 3>>,
    /// `None` for a small dump.
    pub velocity: Option<Vec<SVector<f64, 3>>>,
    pub smoothing_length: Vec<f64>,
    pub mass: Vec<f64>,
    /// Phantom's per-particle AV parameter α_i, where the dump has it.
    pub alpha: Option<Vec<f64>>,
    /// Particles with h ≤ 0 (accreted or killed), left out of the arrays above.
    pub inactive: usize,
    /// Phantom's particle identity (`iorig`, from 1) of each particle above and of each
    /// inactive one, in file order: the position in the file where the dump has no `iorig`
    /// array.
    pub iorig: Vec<i64>,
    pub inactive_iorig: Vec<i64>,
    pub hfact: f64,
    pub sinks: Vec<Sink>,
    /// The isothermal sound speed of the dump's equation of state, in our units: `ieos` =
    /// 1, c² = polyk; `ieos` = 3 (locally isothermal), c² = polyk r^(−2 qfacdisc), with
    /// polyk = 2/3 `RK2` (the header keeps 3/2 polyk), r the spherical radius as in
    /// Phantom's `eos.f90` ([`Radius::Spherical`]). `None` for any other equation of state.
    pub sound_speed: Option<SoundSpeed>,
    /// Phantom's `iexternalforce` (0: none, 1: a central point mass).
    pub external_force: i64,
    /// The factors that converted the dump to our units: length, mass, time
    /// ([`PhantomUnits::to_ours`]), for quantities the dump's inputs give in its units.
    pub to_ours: (f64, f64, f64),
}

/// A sink particle (Phantom's point mass integrated with the gas).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sink {
    pub position: SVector<f64, 3>,
    pub velocity: Option<SVector<f64, 3>>,
    pub mass: f64,
    /// The sink's accretion radius (its `h` array).
    pub accretion_radius: f64,
}

const CAPTURE_INT1: i64 = 60769;
const CAPTURE_INT2: i64 = 60878;
const CAPTURE_INT3: i64 = 690706;
/// The eight data types of the header and of the arrays, in file order: default int, int1,
/// int2, int4, int8, default real, real4, real8.
const TYPE_NAMES: [&str; 8] = [
    "default integer",
    "int1",
    "int2",
    "int4",
    "int8",
    "default real",
    "real4",
    "real8",
];
/// More header values of one type than this is a damaged count, not a dump.
const MAX_HEADER_VALUES: i64 = 100_000;
/// More array blocks than this is a damaged count (Phantom writes 2 per MPI process).
const MAX_BLOCKS: i64 = 1 << 20;

/// Fortran records of a file, each checked against its end marker and the file's length.
struct Records<R> {
    input: R,
    offset: u64,
    length: u64,
    big_endian: bool,
}

impl<R: Read + Seek> Records<R> {
    fn u32_of(&self, b: [u8; 4]) -> u32 {
        if self.big_endian {
            u32::from_be_bytes(b)
        } else {
            u32::from_le_bytes(b)
        }
    }

    fn read_exact(&mut self, buf: &mut [u8], what: &dyn Fn() -> String) -> Result<(), String> {
        self.input
            .read_exact(buf)
            .map_err(|e| format!("reading {} at byte {}: {e}", what(), self.offset))?;
        self.offset += buf.len() as u64;
        Ok(())
    }

    /// The length of the next record, after checking that all of it is in the file.
    fn open(&mut self, what: &dyn Fn() -> String) -> Result<u64, String> {
        let start = self.offset;
        if start + 4 > self.length {
            return Err(format!(
                "truncated: the file ends ({} bytes) where {} should start",
                self.length,
                what()
            ));
        }
        let mut marker = [0u8; 4];
        self.read_exact(&mut marker, what)?;
        let n = self.u32_of(marker) as u64;
        if start + 8 + n > self.length {
            return Err(format!(
                "truncated: {} at byte {start} is {n} bytes long, but the file ends {} bytes after its marker",
                what(),
                self.length - start - 4
            ));
        }
        Ok(n)
    }

    fn close(&mut self, n: u64, start: u64, what: &dyn Fn() -> String) -> Result<(), String> {
        let mut marker = [0u8; 4];
        self.read_exact(&mut marker, what)?;
        let end = self.u32_of(marker) as u64;
        if end != n {
            return Err(format!(
                "damaged: {} at byte {start}: its record markers disagree ({n} bytes before, {end} after)",
                what()
            ));
        }
        Ok(())
    }

    /// The next record's bytes, which must number `expected` if given.
    fn record(
        &mut self,
        expected: Option<u64>,
        what: &dyn Fn() -> String,
    ) -> Result<Vec<u8>, String> {
        let start = self.offset;
        let n = self.open(what)?;
        if let Some(e) = expected
            && e != n
        {
            return Err(format!(
                "damaged: {} at byte {start} is {n} bytes long, the format gives it {e}",
                what()
            ));
        }
        let mut body = vec![0u8; n as usize];
        self.read_exact(&mut body, what)?;
        self.close(n, start, what)?;
        Ok(body)
    }
}

/// Reads fixed-width numbers from a record's bytes in the file's byte order.
struct Numbers<'a> {
    bytes: &'a [u8],
    big_endian: bool,
}

impl Numbers<'_> {
    fn chunk<const N: usize>(&self, k: usize) -> [u8; N] {
        let mut b = [0u8; N];
        b.copy_from_slice(&self.bytes[k * N..(k + 1) * N]);
        if self.big_endian {
            b.reverse();
        }
        b
    }

    /// The k-th integer of width `bytes` (1, 2, 4 or 8).
    fn int(&self, bytes: usize, k: usize) -> i64 {
        match bytes {
            1 => i8::from_le_bytes(self.chunk::<1>(k)) as i64,
            2 => i16::from_le_bytes(self.chunk::<2>(k)) as i64,
            4 => i32::from_le_bytes(self.chunk::<4>(k)) as i64,
            _ => i64::from_le_bytes(self.chunk::<8>(k)),
        }
    }

    /// The k-th real of width `bytes` (4 or 8).
    fn real(&self, bytes: usize, k: usize) -> f64 {
        match bytes {
            4 => f32::from_le_bytes(self.chunk::<4>(k)) as f64,
            _ => f64::from_le_bytes(self.chunk::<8>(k)),
        }
    }
}

/// Sixteen-character tags, trimmed; `None` if one is not printable ASCII.
fn tags(bytes: &[u8]) -> Option<Vec<String>> {
    bytes
        .chunks(16)
        .map(|t| {
            let s = std::str::from_utf8(t).ok()?;
            s.chars()
                .all(|c| c.is_ascii_graphic() || c == ' ')
                .then(|| s.trim().to_string())
        })
        .collect()
}

impl PhantomDump {
    /// Reads the dump at `path`.
    pub fn read(path: &Path) -> Result<Self, DumpError> {
        let error = |what: String| DumpError {
            path: path.to_path_buf(),
            what,
        };
        let file = std::fs::File::open(path).map_err(|e| error(format!("cannot open: {e}")))?;
        let length = file
            .metadata()
            .map_err(|e| error(format!("cannot read its size: {e}")))?
            .len();
        Self::from_reader(std::io::BufReader::new(file), length, path)
    }

    /// Reads a dump of `length` bytes from `input`; `path` names it in errors.
    pub fn from_reader<R: Read + Seek>(
        mut input: R,
        length: u64,
        path: &Path,
    ) -> Result<Self, DumpError> {
        input.seek(SeekFrom::Start(0)).map_err(|e| DumpError {
            path: path.to_path_buf(),
            what: format!("cannot read: {e}"),
        })?;
        parse(input, length, path).map_err(|what| DumpError {
            path: path.to_path_buf(),
            what,
        })
    }

    /// The first header value with this tag.
    pub fn header_value(&self, tag: &str) -> Option<HeaderValue> {
        self.header.iter().find(|(t, _)| t == tag).map(|(_, v)| *v)
    }

    /// Every header value with this tag, in file order (e.g. `massoftype`, one per type).
    pub fn header_values(&self, tag: &str) -> Vec<HeaderValue> {
        self.header
            .iter()
            .filter(|(t, _)| t == tag)
            .map(|(_, v)| *v)
            .collect()
    }

    fn error(&self, what: String) -> DumpError {
        DumpError {
            path: self.path.clone(),
            what,
        }
    }

    /// A real header value that must be present and finite.
    pub fn header_real(&self, tag: &str) -> Result<f64, DumpError> {
        let v = self
            .header_value(tag)
            .ok_or_else(|| self.error(format!("the header has no `{tag}`")))?
            .as_f64();
        if !v.is_finite() {
            return Err(self.error(format!("the header's `{tag}` is {v}")));
        }
        Ok(v)
    }

    pub fn units(&self) -> Result<PhantomUnits, DumpError> {
        let units = PhantomUnits {
            udist_cm: self.header_real("udist")?,
            umass_g: self.header_real("umass")?,
            utime_s: self.header_real("utime")?,
        };
        for (tag, v) in [
            ("udist", units.udist_cm),
            ("umass", units.umass_g),
            ("utime", units.utime_s),
        ] {
            if v <= 0.0 {
                return Err(self.error(format!("the header's `{tag}` is {v}, not positive")));
            }
        }
        Ok(units)
    }

    /// The particles of the dump in our code units. `need_velocities`: a small dump (no
    /// velocities) is an error rather than `velocity: None`.
    pub fn particles(&self, need_velocities: bool) -> Result<DumpParticles, DumpError> {
        let units = self.units()?;
        // Both codes set G = 1 in their code units; a dump whose three units do not is
        // converted wrongly by the factors below, so it is refused.
        let g_ratio = units.implied_gravitational_constant_si() / units::G_SI;
        if (g_ratio - 1.0).abs() > 1e-3 {
            return Err(self.error(format!(
                "its units (udist, umass, utime) give G = {:.6e} m³/(kg s²), not Newton's constant: only code units with G = 1 are read",
                units.implied_gravitational_constant_si()
            )));
        }
        let (length, mass_factor, time_factor) = units.to_ours();
        let velocity_factor = length / time_factor;
        let gas = &self.gas;
        let column = |tag: &str| -> Result<Vec<f64>, DumpError> {
            gas.real(tag)
                .ok_or_else(|| self.error(format!("the gas has no `{tag}` array")))
        };
        let h = column("h")?;
        let active: Vec<usize> = (0..gas.len).filter(|&i| h[i] > 0.0).collect();
        let pick = |v: &[f64], factor: f64| active.iter().map(|&i| v[i] * factor).collect();
        let vector_of = |tags: [&str; 3], factor: f64| -> Result<Vec<_>, DumpError> {
            let [a, b, c] = tags.map(&column);
            let (a, b, c) = (a?, b?, c?);
            let v: Vec<SVector<f64, 3>> = active
                .iter()
                .map(|&i| SVector::<f64, 3>::new(a[i], b[i], c[i]) * factor)
                .collect();
            if let Some(k) = v.iter().position(|x| !x.iter().all(|c| c.is_finite())) {
                return Err(self.error(format!(
                    "particle {} has a non-finite {}",
                    active[k] + 1,
                    tags.join("/")
                )));
            }
            Ok(v)
        };
        let position = vector_of(["x", "y", "z"], length)?;
        let has_velocities = ["vx", "vy", "vz"].iter().all(|t| gas.column(t).is_some());
        let velocity = if has_velocities {
            Some(vector_of(["vx", "vy", "vz"], velocity_factor)?)
        } else if need_velocities {
            return Err(self.error(match self.kind {
                DumpKind::Small => "a small dump (positions and h only): the velocities this needs are in full dumps (Phantom's nfulldump = 1 writes only those)".into(),
                DumpKind::Full => "a full dump without vx, vy, vz arrays".into(),
            }));
        } else {
            None
        };
        if let Some(k) = h.iter().position(|x| !x.is_finite()) {
            return Err(self.error(format!("particle {} has a non-finite h", k + 1)));
        }
        let mass = self.particle_masses(&active)?;
        let identity: Vec<i64> = match gas.column("iorig") {
            Some(Column::Int(v)) => v.clone(),
            Some(Column::Real(v)) => v.iter().map(|&x| x as i64).collect(),
            None => (1..=gas.len as i64).collect(),
        };
        let inactive_iorig = (0..gas.len)
            .filter(|&i| h[i] <= 0.0)
            .map(|i| identity[i])
            .collect();
        let hfact = self.header_real("hfact")?;
        if hfact <= 0.0 {
            return Err(self.error(format!("the header's `hfact` is {hfact}, not positive")));
        }
        let time = self.header_real("time")? * time_factor;
        let int = |tag: &str| match self.header_value(tag) {
            Some(HeaderValue::Int(i)) => i,
            _ => 0,
        };
        let polyk = self.header_value("RK2").map(|v| v.as_f64() * 2.0 / 3.0);
        let sound_speed = match (int("ieos"), polyk) {
            (1, Some(k)) if k >= 0.0 => Some(SoundSpeed::Uniform {
                sound_speed: k.sqrt() * velocity_factor,
            }),
            (3, Some(k)) if k >= 0.0 => Some(SoundSpeed::PowerLaw {
                sound_speed: k.sqrt() * velocity_factor,
                reference_radius: length,
                power: self.header_real("qfacdisc")?,
                radius: Radius::Spherical,
            }),
            _ => None,
        };
        Ok(DumpParticles {
            time,
            time_years: units::code_to_years(time),
            position,
            velocity,
            smoothing_length: pick(&h, length),
            mass: mass.into_iter().map(|m| m * mass_factor).collect(),
            alpha: gas.real("alpha").map(|a| pick(&a, 1.0)),
            inactive: gas.len - active.len(),
            iorig: active.iter().map(|&i| identity[i]).collect(),
            inactive_iorig,
            hfact,
            sinks: self.sink_particles(length, mass_factor, velocity_factor)?,
            sound_speed,
            external_force: int("iexternalforce"),
            to_ours: (length, mass_factor, time_factor),
        })
    }

    /// Each active particle's mass (Phantom's code units): `massoftype` of its type, the
    /// type from the `itype` array where there is one (1 = gas).
    fn particle_masses(&self, active: &[usize]) -> Result<Vec<f64>, DumpError> {
        let mass_of_type: Vec<f64> = self
            .header_values("massoftype")
            .iter()
            .map(|v| v.as_f64())
            .collect();
        let types: Vec<i64> = match self.gas.column("itype") {
            Some(Column::Int(t)) => active.iter().map(|&i| t[i]).collect(),
            _ => vec![1; active.len()],
        };
        types
            .iter()
            .zip(active)
            .map(|(&t, &i)| {
                let m = usize::try_from(t - 1)
                    .ok()
                    .and_then(|k| mass_of_type.get(k))
                    .copied()
                    .ok_or_else(|| {
                        self.error(format!(
                            "particle {} is of type {t}, whose mass the header does not give",
                            i + 1
                        ))
                    })?;
                if !(m.is_finite() && m > 0.0) {
                    return Err(self.error(format!(
                        "the header's mass of particle type {t} is {m}, not positive"
                    )));
                }
                Ok(m)
            })
            .collect()
    }

    fn sink_particles(
        &self,
        length: f64,
        mass_factor: f64,
        velocity_factor: f64,
    ) -> Result<Vec<Sink>, DumpError> {
        let s = &self.sinks;
        if s.len == 0 {
            return Ok(Vec::new());
        }
        let get = |tag: &str| {
            s.real(tag)
                .ok_or_else(|| self.error(format!("the sink particles have no `{tag}` array")))
        };
        let (x, y, z, m, h) = (get("x")?, get("y")?, get("z")?, get("m")?, get("h")?);
        let v = match (s.real("vx"), s.real("vy"), s.real("vz")) {
            (Some(a), Some(b), Some(c)) => Some((a, b, c)),
            _ => None,
        };
        Ok((0..s.len)
            .map(|k| Sink {
                position: SVector::<f64, 3>::new(x[k], y[k], z[k]) * length,
                velocity: v
                    .as_ref()
                    .map(|(a, b, c)| SVector::<f64, 3>::new(a[k], b[k], c[k]) * velocity_factor),
                mass: m[k] * mass_factor,
                accretion_radius: h[k] * length,
            })
            .collect())
    }
}

fn parse<R: Read + Seek>(input: R, length: u64, path: &Path) -> Result<PhantomDump, String> {
    let mut rec = Records {
        input,
        offset: 0,
        length,
        big_endian: false,
    };
    // The capture pattern: its length gives the default sizes, its values the byte order.
    if length < 4 {
        return Err(format!(
            "not a Phantom dump: {length} bytes, too short for the capture pattern"
        ));
    }
    let mut marker = [0u8; 4];
    rec.read_exact(&mut marker, &|| "the capture pattern".into())?;
    let sizes = |n: u32| match n {
        24 => Some((4, 8)),
        20 => Some((4, 4)),
        40 => Some((8, 8)),
        36 => Some((8, 4)),
        _ => None,
    };
    let (n, big_endian) = match (
        sizes(u32::from_le_bytes(marker)),
        sizes(u32::from_be_bytes(marker)),
    ) {
        (Some(_), _) => (u32::from_le_bytes(marker), false),
        (None, Some(_)) => (u32::from_be_bytes(marker), true),
        _ => {
            return Err("not a Phantom dump: the first record is not Phantom's capture pattern (60769, 60878, 690706)".into());
        }
    };
    let (int_bytes, real_bytes) = sizes(n).expect("matched above");
    rec.big_endian = big_endian;
    rec.input
        .seek(SeekFrom::Start(0))
        .map_err(|e| format!("cannot read: {e}"))?;
    rec.offset = 0;
    let not_a_dump = || {
        "not a Phantom dump: the first record is not Phantom's capture pattern (60769, 60878, 690706)".to_string()
    };
    let capture = rec
        .record(Some(n as u64), &|| "the capture pattern".into())
        .map_err(|_| not_a_dump())?;
    let numbers = Numbers {
        bytes: &capture,
        big_endian,
    };
    let int1 = numbers.int(int_bytes, 0);
    let r1 = Numbers {
        bytes: &capture[int_bytes..int_bytes + real_bytes],
        big_endian,
    }
    .real(real_bytes, 0);
    let tail = Numbers {
        bytes: &capture[int_bytes + real_bytes..],
        big_endian,
    };
    let (int2, int3) = (tail.int(int_bytes, 0), tail.int(int_bytes, 2));
    if int1 != CAPTURE_INT1 || int2 != CAPTURE_INT2 || int3 != CAPTURE_INT3 || r1 != int2 as f64 {
        return Err(not_a_dump());
    }

    let ident = rec.record(None, &|| "the file identifier".into())?;
    let file_identifier = String::from_utf8_lossy(&ident).trim().to_string();
    let kind = match file_identifier.as_bytes() {
        [b'F', b'T', ..] => DumpKind::Full,
        [b'S', b'T', ..] => DumpKind::Small,
        [b'F' | b'S', ..] => {
            return Err(format!(
                "an untagged dump (identifier `{file_identifier}`), the format of Phantom before 2017: not read"
            ));
        }
        _ => {
            return Err(format!(
                "damaged: the file identifier `{file_identifier}` is neither a full (FT…) nor a small (ST…) dump's"
            ));
        }
    };

    // The header, type by type.
    let widths = [int_bytes, 1, 2, 4, 8, real_bytes, 4, 8];
    let mut header = Vec::new();
    for (k, &bytes) in widths.iter().enumerate() {
        let name = TYPE_NAMES[k];
        let count = rec.record(Some(4), &|| format!("the count of {name} header values"))?;
        let count = Numbers {
            bytes: &count,
            big_endian,
        }
        .int(4, 0);
        if !(0..=MAX_HEADER_VALUES).contains(&count) {
            return Err(format!(
                "damaged: the header claims {count} {name} values (0 to {MAX_HEADER_VALUES} allowed)"
            ));
        }
        if count == 0 {
            continue;
        }
        let c = count as u64;
        let tag_bytes = rec.record(Some(16 * c), &|| format!("the {name} header tags"))?;
        let names = tags(&tag_bytes)
            .ok_or_else(|| format!("damaged: the {name} header tags are not ASCII text"))?;
        let values = rec.record(Some(bytes as u64 * c), &|| {
            format!("the {name} header values")
        })?;
        let numbers = Numbers {
            bytes: &values,
            big_endian,
        };
        for (j, tag) in names.into_iter().enumerate() {
            let v = if k < 5 {
                HeaderValue::Int(numbers.int(bytes, j))
            } else {
                HeaderValue::Real(numbers.real(bytes, j))
            };
            header.push((tag, v));
        }
    }
    let processes = header
        .iter()
        .find(|(t, _)| t == "nblocks")
        .map(|(_, v)| v.as_f64() as i64)
        .unwrap_or(1);

    // The arrays.
    let total = rec.record(Some(4), &|| "the number of array blocks".into())?;
    let total = Numbers {
        bytes: &total,
        big_endian,
    }
    .int(4, 0);
    if !(1..=MAX_BLOCKS).contains(&total) || processes < 1 || total % processes != 0 {
        return Err(format!(
            "damaged: {total} array blocks for {processes} processes (a positive multiple of the processes is expected)"
        ));
    }
    let per_process = (total / processes) as usize;
    let (mut gas, mut sinks) = (Arrays::default(), Arrays::default());
    for process in 0..processes as usize {
        let mut blocks = Vec::with_capacity(per_process);
        for b in 0..per_process {
            let what = || format!("the size record of array block {}", b + 1);
            let head = rec.record(Some(40), &what)?;
            let numbers = Numbers {
                bytes: &head,
                big_endian,
            };
            let particles = numbers.int(8, 0);
            let counts = Numbers {
                bytes: &head[8..],
                big_endian,
            };
            let arrays: Vec<i64> = (0..8).map(|k| counts.int(4, k)).collect();
            if particles < 0 || arrays.iter().any(|&a| !(0..=1000).contains(&a)) {
                return Err(format!(
                    "damaged: array block {} claims {particles} particles and {arrays:?} arrays of each type",
                    b + 1
                ));
            }
            // Each array is a 16-byte tag and its data, each framed by two markers.
            let needed: i64 = arrays
                .iter()
                .zip(widths)
                .map(|(&a, w)| {
                    a.saturating_mul(24_i64.saturating_add((w as i64).saturating_mul(particles)))
                })
                .fold(0, i64::saturating_add);
            let left = (length - rec.offset) as i64;
            if needed > left {
                return Err(format!(
                    "truncated or damaged: array block {} ({particles} particles, {} arrays) needs {needed} bytes, {left} are left",
                    b + 1,
                    arrays.iter().sum::<i64>()
                ));
            }
            blocks.push((particles as usize, arrays));
        }
        for (b, (particles, arrays)) in blocks.into_iter().enumerate() {
            let mut block = Arrays {
                len: particles,
                columns: Vec::new(),
            };
            for (k, &count) in arrays.iter().enumerate() {
                let bytes = widths[k];
                for _ in 0..count {
                    let name = TYPE_NAMES[k];
                    let tag = rec.record(Some(16), &|| {
                        format!("a {name} array tag of block {}", b + 1)
                    })?;
                    let tag = tags(&tag)
                        .and_then(|t| t.into_iter().next())
                        .ok_or_else(|| {
                            format!(
                                "damaged: an array tag of block {} at byte {} is not ASCII text",
                                b + 1,
                                rec.offset - 20
                            )
                        })?;
                    let data = rec.record(Some((bytes * particles) as u64), &|| {
                        format!("array `{tag}` of block {}", b + 1)
                    })?;
                    let numbers = Numbers {
                        bytes: &data,
                        big_endian,
                    };
                    let column = if k < 5 {
                        Column::Int((0..particles).map(|i| numbers.int(bytes, i)).collect())
                    } else {
                        Column::Real((0..particles).map(|i| numbers.real(bytes, i)).collect())
                    };
                    block.columns.push((tag, column));
                }
            }
            if b == 1 {
                // Every process repeats the sinks.
                if process == 0 {
                    sinks = block;
                }
            } else if block.len > 0 || gas.columns.is_empty() {
                gas.append(block).map_err(|e| format!("damaged: {e}"))?;
            }
        }
    }
    Ok(PhantomDump {
        path: path.to_path_buf(),
        file_identifier,
        kind,
        int_bytes,
        real_bytes,
        big_endian,
        header,
        gas,
        sinks,
    })
}
