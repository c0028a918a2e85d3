//! A resolution study of the planet disc (Figure 5 against particle number), kind
//! `resolution_study`.
//!
//! Runs nothing: it reads the tables that `cargo xtask repro MEMBER` wrote for each member
//! experiment (the same disc at other particle numbers) and writes one table of the numbers
//! against N per switch, the cost (particle updates per particle per year) at each N, and,
//! for the pair of switches it compares, whether their difference keeps its sign as the
//! resolution grows.

use crate::config::{ConfigError, Meta};
use crate::runner::RunOptions;
use crate::validate::{Checker, Validate};
use anyhow::Context;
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

/// The quantities of the members' tables the study follows: column, and how the table
/// names it.
const QUANTITIES: [(&str, &str); 5] = [
    ("gap_depth", "gap depth Σ/Σ₀ at R_p"),
    ("gap_width_au", "gap width (au)"),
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

/// One member's table, by case label.
struct Member {
    name: String,
    particles: u64,
    frame: DataFrame,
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
    let want = crate::merge::scale_name(scale);
    match record.get("scale").and_then(|v| v.as_str()) {
        Some(s) if s == want => {}
        other => anyhow::bail!(
            "{}: run at scale {other:?}, the study asks `{want}`",
            dir.display()
        ),
    }
    let path = dir.join(format!("{name}.parquet"));
    let file = std::fs::File::open(&path).with_context(|| missing("no table"))?;
    let frame = ParquetReader::new(file).finish()?;
    if frame.column("particles").is_err() {
        anyhow::bail!(missing("its table has no `particles` column"));
    }
    let particles = frame.column("particles")?.u64()?.get(0).unwrap_or(0);
    Ok(Member {
        name: name.to_owned(),
        particles,
        frame,
    })
}

fn value(frame: &DataFrame, case: &str, column: &str) -> anyhow::Result<Option<f64>> {
    let labels = frame.column("case")?.str()?;
    let Some(row) = labels.iter().position(|l| l == Some(case)) else {
        return Ok(None);
    };
    let c = frame.column(column)?;
    let c = c.cast(&DataType::Float64)?;
    Ok(c.f64()?.get(row))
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
        for l in m.frame.column("case")?.str()?.iter().flatten() {
            if !cases.iter().any(|c| c == l) {
                cases.push(l.to_owned());
            }
        }
    }
    let mut quantities: Vec<(String, String)> = QUANTITIES
        .iter()
        .map(|(c, n)| (c.to_string(), n.to_string()))
        .collect();
    quantities.splice(2..2, wake_columns(&members[0].frame));

    // One row per (quantity, case), one column per member.
    let mut md = format!(
        "# {}: {}\n\n",
        exp.experiment.name, exp.experiment.description
    );
    md.push_str("| quantity | case |");
    for m in &members {
        md.push_str(&format!(" N = {} ({}) |", m.particles, m.name));
    }
    md.push_str("\n|---|---|");
    md.push_str(&"---|".repeat(members.len()));
    md.push('\n');
    let (mut q_col, mut case_col, mut n_col, mut v_col) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (column, title) in &quantities {
        for case in &cases {
            md.push_str(&format!("| {title} | {case} |"));
            for m in &members {
                let v = value(&m.frame, case, column)?;
                md.push_str(&match v {
                    Some(v) => format!(" {v:.4} |"),
                    None => " — |".to_owned(),
                });
                q_col.push(column.clone());
                case_col.push(case.clone());
                n_col.push(m.particles);
                v_col.push(v);
            }
            md.push('\n');
        }
    }
    let [a, b] = &exp.study.compare;
    md.push_str(&format!(
        "\n{a} − {b} against N, and whether its sign holds at every N:\n\n"
    ));
    for (column, title) in &quantities {
        let mut line = format!("- {title}:");
        let mut signs = Vec::new();
        for m in &members {
            let d = match (value(&m.frame, a, column)?, value(&m.frame, b, column)?) {
                (Some(x), Some(y)) => Some(x - y),
                _ => None,
            };
            match d {
                Some(d) => {
                    line.push_str(&format!(" {d:+.4} (N = {}),", m.particles));
                    signs.push(d.signum());
                }
                None => line.push_str(&format!(" — (N = {}),", m.particles)),
            }
        }
        line.pop();
        let verdict = if signs.len() < members.len() {
            "not every N has both cases"
        } else if signs.iter().all(|&s| s == signs[0] && s != 0.0) {
            "keeps its sign"
        } else {
            "changes sign"
        };
        md.push_str(&format!("{line}: {verdict}\n"));
    }
    md.push_str("\nOne realisation at each N: a difference that keeps its sign is a finding only where it is larger than the scatter between realisations, which this study does not measure.\n");
    let out = opts.output_dir(root, &exp.experiment.name);
    crate::validate::writable_dir(&out)?;
    std::fs::write(out.join(format!("{}.md", exp.experiment.name)), &md)?;
    let mut frame = DataFrame::new_infer_height(vec![
        Column::new("quantity".into(), q_col),
        Column::new("case".into(), case_col),
        Column::new("particles".into(), n_col),
        Column::new("value".into(), v_col),
    ])?;
    crate::report::write_frame(&mut frame, &out, &exp.experiment.name)?;
    Ok(md)
}
