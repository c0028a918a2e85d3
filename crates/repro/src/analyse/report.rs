//! What `analyse` writes of one snapshot: the markdown summary, Σ(R) as CSV (the columns of
//! `cargo xtask profile`) and every particle's measures as Parquet.

use super::{Input, Measured};
use polars::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Writes `<base>.md`, `<base>_profile.csv` and `<base>_particles.parquet`; returns the
/// summary's path.
pub fn write<const D: usize>(
    input: &Input<D>,
    m: &Measured,
    base: &Path,
) -> anyhow::Result<PathBuf> {
    let with = |suffix: &str| super::sibling(base, suffix);
    let profile_path = with("_profile.csv");
    let mut csv = String::from("r_inner,r_outer,sigma\n");
    for (k, s) in m.profile.sigma.iter().enumerate() {
        writeln!(
            csv,
            "{:e},{:e},{:e}",
            m.profile.edges[k],
            m.profile.edges[k + 1],
            s
        )?;
    }
    std::fs::write(&profile_path, csv)
        .map_err(|e| anyhow::anyhow!("writing {}: {e}", profile_path.display()))?;

    let particles_path = with("_particles.parquet");
    let mut frame = particle_frame(input, m)?;
    let file = std::fs::File::create(&particles_path)
        .map_err(|e| anyhow::anyhow!("writing {}: {e}", particles_path.display()))?;
    ParquetWriter::new(file)
        .finish(&mut frame)
        .map_err(|e| anyhow::anyhow!("writing {}: {e}", particles_path.display()))?;

    let md_path = with(".md");
    let profile_name = profile_path
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default();
    std::fs::write(
        &md_path,
        crate::report::dash_undefined(&markdown(input, m, &profile_name)),
    )
    .map_err(|e| anyhow::anyhow!("writing {}: {e}", md_path.display()))?;
    Ok(md_path)
}

/// One row per particle: position, velocity, the input's h and ours, our ρ, m, B and NK
/// (where measured) and the two alignment coefficients (null where the group is too small).
fn particle_frame<const D: usize>(input: &Input<D>, m: &Measured) -> PolarsResult<DataFrame> {
    const AXES: [&str; 3] = ["x", "y", "z"];
    const SPEEDS: [&str; 3] = ["vx", "vy", "vz"];
    let n = input.position.len();
    let mut columns = vec![Column::new(
        "index".into(),
        (0..n as u64).collect::<Vec<u64>>(),
    )];
    for k in 0..D {
        let c: Vec<f64> = input.position.iter().map(|x| x[k]).collect();
        columns.push(Column::new(AXES[k].into(), c));
    }
    if let Some(v) = &input.velocity {
        for k in 0..D {
            let c: Vec<f64> = v.iter().map(|x| x[k]).collect();
            columns.push(Column::new(SPEEDS[k].into(), c));
        }
    }
    columns.push(Column::new("h".into(), input.smoothing_length.clone()));
    columns.push(Column::new("m".into(), input.mass.clone()));
    columns.push(Column::new("h_ours".into(), m.h_ours.clone()));
    columns.push(Column::new("rho_ours".into(), m.rho_ours.clone()));
    if let Some(s) = &m.switches {
        columns.push(Column::new("balsara".into(), s.balsara.clone()));
        columns.push(Column::new(
            "balsara_zero_where_diverging".into(),
            s.balsara_zero_where_diverging.clone(),
        ));
        columns.push(Column::new("nk".into(), s.nk.clone()));
        columns.push(Column::new("nk_absolute".into(), s.nk_absolute.clone()));
    }
    columns.push(Column::new("cc_with_self".into(), m.cc_with_self.clone()));
    columns.push(Column::new(
        "cc_neighbours_only".into(),
        m.cc_neighbours_only.clone(),
    ));
    DataFrame::new_infer_height(columns)
}

fn markdown<const D: usize>(input: &Input<D>, m: &Measured, profile_name: &str) -> String {
    let mut s = String::new();
    let name = input.path.display();
    let _ = writeln!(s, "# {name}\n");
    let _ = writeln!(s, "- Format: {}.", input.format);
    let _ = writeln!(
        s,
        "- t = {:.6} yr; {} particles measured{}; {}D; hfact = {}.",
        input.time_years,
        input.position.len(),
        if input.inactive > 0 {
            format!(
                ", {} inactive (h ≤ 0: accreted or killed) left out",
                input.inactive
            )
        } else {
            String::new()
        },
        D,
        input.hfact
    );
    for note in &input.notes {
        let _ = writeln!(s, "- {note}");
    }
    let _ = writeln!(
        s,
        "- Our density solve on these particles (M4 kernel, h = hfact (m/ρ)^(1/{D}), relative tolerance 1e-6) gives h within {:.2e} of the file's (median), {:.2e} at most.",
        m.h_difference.0, m.h_difference.1
    );
    let _ = writeln!(
        s,
        "- Rotation: {} about z.\n",
        if m.rotation_sense > 0.0 {
            "anticlockwise"
        } else {
            "clockwise"
        }
    );

    let _ = writeln!(s, "## Switch values (as in Table 1)\n");
    match &m.switches {
        Some(v) => {
            let _ = writeln!(
                s,
                "From our engine's SPH velocity gradients on these particles (h solved again as above); NK with ε = 0.03 and the centre of rotation at the origin{}.\n",
                if D == 3 {
                    ", positions and velocities projected on the plane z = 0"
                } else {
                    ""
                }
            );
            let _ = writeln!(s, "| switch | mean | median | > 0.3 | > 0.6 |");
            let _ = writeln!(s, "|---|---|---|---|---|");
            for (label, x) in v.summaries() {
                let _ = writeln!(
                    s,
                    "| {label} | {:.4} | {:.4} | {:.2} % | {:.2} % |",
                    x.mean,
                    x.median,
                    100.0 * x.fraction_above_low,
                    100.0 * x.fraction_above_high
                );
            }
        }
        None => {
            let _ = writeln!(
                s,
                "Not measured: {}.",
                if input.velocity.is_none() {
                    "the file holds no velocities"
                } else {
                    "--positions-only"
                }
            );
        }
    }

    let _ = writeln!(s, "\n## Linear alignments (as in Table 3)\n");
    let _ = writeln!(
        s,
        "Groups of the particles within 0.5 h of each particle (the file's h){}; |cc| > 0.5 is an alignment, prograde with the shear or retrograde.\n",
        if D == 3 {
            ", found in 3D and their offsets projected on the disc plane z = 0"
        } else {
            ""
        }
    );
    let _ = writeln!(s, "| group | δA+ (%) | δA− (%) | measured (%) |");
    let _ = writeln!(s, "|---|---|---|---|");
    for (label, a) in [
        ("the particle and its neighbours", &m.alignments_with_self),
        ("its neighbours only", &m.alignments_neighbours_only),
    ] {
        let _ = writeln!(
            s,
            "| {label} | {:.3} | {:.3} | {:.1} |",
            a.prograde_percent, a.retrograde_percent, a.measured_percent
        );
    }

    let _ = writeln!(s, "\n## Surface density\n");
    let _ = writeln!(
        s,
        "Σ(R) in {} annuli between {:.4} and {:.4} au (the mass in each annulus over its area; R cylindrical): `{}`. Largest Σ {:.6e} M_sun/au² at R = {:.4} au.",
        m.profile.sigma.len(),
        m.profile.edges[0],
        m.profile.edges[m.profile.edges.len() - 1],
        profile_name,
        m.profile.maximum(),
        {
            let k = m
                .profile
                .sigma
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(b.1))
                .map(|(k, _)| k)
                .unwrap_or(0);
            m.profile.centres()[k]
        }
    );
    s
}
