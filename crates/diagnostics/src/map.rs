//! SPH interpolation of the surface density onto a grid (for maps of 2D discs):
//!
//!   Σ(x) = Σ_j m_j W(|x − r_j|, h_j),
//!
//! with the 2D-normalised kernel, so that a 2D simulation's density is its surface density.

use rayon::prelude::*;
use sph_core::Kernel;
use sph_core::Vector;
use sph_core::neighbours::Tree;

/// Values on a regular grid, row-major from (x_min, y_min): `value[iy * nx + ix]` at the
/// centre of cell (ix, iy).
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    pub x: [f64; 2],
    pub y: [f64; 2],
    pub nx: usize,
    pub ny: usize,
    pub value: Vec<f64>,
}

impl Grid {
    /// Centre of cell (ix, iy).
    pub fn centre(&self, ix: usize, iy: usize) -> (f64, f64) {
        (
            self.x[0] + (ix as f64 + 0.5) * (self.x[1] - self.x[0]) / self.nx as f64,
            self.y[0] + (iy as f64 + 0.5) * (self.y[1] - self.y[0]) / self.ny as f64,
        )
    }
}

/// Σ at arbitrary points.
pub fn interpolate_points(
    kernel: Kernel,
    position: &[Vector<2>],
    mass: &[f64],
    smoothing_length: &[f64],
    points: &[(f64, f64)],
) -> Vec<f64> {
    let tree = Tree::build(position, smoothing_length);
    points
        .par_iter()
        .map_init(Vec::new, |found: &mut Vec<u32>, &(x, y)| {
            let at = Vector::<2>::new(x, y);
            found.clear();
            tree.reaching_beyond(&at, 0.0, found);
            found.sort_unstable();
            found
                .iter()
                .map(|&j| {
                    let j = j as usize;
                    let r = (position[j] - at).norm();
                    mass[j] * kernel.value::<2>(r, smoothing_length[j])
                })
                .sum()
        })
        .collect()
}

/// Σ on circles about the origin, each sampled at `samples` equal steps of azimuth from
/// φ = 0: the azimuths and, per radius, Σ at them (one neighbour tree for all circles).
pub fn interpolate_on_circles(
    kernel: Kernel,
    position: &[Vector<2>],
    mass: &[f64],
    smoothing_length: &[f64],
    radii: &[f64],
    samples: usize,
) -> (Vec<f64>, Vec<Vec<f64>>) {
    let phi: Vec<f64> = (0..samples)
        .map(|k| 2.0 * std::f64::consts::PI * k as f64 / samples as f64)
        .collect();
    let points: Vec<(f64, f64)> = radii
        .iter()
        .flat_map(|&r| phi.iter().map(move |&p| (r * p.cos(), r * p.sin())))
        .collect();
    let sigma = interpolate_points(kernel, position, mass, smoothing_length, &points);
    let circles = sigma.chunks(samples.max(1)).map(<[f64]>::to_vec).collect();
    (phi, circles)
}

/// Σ on the cells of `grid` (its `value` is replaced).
pub fn surface_density_grid(
    kernel: Kernel,
    position: &[Vector<2>],
    mass: &[f64],
    smoothing_length: &[f64],
    mut grid: Grid,
) -> Grid {
    let (nx, ny) = (grid.nx, grid.ny);
    let points: Vec<(f64, f64)> = (0..ny)
        .flat_map(|iy| (0..nx).map(move |ix| (ix, iy)))
        .map(|(ix, iy)| grid.centre(ix, iy))
        .collect();
    grid.value = interpolate_points(kernel, position, mass, smoothing_length, &points);
    grid
}
