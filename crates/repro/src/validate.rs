//! Validation of experiment files at the boundary: every key of every kind is checked before
//! anything is allocated or run, and a refusal names the file, the key, the value and the
//! allowed range ([`ConfigError::Invalid`]).
//!
//! Three layers, in order:
//! 1. [`parse`]: the TOML text, then every number in it must be finite (whatever key it is
//!    under), then serde with `deny_unknown_fields` (types, missing and unknown keys);
//! 2. each kind's `validate(&Checker)`: ranges, element by element for arrays, relations
//!    between keys, memory needed by particle counts, unique case labels;
//! 3. the same `validate` again on the experiment at the CI scale (`[scale.ci]` applied),
//!    with `[scale.ci]`'s own keys checked by name first.
//!
//! [`check_file`] runs all of this for any kind (`cargo xtask check`).

use crate::config::ConfigError;
use serde::de::DeserializeOwned;
use sph_core::SphError;
use std::collections::HashMap;
use std::fmt::Display;
use std::path::Path;
use switches::SwitchConfig;

/// Longest simulated time a file may ask for (years): the paper's longest run is 470 yr;
/// a thousand times that is still a finite wait.
pub const MAX_DURATION_YEARS: f64 = 1e6;

/// Most samples (duration over sample interval) a run may record.
pub const MAX_SAMPLES: f64 = 1e7;

/// Approximate memory per particle of a 2D run (bytes), measured as the resident size of a
/// 100 000-particle planet-disc run (200 MB) over its particle number.
pub const BYTES_PER_PARTICLE: f64 = 2048.0;

/// Most particles a file may ask for, whatever the memory.
pub const MAX_PARTICLES: usize = 1 << 30;

/// The worker threads `--threads` may ask for.
pub const MAX_THREADS: usize = 1024;

/// This machine's memory (bytes), from /proc/meminfo (read once); 16 GiB where it cannot be
/// read.
pub fn machine_memory_bytes() -> f64 {
    static MEMORY: std::sync::OnceLock<f64> = std::sync::OnceLock::new();
    *MEMORY.get_or_init(read_machine_memory)
}

fn read_machine_memory() -> f64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|text| {
            text.lines()
                .find(|l| l.starts_with("MemTotal:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kib| kib.parse::<f64>().ok())
        })
        .map_or(16.0 * (1u64 << 30) as f64, |kib| kib * 1024.0)
}

fn human_bytes(b: f64) -> String {
    const UNITS: [&str; 6] = ["B", "KiB", "MiB", "GiB", "TiB", "PiB"];
    let mut v = b;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    format!("{v:.1} {}", UNITS[u])
}

/// A case label as a file name: ASCII letters and digits kept, the `#` of a realisation's
/// number (never in a file's labels) as `.`, everything else `_`.
pub fn file_label(label: &str) -> String {
    label
        .chars()
        .map(|c| match c {
            c if c.is_ascii_alphanumeric() => c,
            '#' => '.',
            _ => '_',
        })
        .collect()
}

/// Makes the errors of one file; `ci` marks the pass over the experiment at the CI scale.
pub struct Checker<'a> {
    pub file: &'a Path,
    ci: bool,
}

impl<'a> Checker<'a> {
    pub fn new(file: &'a Path) -> Self {
        Self { file, ci: false }
    }

    /// The checker for the experiment with `[scale.ci]` applied: its errors say so.
    pub fn at_ci_scale(&self) -> Self {
        Self {
            file: self.file,
            ci: true,
        }
    }

    /// The error for `key` = `value`, allowed `allowed`.
    pub fn invalid(
        &self,
        key: &str,
        value: impl Display,
        allowed: impl Into<String>,
    ) -> ConfigError {
        let mut allowed = allowed.into();
        if self.ci {
            allowed.push_str(" (at --scale ci, with [scale.ci] applied)");
        }
        ConfigError::Invalid {
            file: self.file.to_owned(),
            key: key.to_owned(),
            value: value.to_string(),
            allowed,
        }
    }

    /// A finite number for which `ok` holds.
    pub fn real(&self, key: &str, v: f64, ok: bool, allowed: &str) -> Result<(), ConfigError> {
        if ok && v.is_finite() {
            Ok(())
        } else {
            Err(self.invalid(key, v, allowed))
        }
    }

    /// A finite number in [lo, hi].
    pub fn within(&self, key: &str, v: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
        self.real(key, v, (lo..=hi).contains(&v), &format!("[{lo}, {hi}]"))
    }

    /// A finite number in (0, hi].
    pub fn positive_up_to(&self, key: &str, v: f64, hi: f64) -> Result<(), ConfigError> {
        self.real(key, v, v > 0.0 && v <= hi, &format!("(0, {hi}]"))
    }

    /// A count in [lo, hi].
    pub fn count(&self, key: &str, n: usize, lo: usize, hi: usize) -> Result<(), ConfigError> {
        if (lo..=hi).contains(&n) {
            Ok(())
        } else {
            Err(self.invalid(key, n, format!("[{lo}, {hi}]")))
        }
    }

    /// A particle number: at least 100, and no more than this machine's memory holds (at
    /// about [`BYTES_PER_PARTICLE`] each).
    pub fn particles(&self, key: &str, n: usize) -> Result<(), ConfigError> {
        let memory = machine_memory_bytes();
        let fits = ((memory / BYTES_PER_PARTICLE) as usize).min(MAX_PARTICLES);
        if n < 100 {
            return Err(self.invalid(key, n, format!("[100, {fits}]")));
        }
        if n > fits {
            return Err(self.invalid(
                key,
                n,
                format!(
                    "[100, {fits}]: {n} particles would need about {} of memory, this machine has {}",
                    human_bytes(n as f64 * BYTES_PER_PARTICLE),
                    human_bytes(memory)
                ),
            ));
        }
        Ok(())
    }

    /// A simulated time in years: finite, > 0, at most [`MAX_DURATION_YEARS`].
    pub fn duration(&self, key: &str, years: f64) -> Result<(), ConfigError> {
        self.positive_up_to(key, years, MAX_DURATION_YEARS)
    }

    /// Every element of an array: `key[i]` names the one refused.
    pub fn each(
        &self,
        key: &str,
        values: &[f64],
        ok: impl Fn(f64) -> bool,
        allowed: &str,
    ) -> Result<(), ConfigError> {
        for (i, &v) in values.iter().enumerate() {
            self.real(&format!("{key}[{i}]"), v, ok(v), allowed)?;
        }
        Ok(())
    }

    /// At least `min_len` finite values, strictly increasing.
    pub fn increasing(&self, key: &str, values: &[f64], min_len: usize) -> Result<(), ConfigError> {
        self.each(key, values, |_| true, "a finite number")?;
        if values.len() < min_len || values.windows(2).any(|w| w[0] >= w[1]) {
            return Err(self.invalid(
                key,
                format!("{values:?}"),
                format!("at least {min_len} strictly increasing values"),
            ));
        }
        Ok(())
    }

    /// A window [min, max] of finite values with min < max.
    pub fn interval(&self, key: &str, w: [f64; 2]) -> Result<(), ConfigError> {
        if w[0].is_finite() && w[1].is_finite() && w[0] < w[1] {
            Ok(())
        } else {
            Err(self.invalid(key, format!("{w:?}"), "[min, max], finite, with min < max"))
        }
    }

    /// The engine's step control under `numerics.`: the Courant and acceleration factors in
    /// (0, 1], the orbit fraction in (0, 0.5], the tolerance on h in (0, 0.1), 1-40 levels.
    pub fn step_control(
        &self,
        courant: f64,
        acceleration_factor: f64,
        orbit_fraction: f64,
        h_tolerance: f64,
        max_levels: u32,
    ) -> Result<(), ConfigError> {
        self.count("numerics.max_levels", max_levels as usize, 1, 40)?;
        self.positive_up_to("numerics.courant", courant, 1.0)?;
        self.positive_up_to("numerics.acceleration_factor", acceleration_factor, 1.0)?;
        self.positive_up_to("numerics.orbit_fraction", orbit_fraction, 0.5)?;
        self.real(
            "numerics.h_tolerance",
            h_tolerance,
            h_tolerance > 0.0 && h_tolerance < 0.1,
            "(0, 0.1)",
        )
    }

    /// The sample interval of a run of `duration` years: a positive part of it, and at most
    /// [`MAX_SAMPLES`] samples.
    pub fn sample_interval(&self, key: &str, dt: f64, duration: f64) -> Result<(), ConfigError> {
        self.real(
            key,
            dt,
            dt > 0.0 && dt <= duration && duration / dt <= MAX_SAMPLES,
            &format!("(0, duration], with at most {MAX_SAMPLES:e} samples in the run"),
        )
    }

    /// `v` a positive whole multiple of `unit` (an output cadence on the sample grid).
    pub fn multiple_of(
        &self,
        key: &str,
        v: f64,
        unit: f64,
        unit_key: &str,
    ) -> Result<(), ConfigError> {
        let k = v / unit;
        self.real(
            key,
            v,
            (1.0..=MAX_SAMPLES).contains(&k) && (k - k.round()).abs() < 1e-9,
            &format!("a positive multiple of {unit_key}"),
        )
    }

    /// A switch's parameters; the engine's parameter name becomes `key.name`.
    pub fn switch(&self, key: &str, s: &SwitchConfig) -> Result<(), ConfigError> {
        s.validate().map_err(|e| self.engine(key, e))
    }

    /// An engine error about a parameter this file set under `prefix`.
    pub fn engine(&self, prefix: &str, e: SphError) -> ConfigError {
        match e {
            SphError::InvalidParameter {
                name,
                value,
                allowed,
            } => self.invalid(&format!("{prefix}.{name}"), value, allowed),
            other => ConfigError::Parse {
                file: self.file.to_owned(),
                message: format!("{prefix}: {other}"),
            },
        }
    }

    /// Case labels: at least one case, every label non-empty and unique, and unique again
    /// as a file name ([`file_label`]), since labels name checkpoints and snapshots.
    pub fn labels<'l>(&self, labels: impl IntoIterator<Item = &'l str>) -> Result<(), ConfigError> {
        let mut seen: HashMap<String, &str> = HashMap::new();
        let mut n = 0;
        for (k, label) in labels.into_iter().enumerate() {
            n += 1;
            let key = format!("case[{k}].label");
            if label.trim().is_empty() || label.len() > 64 || label.contains('#') {
                return Err(self.invalid(
                    &key,
                    format!("{label:?}"),
                    "1 to 64 characters, no `#` (it numbers realisations)",
                ));
            }
            if let Some(other) = seen.insert(file_label(label), label) {
                return Err(self.invalid(
                    &key,
                    format!("{label:?}"),
                    format!(
                        "a label unique in the file, also as a file name ({:?} is taken by {other:?})",
                        file_label(label)
                    ),
                ));
            }
        }
        if n == 0 {
            return Err(self.invalid("case", "[]", "at least one [[case]]"));
        }
        Ok(())
    }

    /// The experiment's name names its output folder: letters, digits, `_`, `-`, `.`.
    pub fn name(&self, name: &str) -> Result<(), ConfigError> {
        let ok = !name.is_empty()
            && name.len() <= 64
            && !name.starts_with('.')
            && name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c));
        if ok {
            Ok(())
        } else {
            Err(self.invalid(
                "experiment.name",
                format!("{name:?}"),
                "1 to 64 of A-Z a-z 0-9 _ - . (it names the output folder), not starting with .",
            ))
        }
    }
}

/// Every number in the file finite: `key.sub[i]` of the first that is not.
fn finite_numbers(value: &toml::Value, key: &str, c: &Checker) -> Result<(), ConfigError> {
    match value {
        toml::Value::Float(x) if !x.is_finite() => Err(c.invalid(key, x, "a finite number")),
        toml::Value::Table(t) => {
            for (k, v) in t {
                let sub = if key.is_empty() {
                    k.clone()
                } else {
                    format!("{key}.{k}")
                };
                finite_numbers(v, &sub, c)?;
            }
            Ok(())
        }
        toml::Value::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                finite_numbers(v, &format!("{key}[{i}]"), c)?;
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

/// Parses an experiment file's text into `T`: TOML, every number finite, then serde.
/// (Ranges are the kind's `validate`.)
pub fn parse<T: DeserializeOwned>(text: &str, file: &Path) -> Result<T, ConfigError> {
    let parse_error = |e: toml::de::Error| ConfigError::Parse {
        file: file.to_owned(),
        message: e.to_string(),
    };
    let value: toml::Value = toml::from_str(text).map_err(parse_error)?;
    finite_numbers(&value, "", &Checker::new(file))?;
    toml::from_str(text).map_err(parse_error)
}

/// An experiment layout that validates itself (each kind's file type).
pub trait Validate: DeserializeOwned {
    /// Checks every value against its allowed range.
    fn validate(&self, c: &Checker) -> Result<(), ConfigError>;
    /// The experiment with `[scale.ci]` applied.
    fn at_ci_scale(&self) -> Self;
}

/// Parses `text` as a `T` and validates it at the paper's scale and at the CI scale.
pub fn parse_validated<T: Validate>(text: &str, file: &Path) -> Result<T, ConfigError> {
    let exp: T = parse(text, file)?;
    let c = Checker::new(file);
    exp.validate(&c)?;
    exp.at_ci_scale().validate(&c.at_ci_scale())?;
    Ok(exp)
}

/// The output folder exists (it is created) and takes a file: checked before any run starts,
/// so that a run is not lost at its end.
pub fn writable_dir(dir: &Path) -> anyhow::Result<()> {
    use anyhow::Context;
    std::fs::create_dir_all(dir)
        .with_context(|| format!("output folder {}: cannot create it", dir.display()))?;
    let probe = dir.join(".write-test");
    std::fs::write(&probe, b"")
        .with_context(|| format!("output folder {}: cannot write into it", dir.display()))?;
    std::fs::remove_file(&probe).with_context(|| {
        format!(
            "output folder {}: cannot remove {}",
            dir.display(),
            probe.display()
        )
    })?;
    Ok(())
}
