//! The paper's diagnostics on one snapshot of any SPH code (`cargo xtask analyse`): a
//! Phantom dump ([`crate::readers::phantom_dump`]) or one of our Parquet snapshots
//! ([`crate::snapshot`]).
//!
//! On the snapshot's own particles (positions, velocities, masses; its h as the first guess):
//! - Σ(R) in equal annuli ([`diagnostics::profile`]);
//! - h and ρ solved again by our engine with the snapshot's hfact (h = hfact (m/ρ)^(1/D),
//!   the M4 kernel), set beside the snapshot's own h: for a Phantom dump, a check of both
//!   codes' density sums on the same particles;
//! - the Balsara factor B (Eq. 1 of the paper; both readings of Table 1) and NK (Sect. 7;
//!   both readings of its test (a)), from our engine's velocity gradients, summarised as in
//!   Table 1: mean, median, the fractions above 0.3 and 0.6;
//! - the alignment fractions δA± of Table 3 (Sect. 6.2) with the snapshot's own h, both
//!   readings of the group (the particle counted, or its neighbours only). In 3D the group
//!   is the neighbours within 0.5 h in space, their offsets projected on the disc plane
//!   (z = 0).
//!
//! Each input gives `<stem>.md`, `<stem>_profile.csv`, `<stem>_particles.parquet` and two
//! figures: `<stem>_balsara` (a quadrant of the disc, particles with B > 0.3 and B > 0.6
//! marked, as in Fig. 1) and `<stem>_alignments` (the same quadrant with the aligned groups
//! marked, as in Fig. 3).

mod plots;
mod report;

use crate::readers::{AnySnapshot, SnapshotParticles, Wanted};
use diagnostics::alignment::{self, AlignmentParams, Alignments, Membership};
use diagnostics::profile::{Profile, cylindrical_radius, surface_density};
use diagnostics::stats::{Summary, summarise};
use sph_core::{Particles, Simulation, SimulationConfig, Vector};
use std::path::{Path, PathBuf};
use switches::balsara::{BalsaraParams, balsara_factor};
use switches::nk::{Nk, NkParams, Perpendicularity};
use switches::none::NoSwitch;

/// What to measure and where.
#[derive(Debug, Clone)]
pub struct AnalyseOptions {
    /// Σ(R) between these radii (au); default: the particles' smallest and largest R.
    pub radii: Option<(f64, f64)>,
    pub bins: usize,
    /// Measure what positions and h allow (Σ, h, δA±) and skip B and NK: for small dumps.
    pub positions_only: bool,
    pub out: PathBuf,
    pub progress: bool,
}

/// A snapshot's particles in our code units ([`crate::readers`]).
pub type Input<const D: usize> = SnapshotParticles<D>;

/// Everything measured on one snapshot.
#[derive(Debug, Clone)]
pub struct Measured {
    pub profile: Profile,
    /// Our h and ρ of each particle, in the input's order.
    pub h_ours: Vec<f64>,
    pub rho_ours: Vec<f64>,
    /// Median and largest |h_ours/h − 1|.
    pub h_difference: (f64, f64),
    pub switches: Option<BalsaraAndNk>,
    /// Each particle's correlation coefficient, the particle in its group and not.
    pub cc_with_self: Vec<Option<f64>>,
    pub cc_neighbours_only: Vec<Option<f64>>,
    pub alignments_with_self: Alignments,
    pub alignments_neighbours_only: Alignments,
    pub rotation_sense: f64,
}

/// B and NK per particle under both readings, and their Table 1 summaries.
#[derive(Debug, Clone)]
pub struct BalsaraAndNk {
    pub balsara: Vec<f64>,
    pub balsara_zero_where_diverging: Vec<f64>,
    pub nk: Vec<f64>,
    pub nk_absolute: Vec<f64>,
}

impl BalsaraAndNk {
    /// (name, values, Table 1 summary) of each reading.
    pub fn summaries(&self) -> Vec<(&'static str, Summary)> {
        let s = |v: &[f64]| summarise(v, 0.3, 0.6);
        vec![
            ("B", s(&self.balsara)),
            ("B, 0 where ∇·v > 0", s(&self.balsara_zero_where_diverging)),
            ("NK (as printed)", s(&self.nk)),
            ("NK (|r·v|)", s(&self.nk_absolute)),
        ]
    }
}

/// One input file's results, for the caller's one-line report.
#[derive(Debug, Clone)]
pub struct Analysed {
    pub summary: PathBuf,
    pub particles: usize,
    pub dimensions: usize,
}

/// `<base><suffix>`: the files of one analysed snapshot share the base path.
fn sibling(base: &Path, suffix: &str) -> PathBuf {
    let mut s = base.as_os_str().to_owned();
    s.push(suffix);
    PathBuf::from(s)
}

/// Analyses one file and writes its outputs into `opts.out`.
pub fn analyse_file(path: &Path, opts: &AnalyseOptions) -> anyhow::Result<Analysed> {
    let wanted = if opts.positions_only {
        Wanted::PositionsOnly
    } else {
        Wanted::Everything
    };
    match crate::readers::read(path, wanted)? {
        AnySnapshot::Two(input) => run(input, opts),
        AnySnapshot::Three(input) => run(input, opts),
    }
}

/// Measures one snapshot (see the module documentation).
pub fn measure<const D: usize>(
    input: &Input<D>,
    radii: (f64, f64),
    bins: usize,
    positions_only: bool,
) -> anyhow::Result<Measured> {
    let n = input.position.len();
    if n < 2 {
        anyhow::bail!(
            "{}: {n} active particles, too few to measure",
            input.path.display()
        );
    }
    let profile = surface_density(&input.position, &input.mass, radii.0, radii.1, bins);
    let velocity = match (&input.velocity, positions_only) {
        (Some(v), false) => v.clone(),
        _ => vec![Vector::<D>::zeros(); n],
    };
    let mut particles = Particles::new(
        input.position.clone(),
        velocity,
        input.mass.clone(),
        input.smoothing_length[0],
    )?;
    particles.smoothing_length = input.smoothing_length.clone();
    let neighbours = sph_core::kernel::neighbours_for_eta(input.hfact, D);
    let config = SimulationConfig {
        neighbours,
        pressure: false,
        sound_speed: input.sound_speed,
        alpha: 0.0,
        beta: 0.0,
        spatial_reorder: false,
        ..Default::default()
    };
    let mut sim = Simulation::new(particles, Vec::new(), config, Box::new(NoSwitch))
        .map_err(|e| anyhow::anyhow!("{}: {e}", input.path.display()))?;
    sim.refresh()
        .map_err(|e| anyhow::anyhow!("{}: {e}", input.path.display()))?;
    // The engine keeps each particle's identity in `id` (here its index in the input).
    let ctx = sim.switch_context();
    let p = ctx.particles;
    let mut order = vec![0usize; n];
    for (slot, &id) in p.id.iter().enumerate() {
        order[id as usize] = slot;
    }
    let by_input = |v: &[f64]| order.iter().map(|&s| v[s]).collect::<Vec<f64>>();
    let h_ours = by_input(&p.smoothing_length);
    let rho_ours = by_input(&p.density);
    let mut differences: Vec<f64> = h_ours
        .iter()
        .zip(&input.smoothing_length)
        .map(|(a, b)| (a / b - 1.0).abs())
        .collect();
    differences.sort_by(f64::total_cmp);
    let h_difference = (differences[n / 2], differences[n - 1]);
    let switches = (!positions_only && input.velocity.is_some()).then(|| {
        let b = |prm: &BalsaraParams, s: usize| {
            balsara_factor(
                &p.velocity_gradient[s],
                p.sound_speed[s],
                p.smoothing_length[s],
                prm,
            )
        };
        let nk_of = |perpendicularity| {
            let nk = Nk::new(NkParams {
                perpendicularity,
                ..NkParams::default()
            });
            order
                .iter()
                .map(|&s| nk.particle_indicator(&ctx, s))
                .collect::<Vec<f64>>()
        };
        let default = BalsaraParams::default();
        let zero_div = BalsaraParams {
            zero_where_diverging: true,
            ..default
        };
        BalsaraAndNk {
            balsara: order.iter().map(|&s| b(&default, s)).collect(),
            balsara_zero_where_diverging: order.iter().map(|&s| b(&zero_div, s)).collect(),
            nk: nk_of(Perpendicularity::AsWritten),
            nk_absolute: nk_of(Perpendicularity::Absolute),
        }
    });
    let rotation_sense = match &input.velocity {
        Some(v) => alignment::rotation_sense(&input.position, v),
        None => 1.0,
    };
    let cc = |membership| {
        let prm = AlignmentParams {
            membership,
            ..AlignmentParams::default()
        };
        let c = alignment::coefficients(
            &input.position,
            &input.smoothing_length,
            rotation_sense,
            &prm,
        );
        let a = alignment::fractions(&c, prm.threshold);
        (c, a)
    };
    let (cc_with_self, alignments_with_self) = cc(Membership::IncludeSelf);
    let (cc_neighbours_only, alignments_neighbours_only) = cc(Membership::NeighboursOnly);
    Ok(Measured {
        profile,
        h_ours,
        rho_ours,
        h_difference,
        switches,
        cc_with_self,
        cc_neighbours_only,
        alignments_with_self,
        alignments_neighbours_only,
        rotation_sense,
    })
}

fn run<const D: usize>(input: Input<D>, opts: &AnalyseOptions) -> anyhow::Result<Analysed> {
    let bar = if opts.progress {
        let bar = indicatif::ProgressBar::new(3);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{prefix:>28} [{bar:20}] {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        bar
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_prefix(
        input
            .path
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default(),
    );
    let radii = match opts.radii {
        Some(r) => r,
        None => {
            let r: Vec<f64> = input.position.iter().map(cylindrical_radius).collect();
            let lo = r.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = r.iter().copied().fold(0.0, f64::max);
            (lo, hi * (1.0 + 1e-12))
        }
    };
    bar.set_message("h, ρ, B, NK and alignments");
    let measured = measure(&input, radii, opts.bins, opts.positions_only)?;
    bar.inc(1);
    bar.set_message("tables");
    let stem = input
        .path
        .file_name()
        .map(|f| f.to_string_lossy().replace('.', "_"))
        .unwrap_or_else(|| "snapshot".into());
    std::fs::create_dir_all(&opts.out)
        .map_err(|e| anyhow::anyhow!("{}: cannot create: {e}", opts.out.display()))?;
    let base = opts.out.join(&stem);
    let summary = report::write(&input, &measured, &base)?;
    bar.inc(1);
    bar.set_message("figures");
    plots::draw(&input, &measured, &base)?;
    bar.finish_and_clear();
    Ok(Analysed {
        summary,
        particles: input.position.len(),
        dimensions: D,
    })
}
