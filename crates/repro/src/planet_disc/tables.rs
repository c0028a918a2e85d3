//! The markdown of a run: the table of cases, the gap as planet-disc papers measure it, the
//! AV dissipation by term, and, with several realisations, means ± standard errors and the
//! paper's orderings.

use super::{
    PlanetCaseResult, PlanetExperiment, aspect_ratio_at_orbit, gap_floor, width_half_depth,
};
use crate::config::Scale;
use diagnostics::dissipation::DissipationSplit;

/// The markdown table of the run.
pub fn markdown(exp: &PlanetExperiment, results: &[PlanetCaseResult], scale: Scale) -> String {
    let (m, hill) = exp.planet_mass_and_hill_radius();
    let mut s = format!(
        "# Figure 5: a {} M_J planet at {} au ({} particles, {} yr, scale `{}`)\n\n\
         Hill radius {:.3} au; softening {} R_H, accretion radius {} R_H; planet mass {:.3e} M_sun.\n\n",
        exp.planet.mass_jupiter,
        exp.planet.orbit_radius,
        exp.disc.particles,
        exp.physics.duration_years,
        match scale {
            Scale::Ci => "ci",
            Scale::Paper => "paper",
        },
        hill,
        exp.planet.softening_hill,
        exp.planet.accretion_hill,
        m
    );
    s.push_str("| case | gap depth Σ/Σ₀ at R_p | gap width (au, Σ/Σ₀ < 1/2) |");
    for r in &exp.output.wake_radii {
        s.push_str(&format!(" wake max/mean at {r} au |"));
    }
    s.push_str(" mean f away | mean f in wake | accreted by planet (M_sun) | by star | particles accreted | updates/s | mean active fraction | engine time (s) |\n|---|---|---|");
    for _ in &exp.output.wake_radii {
        s.push_str("---|");
    }
    s.push_str("---|---|---|---|---|---|---|---|\n");
    for r in results {
        let n = &r.numbers;
        s.push_str(&format!(
            "| {}{} | {:.3} | {:.2} |",
            r.label,
            if r.ours { " (ours)" } else { "" },
            n.gap_depth,
            n.gap_width
        ));
        for c in &n.wake_contrast {
            s.push_str(&format!(" {c:.3} |"));
        }
        // The engine's time since t = 0 over every resumed part of the case, and its rate; the
        // active fraction of the blocks this process ran ("—" where it ran none).
        let engine_seconds: f64 = r.phase_seconds.iter().sum();
        let rate = if r.timed_updates == 0 {
            "— | ".to_owned()
        } else {
            format!(
                "{:.3e} | ",
                r.timed_updates as f64 / engine_seconds.max(1e-9)
            )
        };
        let fraction = if r.particle_updates == 0 {
            "—".to_owned()
        } else {
            format!("{:.3}", r.mean_active_fraction)
        };
        let timing = if r.timed_updates == 0 {
            format!("{rate}{fraction} | —")
        } else {
            format!("{rate}{fraction} | {engine_seconds:.0}")
        };
        s.push_str(&format!(
            " {:.3} | {:.3} | {:.3e} | {:.3e} | {} | {timing}{} |\n",
            n.multiplier_away,
            n.multiplier_wake,
            r.accreted_planet,
            r.accreted_star,
            r.accreted_particles,
            r.resumed_from_years
                .map(|t| format!(" (resumed at {} yr)", resume_years(t)))
                .unwrap_or_default()
        ));
    }
    s.push_str(&gap_markdown(exp, results));
    s.push_str(&dissipation_markdown(results));
    s.push_str(&ensemble_markdown(exp, results));
    s.push_str("\nGap depth: Σ/Σ₀ in the radial bin of the planet's orbit (azimuthal average without the gas within 2 R_H of the planet, which is bound to it; Σ₀ the initial profile); gap width: from the inner edge of the trough inside the orbit to the outer edge of the trough outside it (troughs: runs of bins with Σ/Σ₀ < 1/2 that begin within 2 R_H of the orbit; the co-orbital bins between them count as gap whatever their Σ). Wake contrast: the largest over the mean Σ along a circle. Mean f: the AV multiplier of particles more than 3 au from the planet and 2 au from its orbit (away), and within 3 au of the planet outside 2 R_H (wake). Engine time: the seconds the engine spent stepping the case since t = 0, summed over the runs that resumed it (a part resumed from a checkpoint that kept no timings is left out, and updates/s is over the timed updates); mean active fraction: of the blocks this process ran.\n");
    s
}

/// The gap as planet-disc papers measure it ([`diagnostics::gap`]), one row per case.
fn gap_markdown(exp: &PlanetExperiment, results: &[PlanetCaseResult]) -> String {
    let (_, hill) = exp.planet_mass_and_hill_radius();
    let h_over_r = aspect_ratio_at_orbit(exp);
    let mut s = format!(
        "\n## The gap's troughs (at the end)\n\nH/R = {h_over_r:.4} at the orbit (H = {:.3} au); troughs searched within 5 R_H = {:.2} au of the orbit.\n\n| case | inner trough Σ/Σ₀ | at R (au) | particles in its bin | outer trough Σ/Σ₀ | at R (au) | particles in its bin | gap floor (lower trough) | width Σ/Σ₀ < 1/2 (au) | width at half depth (au) | h at R_p (au) | h/H at R_p |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        h_over_r * exp.planet.orbit_radius,
        5.0 * hill
    );
    let trough = |t: Option<diagnostics::gap::Trough>| match t {
        Some(t) => format!("{:.3} | {:.2} | {}", t.minimum, t.radius, t.particles),
        None => "— | — | —".to_owned(),
    };
    for r in results {
        let n = &r.numbers;
        let Some(g) = n.gap else {
            s.push_str(&format!(
                "| {} | not in this record (tabulate from the final checkpoint) |||||||||||\n",
                r.label
            ));
            continue;
        };
        let h = n.smoothing_length_at_orbit;
        s.push_str(&format!(
            "| {}{} | {} | {} | {} | {:.2} | {:.2} | {:.3} | {:.3} |\n",
            r.label,
            if r.ours { " (ours)" } else { "" },
            trough(g.inner),
            trough(g.outer),
            g.depth().map_or("—".to_owned(), |d| format!("{d:.3}")),
            g.width_half_sigma0,
            g.width_half_depth,
            h,
            h / (h_over_r * exp.planet.orbit_radius),
        ));
    }
    s.push_str("\nTroughs: the lowest bin of Σ/Σ₀ (the same azimuthal average as the gap depth, without the gas within 2 R_H of the planet) inside and outside the orbit's bin; the gap floor is the lower of the two, the depth planet-disc papers quote (Kanagawa et al. 2015), where Σ/Σ₀ at R_p is the co-orbital region's. Width at half depth: where Σ/Σ₀ < (1 + floor)/2, counted as the gap width is. Particles: how many sample the trough's bin (its Σ/Σ₀ is uncertain by about one over their square root). h at R_p: the mean smoothing length in the orbit's bin outside 2 R_H.\n");
    s
}

/// Which AV term dissipates, away from the planet and in its wake, at the end.
fn dissipation_markdown(results: &[PlanetCaseResult]) -> String {
    let mut s = String::from(
        "\n## Which AV term dissipates (at the end)\n\n\
         Σ m_i du_i/dt of the linear term α c̄ μ and of the quadratic term β μ², as the run's \
         form scales them (Eq. 2: both by the switch; `α only`: the linear one alone); \
         share: the quadratic term's; unswitched/run: the dissipation with β μ² at full \
         strength on the same pairs over the run's (1 where the switch leaves β alone). \
         Code units (M_sun au² per code time³).\n\n\
         | case | away: linear | away: quadratic | away: share | away: unswitched/run | wake: linear | wake: quadratic | wake: share | wake: unswitched/run |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    let cells = |d: &DissipationSplit| {
        format!(
            "{:.3e} | {:.3e} | {:.3} | {:.3}",
            d.linear,
            d.quadratic,
            d.quadratic_share(),
            d.unswitched_over_switched()
        )
    };
    for r in results {
        s.push_str(&format!(
            "| {} | {} | {} |\n",
            r.label,
            cells(&r.numbers.dissipation_away),
            cells(&r.numbers.dissipation_wake)
        ));
    }
    s
}

/// A checkpoint's time for a reader: the time is a sum of steps, so a checkpoint
/// written at 212 yr holds 211.99999999999997; rounded to a microyear it prints as 212.
fn resume_years(t: f64) -> f64 {
    (t * 1e6).round() / 1e6
}

/// A case's result as a member of an ensemble.
impl crate::ensemble::Realised for PlanetCaseResult {
    fn case_label(&self) -> &str {
        &self.case_label
    }
    fn realisation(&self) -> usize {
        self.realisation
    }
    fn is_row(&self, row: &crate::paper::Row) -> bool {
        !self.ours && self.switch == row.switch && (self.alpha - row.alpha).abs() < 1e-9
    }
}

/// With several realisations: each case's numbers as mean ± standard error, and the paper's
/// ordering of B and NK judged on the paired differences of the wake contrasts. Nothing for
/// one realisation.
fn ensemble_markdown(exp: &PlanetExperiment, results: &[PlanetCaseResult]) -> String {
    use crate::ensemble::{Measure, by_case, cell, orderings_markdown, values};
    let groups = by_case(results);
    let n = groups.iter().map(Vec::len).max().unwrap_or(1);
    if n < 2 {
        return String::new();
    }
    let mut s = format!(
        "\n## Over {n} realisations (mean ± standard error)\n\n| case | gap depth | gap width (au) |"
    );
    for r in &exp.output.wake_radii {
        s.push_str(&format!(" wake max/mean at {r} au |"));
    }
    s.push_str(
        " gap floor | width at half depth (au) | mean f away | mean f in wake |\n|---|---|---|",
    );
    for _ in &exp.output.wake_radii {
        s.push_str("---|");
    }
    s.push_str("---|---|---|---|\n");
    let f3 = |v: f64| format!("{v:.3}");
    for g in &groups {
        s.push_str(&format!(
            "| {} | {} | {} |",
            g[0].case_label,
            cell(&values(g, |r: &PlanetCaseResult| r.numbers.gap_depth), f3),
            cell(
                &values(g, |r: &PlanetCaseResult| r.numbers.gap_width),
                |v| format!("{v:.2}")
            ),
        ));
        for k in 0..exp.output.wake_radii.len() {
            s.push_str(&format!(
                " {} |",
                cell(
                    &values(g, |r: &PlanetCaseResult| r.numbers.wake_contrast[k]),
                    f3
                )
            ));
        }
        s.push_str(&format!(
            " {} | {} | {} | {} |\n",
            cell(&values(g, gap_floor), f3),
            cell(&values(g, width_half_depth), |v| format!("{v:.2}")),
            cell(
                &values(g, |r: &PlanetCaseResult| r.numbers.multiplier_away),
                f3
            ),
            cell(
                &values(g, |r: &PlanetCaseResult| r.numbers.multiplier_wake),
                f3
            ),
        ));
    }
    let names: Vec<String> = exp
        .output
        .wake_radii
        .iter()
        .map(|r| format!("wake contrast at {r} au"))
        .collect();
    type Reader = Box<dyn Fn(&PlanetCaseResult) -> f64>;
    let readers: Vec<Reader> = (0..names.len())
        .map(|k| Box::new(move |r: &PlanetCaseResult| r.numbers.wake_contrast[k]) as Reader)
        .collect();
    let measures: Vec<Measure<PlanetCaseResult>> = names
        .iter()
        .zip(&readers)
        .map(|(name, read)| (name.as_str(), read.as_ref()))
        .collect();
    s.push_str(&orderings_markdown(
        results,
        crate::paper::FIG5_ORDERINGS,
        &measures,
        |v| format!("{v:.3}"),
    ));
    s
}

#[cfg(test)]
mod tests {
    use super::resume_years;

    #[test]
    fn a_resume_time_prints_as_the_checkpoint_time() {
        // Forty steps of 5.3 yr sum to 212.00000000000014, not 212.
        let t = (0..40).fold(0.0, |t, _| t + 5.3);
        assert_ne!(t, 212.0);
        assert_eq!(format!("{}", resume_years(t)), "212");
        assert_eq!(format!("{}", resume_years(152.5)), "152.5");
    }
}
