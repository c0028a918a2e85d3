//! A resolution study of the planet disc (Figure 5 against particle number), kind
//! `resolution_study`.
//!
//! Runs nothing: it reads the tables that `cargo xtask repro MEMBER` wrote for each member
//! experiment (the same disc at other particle numbers) and writes one table of the numbers
//! against N per switch, the cost (particle updates per particle per year) at each N, and,
//! for the pair of switches it compares, whether their difference keeps its sign as the
//! resolution grows. A member run with several realisations (`seeds = N`) enters as the
//! mean over them with its standard error, and its difference of the pair as the mean
//! paired difference with the verdict on its 95 % interval (as the ensembles judge the
//! paper's orderings, [`crate::ensemble`]). With `[study.calibration]` it sets each
//! switch's gap floor beside the depth of Kanagawa et al. (2015) ([`calibration`]); it
//! draws the members' Σ/Σ₀ profiles and every quantity against N (`plots`).

pub mod calibration;
mod plots;

use crate::config::{ConfigError, Meta};
use crate::ensemble::{cell_to_error, paired_values, to_error};
use crate::runner::RunOptions;
use crate::validate::{Checker, Validate};
use anyhow::Context;
use diagnostics::stats::{Ensemble, Verdict};
use polars::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// `[study]`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Study {
    /// Member experiments (file stems in experiments/, kind `planet_disc`), in order of N.
    pub members: Vec<String>,
    /// Where the members' folders are: `<results>/<member>/` (relative to the project root
    /// unless absolute; default `results`).
    #[serde(default = "default_results")]
    pub results: PathBuf,
    /// The two case labels whose difference is followed across N.
    pub compare: [String; 2],
    /// Each switch's α_SS for Kanagawa et al.'s depth (optional).
    #[serde(default)]
    pub calibration: Option<calibration::Calibration>,
}

fn default_results() -> PathBuf {
    PathBuf::from("results")
}

/// An experiment of kind `resolution_study`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResolutionExperiment {
    pub experiment: Meta,
    pub study: Study,
}

impl Validate for ResolutionExperiment {
    fn validate(&self, c: &Checker) -> Result<(), ConfigError> {
        c.name(&self.experiment.name)?;
        self.experiment.check_seeds(c, false)?;
        c.count("study.members (length)", self.study.members.len(), 2, 20)?;
        for (k, m) in self.study.members.iter().enumerate() {
            c.name(m).map_err(|_| {
                c.invalid(
                    &format!("study.members[{k}]"),
                    format!("{m:?}"),
                    "an experiment name (A-Z a-z 0-9 _ - .)",
                )
            })?;
        }
        if let Some(cal) = &self.study.calibration {
            c.name(&cal.table)?;
            c.count("study.calibration.rows (length)", cal.rows.len(), 1, 100)?;
        }
        let [a, b] = &self.study.compare;
        if a == b {
            return Err(c.invalid(
                "study.compare",
                format!("{:?}", self.study.compare),
                "two different case labels",
            ));
        }
        Ok(())
    }
    fn at_ci_scale(&self) -> Self {
        self.clone()
    }
}

/// Reads and validates a `resolution_study` file.
pub fn parse(text: &str, file: &Path) -> Result<ResolutionExperiment, ConfigError> {
    crate::validate::parse_validated(text, file)
}

/// The gap's quantities of the members' tables: column, and how the table names it; the
/// wake contrasts follow them, then [`QUANTITIES`].
const GAP_QUANTITIES: [(&str, &str); 9] = [
    ("gap_depth", "gap depth Σ/Σ₀ at R_p"),
    ("gap_floor", "gap floor Σ/Σ₀ (lower trough)"),
    ("trough_inner", "inner trough Σ/Σ₀"),
    ("trough_outer", "outer trough Σ/Σ₀"),
    (
        "trough_inner_particles",
        "particles in the inner trough's bin",
    ),
    (
        "trough_outer_particles",
        "particles in the outer trough's bin",
    ),
    ("gap_width_au", "gap width Σ/Σ₀ < 1/2 (au)"),
    ("gap_width_half_depth_au", "gap width at half depth (au)"),
    (
        "smoothing_length_at_orbit_au",
        "smoothing length at R_p (au)",
    ),
];

/// The other quantities the study follows.
const QUANTITIES: [(&str, &str); 3] = [
    (
        "mean_multiplier_away",
        "mean AV multiplier away from the planet",
    ),
    ("mean_multiplier_wake", "mean AV multiplier in the wake"),
    (
        "updates_per_particle_year",
        "particle updates per particle per year",
    ),
];

/// One member's table. With several realisations (`[experiment] seeds`) a case has one row
/// per realisation, labelled `LABEL #k` with `file_case = LABEL`; the study groups the rows
/// by the file's case.
struct Member {
    name: String,
    particles: u64,
    frame: DataFrame,
    /// The file's case of each row: `file_case` where the table has it, else `case`.
    file_cases: Vec<String>,
    /// The realisation (1-based) of each row; 1 throughout for a table without the column.
    realisations: Vec<usize>,
}

impl Member {
    fn new(name: &str, frame: DataFrame) -> anyhow::Result<Self> {
        let label_column = if frame.column("file_case").is_ok() {
            "file_case"
        } else {
            "case"
        };
        let file_cases = frame
            .column(label_column)?
            .str()?
            .iter()
            .map(|l| l.unwrap_or_default().to_owned())
            .collect();
        let realisations = match frame.column("realisation") {
            Ok(c) => c
                .cast(&DataType::UInt64)?
                .u64()?
                .iter()
                .map(|r| r.unwrap_or(1) as usize)
                .collect(),
            Err(_) => vec![1; frame.height()],
        };
        let particles = frame.column("particles")?.u64()?.get(0).unwrap_or(0);
        Ok(Self {
            name: name.to_owned(),
            particles,
            frame,
            file_cases,
            realisations,
        })
    }

    /// `column` of `case`'s rows: (realisation, value), in order of realisation, NaN for a
    /// null (an undefined value); none if the table has no such column (a member tabulated
    /// before the quantity was measured).
    fn values(&self, case: &str, column: &str) -> anyhow::Result<Vec<(usize, f64)>> {
        let Ok(c) = self.frame.column(column) else {
            return Ok(Vec::new());
        };
        let c = c.cast(&DataType::Float64)?;
        let c = c.f64()?;
        let mut out: Vec<(usize, f64)> = self
            .file_cases
            .iter()
            .zip(&self.realisations)
            .enumerate()
            .filter(|(_, (l, _))| l.as_str() == case)
            .map(|(row, (_, &k))| (k, c.get(row).unwrap_or(f64::NAN)))
            .collect();
        out.sort_by_key(|&(k, _)| k);
        Ok(out)
    }

    /// The most realisations any case of this member has.
    fn realisation_count(&self) -> usize {
        let cases = &self.file_cases;
        cases
            .iter()
            .map(|c| cases.iter().filter(|d| *d == c).count())
            .max()
            .unwrap_or(0)
    }
}

fn read_member(dir: &Path, name: &str, scale: crate::Scale) -> anyhow::Result<Member> {
    let missing = |what: &str| {
        format!(
            "{}: {what}; run `cargo xtask repro {name}{}` first (with the current build: older tables lack the columns the study reads)",
            dir.display(),
            if scale == crate::Scale::Ci {
                " --scale ci"
            } else {
                ""
            }
        )
    };
    let record =
        std::fs::read_to_string(dir.join("run.toml")).with_context(|| missing("no run.toml"))?;
    let record: toml::Table =
        toml::from_str(&record).with_context(|| missing("unreadable run.toml"))?;
    let want = scale.name();
    match record.get("scale").and_then(|v| v.as_str()) {
        Some(s) if s == want => {}
        Some(other) => anyhow::bail!(
            "{}: run at scale `{other}`, the study asks `{want}`",
            dir.display()
        ),
        None => anyhow::bail!(
            "{}: its run.toml names no scale, the study asks `{want}`",
            dir.display()
        ),
    }
    let path = dir.join(format!("{name}.parquet"));
    let file = std::fs::File::open(&path).with_context(|| missing("no table"))?;
    let frame = ParquetReader::new(file).finish()?;
    if frame.column("particles").is_err() {
        anyhow::bail!(missing("its table has no `particles` column"));
    }
    Member::new(name, frame)
}

/// The wake-contrast columns of a member's table (`wake_contrast_<R>au`).
fn wake_columns(frame: &DataFrame) -> Vec<(String, String)> {
    frame
        .get_column_names()
        .iter()
        .filter_map(|n| {
            let r = n.strip_prefix("wake_contrast_")?.strip_suffix("au")?;
            Some((n.to_string(), format!("wake contrast at {r} au")))
        })
        .collect()
}

/// Runs the study: reads the members and writes `<name>.md`, `.csv` and `.parquet`.
pub fn repro(file: &Path, root: &Path, opts: &RunOptions) -> anyhow::Result<String> {
    let text =
        std::fs::read_to_string(file).with_context(|| format!("reading {}", file.display()))?;
    let exp = parse(&text, file)?;
    let results = if exp.study.results.is_absolute() {
        exp.study.results.clone()
    } else {
        root.join(&exp.study.results)
    };
    let members: Vec<Member> = exp
        .study
        .members
        .iter()
        .map(|m| read_member(&results.join(m), m, opts.scale))
        .collect::<anyhow::Result<_>>()?;
    let mut cases: Vec<String> = Vec::new();
    for m in &members {
        for l in &m.file_cases {
            if !cases.contains(l) {
                cases.push(l.clone());
            }
        }
    }
    let own = |list: &[(&str, &str)]| -> Vec<(String, String)> {
        list.iter()
            .map(|(c, n)| (c.to_string(), n.to_string()))
            .collect()
    };
    let mut quantities = own(&GAP_QUANTITIES);
    quantities.extend(wake_columns(&members[0].frame));
    quantities.extend(own(&QUANTITIES));
    // A quantity no member's table has (tables made before it was measured) is left out.
    quantities.retain(|(c, _)| members.iter().any(|m| m.frame.column(c).is_ok()));
    let counts: Vec<usize> = members.iter().map(Member::realisation_count).collect();
    let several = counts.iter().any(|&n| n > 1);

    // One row per (quantity, case), one column per member.
    let mut md = format!(
        "# {}: {}\n\n",
        exp.experiment.name, exp.experiment.description
    );
    md.push_str("| quantity | case |");
    for (m, &n) in members.iter().zip(&counts) {
        let realisations = if n > 1 {
            format!(", {n} realisations")
        } else {
            String::new()
        };
        md.push_str(&format!(
            " N = {} ({}{realisations}) |",
            m.particles, m.name
        ));
    }
    md.push_str("\n|---|---|");
    md.push_str(&"---|".repeat(members.len()));
    md.push('\n');
    let mut rows = Rows::default();
    // One member's value to four significant digits; several members' to their error.
    let four = |v: f64| crate::report::significant_plain(v, 4);
    for (column, title) in &quantities {
        for case in &cases {
            md.push_str(&format!("| {title} | {case} |"));
            for m in &members {
                let values: Vec<f64> = m.values(case, column)?.iter().map(|p| p.1).collect();
                md.push_str(&format!(" {} |", cell_to_error(&values, four)));
                rows.push(column, case, m.particles, &Ensemble::of(&values));
            }
            md.push('\n');
        }
    }
    let [a, b] = &exp.study.compare;
    md.push_str(&format!(
        "\n{a} − {b} against N{}, and whether its sign holds at every N:\n\n",
        if several {
            " (mean of the paired differences ± its standard error where a member has several realisations, with the verdict on its 95 % interval: \"holds\" above zero, \"reversed\" below, \"within the scatter\" across it)"
        } else {
            ""
        }
    ));
    for (column, title) in &quantities {
        let mut line = format!("- {title}:");
        let mut signs = Vec::new();
        for m in &members {
            let d = paired_values(&m.values(a, column)?, &m.values(b, column)?);
            if d.n == 0 {
                line.push_str(&format!(" — (N = {}),", m.particles));
                continue;
            }
            // f64::signum gives +1 for 0: a difference of exactly 0 (gap widths are whole
            // radial bins) is neither sign.
            signs.push(if d.mean == 0.0 { 0.0 } else { d.mean.signum() });
            // To the error's precision, as the table's cells; without an error to three
            // significant digits (a difference of two four-digit cells has no more).
            if d.n == 1 {
                line.push_str(&format!(
                    " {} (N = {}),",
                    signed(crate::report::significant_plain(d.mean, 3)),
                    m.particles
                ));
            } else {
                // Realisations whose differences are all equal have no error to round to.
                let (mean, error) = to_error(d.mean, d.standard_error).unwrap_or_else(|| {
                    (crate::report::significant_plain(d.mean, 3), "0".to_owned())
                });
                line.push_str(&format!(
                    " {} ± {error} (N = {}, {}),",
                    signed(mean),
                    m.particles,
                    Verdict::of(&d).phrase()
                ));
            }
        }
        line.pop();
        let verdict = if signs.len() < members.len() {
            "not every N has both cases"
        } else if signs.iter().all(|&s| s == signs[0] && s != 0.0) {
            "keeps its sign"
        } else if !(signs.contains(&1.0) && signs.contains(&-1.0)) {
            "is zero at some N"
        } else {
            "changes sign"
        };
        md.push_str(&format!("{line}: {verdict}\n"));
    }
    md.push_str(if several {
        "\nA difference that keeps its sign is a finding only where it is larger than the scatter between realisations; members with one realisation have none measured (the scatter at the N that has several is the best estimate for the others).\n"
    } else {
        "\nOne realisation at each N: a difference that keeps its sign is a finding only where it is larger than the scatter between realisations, which this study does not measure.\n"
    });
    if let Some(cal) = &exp.study.calibration {
        md.push_str(&kanagawa_markdown(&exp, cal, &members, root, &results)?);
    }
    let out = opts.output_dir(root, &exp.experiment.name);
    crate::validate::writable_dir(&out)?;
    plots::draw(&out, &members, &results, &cases, &quantities)?;
    md.push_str(
        "\n![Σ/Σ₀ of each switch at each N](gap_profiles.png)\n\n![Each quantity against N](against_n.png)\n\nProfiles: Σ/Σ₀ at the end without the gas within 2 R_H of the planet, the first realisation of each case (from the members' `records/`; a record written before that profile was kept gives the whole Σ/Σ₀, the planet's gas a spike at R_p). Against N: the mean over a member's realisations with its standard error as the bar.\n"
    );
    let md = crate::report::dash_undefined(&md);
    std::fs::write(out.join(format!("{}.md", exp.experiment.name)), &md)?;
    let mut frame = rows.frame()?;
    crate::report::write_frame(&mut frame, &out, &exp.experiment.name)?;
    Ok(md)
}

/// The gap floor of each calibrated case at each N beside Kanagawa et al. (2015)'s depth
/// under both readings of its α_SS ([`calibration`]).
fn kanagawa_markdown(
    exp: &ResolutionExperiment,
    cal: &calibration::Calibration,
    members: &[Member],
    root: &Path,
    results: &Path,
) -> anyhow::Result<String> {
    let rows = cal.read(results)?;
    let mut s = format!(
        "\n## The gap floor against Kanagawa et al. (2015)\n\nΣ_min/Σ₀ = 1/(1 + 0.04 K), K = q² (H/R)⁻⁵ α_SS⁻¹, with each switch's α_SS from `{}` (the ring at the planet's orbit in the same gas): as measured there (at the ring's h̄), and scaled to the disc's smoothing length at R_p (ν = α c h/K). \"—\": the row measured no viscosity (α_SS ≤ 0), where the formula's gap is empty.\n\n| case | row of `{}` | α_SS (ring) | ring h̄ (au) | N | q | H/R | h at R_p (au) | α_SS at that h | floor ours | Kanagawa (α_SS of the ring) | Kanagawa (α_SS at h) |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        cal.table, cal.table
    );
    let mean = |v: &[(usize, f64)]| Ensemble::of(&v.iter().map(|p| p.1).collect::<Vec<_>>()).mean;
    let depth = |d: Option<f64>| d.map_or("—".to_owned(), |d| format!("{d:.2e}"));
    // Each member's mass ratio and aspect ratio at the orbit, from its experiment file.
    let discs: Vec<(f64, f64)> = exp
        .study
        .members
        .iter()
        .map(|name| {
            let file = root.join("experiments").join(format!("{name}.toml"));
            let text = std::fs::read_to_string(&file)
                .with_context(|| format!("reading {}", file.display()))?;
            let planet = crate::planet_disc::PlanetExperiment::parse(&text, &file)?;
            let (mp, _) = planet.planet_mass_and_hill_radius();
            Ok((
                mp / planet.disc.star_mass,
                crate::planet_disc::aspect_ratio_at_orbit(&planet),
            ))
        })
        .collect::<anyhow::Result<_>>()?;
    for (label, (row, ring)) in &rows {
        for (m, &(q, h_over_r)) in members.iter().zip(&discs) {
            let hs = m.values(label, "smoothing_length_at_orbit_au")?;
            if hs.is_empty() {
                continue; // this member did not run the case: no row, rather than NaN
            }
            let h = mean(&hs);
            let floor = mean(&m.values(label, "gap_floor")?);
            let scaled = ring.at_smoothing_length(h);
            s.push_str(&format!(
                "| {label} | {row} | {:.3e} | {:.4} | {} | {q:.3e} | {h_over_r:.4} | {h:.4} | {scaled:.3e} | {floor:.3} | {} | {} |\n",
                ring.alpha_ss,
                ring.smoothing_length,
                m.particles,
                depth(diagnostics::gap::kanagawa_depth(q, h_over_r, ring.alpha_ss)),
                depth(diagnostics::gap::kanagawa_depth(q, h_over_r, scaled)),
            ));
        }
    }
    Ok(s)
}

/// The study's table: one row per (quantity, case, member), the mean over the member's
/// realisations with its standard error (null for one realisation) and their number.
#[derive(Default)]
struct Rows {
    quantity: Vec<String>,
    case: Vec<String>,
    particles: Vec<u64>,
    value: Vec<Option<f64>>,
    standard_error: Vec<Option<f64>>,
    realisations: Vec<u64>,
}

impl Rows {
    fn push(&mut self, quantity: &str, case: &str, particles: u64, e: &Ensemble) {
        let finite = |v: f64| v.is_finite().then_some(v);
        self.quantity.push(quantity.to_owned());
        self.case.push(case.to_owned());
        self.particles.push(particles);
        self.value.push(finite(e.mean));
        self.standard_error.push(finite(e.standard_error));
        self.realisations.push(e.n as u64);
    }

    fn frame(self) -> anyhow::Result<DataFrame> {
        Ok(DataFrame::new_infer_height(vec![
            Column::new("quantity".into(), self.quantity),
            Column::new("case".into(), self.case),
            Column::new("particles".into(), self.particles),
            Column::new("value".into(), self.value),
            Column::new("standard_error".into(), self.standard_error),
            Column::new("realisations".into(), self.realisations),
        ])?)
    }
}

/// A difference with its sign written: "+0.04", "-0.02", and "0" for none.
fn signed(x: String) -> String {
    if x.starts_with('-') || x == "0" {
        x
    } else {
        format!("+{x}")
    }
}
