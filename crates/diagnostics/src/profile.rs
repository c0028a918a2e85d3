//! Surface density in annuli: Σ_k = M_k / (π (R_{k+1}² − R_k²)), with R the cylindrical
//! radius about the origin in the plane of the first two axes.

use sph_core::Vector;

/// A radial profile on fixed bins.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Profile {
    /// Bin edges, `bins + 1` values.
    pub edges: Vec<f64>,
    /// Surface density per bin (M_sun/au²).
    pub sigma: Vec<f64>,
}

impl Profile {
    /// Bin centres.
    pub fn centres(&self) -> Vec<f64> {
        self.edges.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect()
    }

    /// The largest Σ over the bins.
    pub fn maximum(&self) -> f64 {
        self.sigma.iter().copied().fold(0.0, f64::max)
    }
}

/// Cylindrical radius of a point.
pub fn cylindrical_radius<const D: usize>(x: &Vector<D>) -> f64 {
    if D == 1 {
        x[0].abs()
    } else {
        (x[0] * x[0] + x[1] * x[1]).sqrt()
    }
}

/// Σ(R) in `bins` equal annuli between `r_min` and `r_max`; particles outside are ignored.
pub fn surface_density<const D: usize>(
    position: &[Vector<D>],
    mass: &[f64],
    r_min: f64,
    r_max: f64,
    bins: usize,
) -> Profile {
    let width = (r_max - r_min) / bins as f64;
    let edges: Vec<f64> = (0..=bins).map(|k| r_min + k as f64 * width).collect();
    let mut m = vec![0.0; bins];
    for (x, &mi) in position.iter().zip(mass) {
        let r = cylindrical_radius(x);
        if r >= r_min && r < r_max {
            let k = (((r - r_min) / width) as usize).min(bins - 1);
            m[k] += mi;
        }
    }
    let sigma = m
        .iter()
        .enumerate()
        .map(|(k, &mk)| mk / (std::f64::consts::PI * (edges[k + 1].powi(2) - edges[k].powi(2))))
        .collect();
    Profile { edges, sigma }
}
