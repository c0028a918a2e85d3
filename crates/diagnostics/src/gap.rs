//! A planet's gap in an azimuthally averaged profile Σ(R)/Σ₀(R), measured as planet-disc
//! papers measure it (Kanagawa et al. 2015, 2016; Duffell & MacFadyen 2013): the minimum of
//! each trough beside the orbit, the width where Σ falls below half of Σ₀ and the width at
//! half the gap's depth, with the particles that sample the troughs. Pure functions of a
//! profile on fixed bins; the caller removes the gas bound to the planet first.

/// One trough of the gap: the lowest bin of Σ/Σ₀ on one side of the orbit.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Trough {
    /// The lowest Σ/Σ₀ of the side.
    pub minimum: f64,
    /// The centre of that bin (au).
    pub radius: f64,
    /// The particles in that bin.
    pub particles: u64,
}

/// The gap about an orbit of radius `a`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Gap {
    /// Σ/Σ₀ in the bin holding `a`: the co-orbital region, where gas on horseshoe orbits
    /// stays, not the gap's floor.
    pub at_orbit: f64,
    /// The trough inside the orbit (bins with centres in [a − search, a), `None` if the
    /// profile has none there).
    pub inner: Option<Trough>,
    /// The trough outside it (centres in (a, a + search]).
    pub outer: Option<Trough>,
    /// Width (au) of the region with Σ/Σ₀ < 1/2 about the orbit ([`width_below`]),
    /// Kanagawa et al. (2016)'s gap width.
    pub width_half_sigma0: f64,
    /// Width (au) of the region with Σ/Σ₀ below half the depth, (1 + depth)/2, with depth
    /// the lower of the two trough minima ([`width_below`]); 0 without a trough.
    pub width_half_depth: f64,
}

impl Gap {
    /// The gap's depth: the lower of the two trough minima (`None` without a trough).
    pub fn depth(&self) -> Option<f64> {
        match (self.inner, self.outer) {
            (Some(i), Some(o)) => Some(i.minimum.min(o.minimum)),
            (Some(t), None) | (None, Some(t)) => Some(t.minimum),
            (None, None) => None,
        }
    }
}

/// Measures the gap in `ratio` = Σ/Σ₀ on `edges` (`ratio.len() + 1` edges, increasing) with
/// `particles` per bin, about the orbit `a`: troughs searched within `search` of `a` on
/// each side, widths with the bins within `co_orbital` of `a` counted as gap whatever
/// their Σ (see [`width_below`]). Bins whose ratio is not finite (no gas at t = 0) are
/// skipped by the troughs.
pub fn measure(
    edges: &[f64],
    ratio: &[f64],
    particles: &[u64],
    a: f64,
    search: f64,
    co_orbital: f64,
) -> Gap {
    assert_eq!(edges.len(), ratio.len() + 1, "gap::measure: edges and bins");
    assert_eq!(
        ratio.len(),
        particles.len(),
        "gap::measure: bins and counts"
    );
    let centre = |k: usize| 0.5 * (edges[k] + edges[k + 1]);
    let lowest = |range: &mut dyn Iterator<Item = usize>| {
        range
            .filter(|&k| ratio[k].is_finite())
            .min_by(|&i, &j| ratio[i].total_cmp(&ratio[j]))
            .map(|k| Trough {
                minimum: ratio[k],
                radius: centre(k),
                particles: particles[k],
            })
    };
    let k_orbit = bin_of(edges, a);
    let bins = 0..ratio.len();
    let inner = lowest(
        &mut bins
            .clone()
            .filter(|&k| Some(k) != k_orbit && centre(k) < a && centre(k) >= a - search),
    );
    let outer = lowest(
        &mut bins.filter(|&k| Some(k) != k_orbit && centre(k) > a && centre(k) <= a + search),
    );
    let mut gap = Gap {
        at_orbit: k_orbit.map_or(f64::NAN, |k| ratio[k]),
        inner,
        outer,
        width_half_sigma0: width_below(edges, ratio, a, co_orbital, 0.5),
        width_half_depth: 0.0,
    };
    if let Some(depth) = gap.depth() {
        gap.width_half_depth = width_below(edges, ratio, a, co_orbital, 0.5 * (1.0 + depth));
    }
    gap
}

/// The bin of `edges` holding `r`.
fn bin_of(edges: &[f64], r: f64) -> Option<usize> {
    edges.windows(2).position(|w| w[0] <= r && r < w[1])
}

/// Width (au) of the gap in `ratio` = Σ/Σ₀ on `edges` about the orbit `a` at `level`: from
/// the inner edge of the trough inside the orbit to the outer edge of the trough outside
/// it, a trough being a run of bins with Σ/Σ₀ < `level` that begins within `co_orbital` of
/// `a`; the bins between the troughs count as gap whatever their Σ (gas on horseshoe orbits
/// and about the planet fills them). 0 if there is no trough on either side.
pub fn width_below(edges: &[f64], ratio: &[f64], a: f64, co_orbital: f64, level: f64) -> f64 {
    let centre = |k: usize| 0.5 * (edges[k] + edges[k + 1]);
    let near = |k: usize| (centre(k) - a).abs() <= co_orbital;
    let below = |k: usize| ratio[k] < level;
    let Some(k_p) = bin_of(edges, a) else {
        return 0.0;
    };
    // Inner trough: the nearest bin below the level at or inside k_p within the co-orbital
    // zone, then inwards while below; the outer one likewise.
    let inner = (0..=k_p).rev().take_while(|&k| near(k)).find(|&k| below(k));
    let outer = (k_p..ratio.len())
        .take_while(|&k| near(k))
        .find(|&k| below(k));
    if inner.is_none() && outer.is_none() {
        return 0.0;
    }
    let lo = inner.map_or(k_p, |mut k| {
        while k > 0 && below(k - 1) {
            k -= 1;
        }
        k
    });
    let hi = outer.map_or(k_p, |mut k| {
        while k + 1 < ratio.len() && below(k + 1) {
            k += 1;
        }
        k
    });
    edges[hi + 1] - edges[lo]
}

/// The gap depth Σ_min/Σ₀ = 1/(1 + 0.04 K) of Kanagawa et al. (2015, Eq. 11), with
/// K = q² (H/R)⁻⁵ α⁻¹ the planet-to-star mass ratio q, the aspect ratio H/R at the orbit and
/// the Shakura-Sunyaev α: the balance of the planet's torque and the viscous torque in a
/// steady gap. `None` for α ≤ 0 or not finite (no viscosity: the formula's limit is an
/// empty gap, which no finite resolution shows).
pub fn kanagawa_depth(q: f64, aspect_ratio: f64, alpha_ss: f64) -> Option<f64> {
    (alpha_ss.is_finite() && alpha_ss > 0.0).then(|| {
        let k = q * q * aspect_ratio.powi(-5) / alpha_ss;
        1.0 / (1.0 + 0.04 * k)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bins of 0.5 au from 7 to 13 au (12 bins), the orbit at 10 au in bin 6 [10, 10.5).
    fn edges() -> Vec<f64> {
        (0..=12).map(|k| 7.0 + 0.5 * k as f64).collect()
    }

    #[test]
    fn the_troughs_are_the_lowest_bins_beside_the_orbit_not_the_co_orbital_one() {
        //            7.25 7.75 8.25 8.75 9.25 9.75 10.25 10.75 11.25 11.75 12.25 12.75
        let ratio = [1.0, 1.0, 0.9, 0.4, 0.2, 0.6, 0.7, 0.5, 0.1, 0.3, 0.8, 1.0];
        let counts = [9, 9, 8, 4, 2, 6, 7, 5, 1, 3, 8, 9];
        let g = measure(&edges(), &ratio, &counts, 10.0, 3.0, 1.5);
        assert_eq!(g.at_orbit, 0.7);
        let inner = g.inner.unwrap();
        assert_eq!(
            (inner.minimum, inner.radius, inner.particles),
            (0.2, 9.25, 2)
        );
        let outer = g.outer.unwrap();
        assert_eq!(
            (outer.minimum, outer.radius, outer.particles),
            (0.1, 11.25, 1)
        );
        assert_eq!(g.depth(), Some(0.1));
        // Σ/Σ₀ < 1/2: the inner trough begins at 9.25 (within 1.5 au of 10) and runs out
        // to 8.5; the outer one begins at 11.25 (the 10.75 bin, 0.5, is not below) and ends
        // at 12.0: from 8.5 to 12.0.
        assert!((g.width_half_sigma0 - 3.5).abs() < 1e-12);
        // Half depth: Σ/Σ₀ < 0.55, which the 10.75 bin (0.5) joins: the same span here.
        assert!((g.width_half_depth - 3.5).abs() < 1e-12);
    }

    #[test]
    fn half_depth_and_half_sigma0_differ_for_a_shallow_gap() {
        // A gap 0.6 deep at its floor: nothing below 1/2, so Kanagawa's width is 0, while
        // at half depth (Σ/Σ₀ < 0.8) it spans 9.0 to 11.0.
        let ratio = [1.0, 1.0, 1.0, 0.9, 0.7, 0.6, 0.75, 0.7, 0.9, 1.0, 1.0, 1.0];
        let g = measure(&edges(), &ratio, &[1; 12], 10.0, 3.0, 1.0);
        assert_eq!(g.depth(), Some(0.6));
        assert_eq!(g.width_half_sigma0, 0.0);
        assert!((g.width_half_depth - 2.0).abs() < 1e-12);
    }

    #[test]
    fn a_profile_without_gas_beside_the_orbit_has_no_trough() {
        let mut ratio = [1.0; 12];
        for r in ratio.iter_mut().take(6) {
            *r = f64::NAN;
        }
        let g = measure(&edges(), &ratio, &[0; 12], 10.0, 3.0, 1.0);
        assert_eq!(g.inner, None);
        assert_eq!(g.outer.unwrap().minimum, 1.0);
        // Outside the bins: no bin holds the orbit.
        let g = measure(&edges(), &ratio, &[0; 12], 20.0, 3.0, 1.0);
        assert!(g.at_orbit.is_nan());
        assert_eq!((g.inner, g.outer, g.width_half_sigma0), (None, None, 0.0));
    }

    #[test]
    fn the_width_spans_both_troughs_and_the_co_orbital_bins_between() {
        let ratio = [1.0, 1.0, 1.0, 0.3, 0.3, 0.9, 0.9, 0.3, 0.3, 1.0, 1.0, 1.0];
        assert!((width_below(&edges(), &ratio, 10.0, 1.0, 0.5) - 3.0).abs() < 1e-12);
        // One trough, the inner one: from its inner edge to the orbit's bin.
        let ratio = [1.0, 1.0, 1.0, 0.3, 0.3, 0.9, 0.9, 1.0, 1.0, 1.0, 1.0, 1.0];
        assert!((width_below(&edges(), &ratio, 10.0, 1.0, 0.5) - 2.0).abs() < 1e-12);
        // A trough that begins beyond the co-orbital zone is not the gap.
        let ratio = [0.3, 0.3, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0];
        assert_eq!(width_below(&edges(), &ratio, 10.0, 1.0, 0.5), 0.0);
    }

    #[test]
    fn kanagawas_depth_follows_its_formula_and_its_limits() {
        // q = 1e-3, H/R = 0.05, α = 1e-3: K = 1e-6 · 3.2e6 / 1e-3 = 3200, 1/(1 + 128).
        let d = kanagawa_depth(1e-3, 0.05, 1e-3).unwrap();
        assert!((d - 1.0 / 129.0).abs() < 1e-12, "{d}");
        // Ten times the viscosity: K = 320, 1/(1 + 12.8).
        let d = kanagawa_depth(1e-3, 0.05, 1e-2).unwrap();
        assert!((d - 1.0 / 13.8).abs() < 1e-12, "{d}");
        assert_eq!(kanagawa_depth(1e-3, 0.05, 0.0), None);
        assert_eq!(kanagawa_depth(1e-3, 0.05, -2e-5), None);
        assert_eq!(kanagawa_depth(1e-3, 0.05, f64::NAN), None);
    }

    /// Unit bins on [0, 20], the orbit in bin 10 (a = 10.5), co-orbital zone ±1.5 au.
    fn width(low: &[(usize, f64)]) -> f64 {
        let edges: Vec<f64> = (0..=20).map(f64::from).collect();
        let mut ratio = vec![1.0; 20];
        for &(k, v) in low {
            ratio[k] = v;
        }
        width_below(&edges, &ratio, 10.5, 1.5, 0.5)
    }

    #[test]
    fn a_gap_of_unit_bins_spans_both_troughs_and_the_co_orbital_bins_between() {
        // Troughs at 8-9 and 11-12 about a co-orbital bin at 0.52: 8 to 13 au.
        let both = [(8, 0.3), (9, 0.4), (10, 0.52), (11, 0.4), (12, 0.3)];
        assert_eq!(width(&both), 5.0);
        // The same with the orbit's bin below 1/2: one run, the same width.
        let run = [(8, 0.3), (9, 0.4), (10, 0.45), (11, 0.4), (12, 0.3)];
        assert_eq!(width(&run), 5.0);
        // One trough, outside: from the orbit's bin to its outer edge.
        assert_eq!(width(&[(11, 0.4), (12, 0.3)]), 3.0);
        // No trough, or one that begins beyond the co-orbital zone: no gap.
        assert_eq!(width(&[]), 0.0);
        assert_eq!(width(&[(13, 0.3), (14, 0.3)]), 0.0);
    }
}
