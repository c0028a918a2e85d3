//! The domain: open, or periodic along every axis.
//!
//! In a periodic box of side L_a along axis a, the separation of two particles is the
//! minimum image, r_ij,a − L_a round(r_ij,a / L_a); positions are wrapped into
//! [lower, lower + L) after each drift, and a neighbour search near a face is repeated about
//! the query point's images across it. The box must be wider than twice every search
//! radius, so that no particle is found through two images (checked: a typed error).

use crate::Vector;
use crate::error::SphError;

/// Open space, or a periodic box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Domain<const D: usize> {
    /// Lower corner of the periodic box (unused when open).
    pub lower: Vector<D>,
    /// Side lengths of the periodic box; `None` for open space.
    pub period: Option<Vector<D>>,
}

impl<const D: usize> Default for Domain<D> {
    fn default() -> Self {
        Self::open()
    }
}

impl<const D: usize> Domain<D> {
    /// Open space: separations are plain differences.
    pub fn open() -> Self {
        Self {
            lower: Vector::zeros(),
            period: None,
        }
    }

    /// A box [lower, upper) periodic along every axis.
    pub fn periodic(lower: Vector<D>, upper: Vector<D>) -> Result<Self, SphError> {
        for a in 0..D {
            let side = upper[a] - lower[a];
            crate::error::check_range(
                "periodic_box side (upper − lower)",
                side,
                side > 0.0 && lower[a].is_finite(),
                "(0, ∞) on every axis",
            )?;
        }
        Ok(Self {
            lower,
            period: Some(upper - lower),
        })
    }

    /// x_a − x_b, the minimum image in a periodic box.
    #[inline]
    pub fn separation(&self, a: &Vector<D>, b: &Vector<D>) -> Vector<D> {
        let mut d = a - b;
        if let Some(l) = &self.period {
            for k in 0..D {
                d[k] -= l[k] * (d[k] / l[k]).round();
            }
        }
        d
    }

    /// The image of `a` nearest to `around` (`a` itself in open space, or where no face lies
    /// between them).
    #[inline]
    pub fn nearest_image(&self, a: &Vector<D>, around: &Vector<D>) -> Vector<D> {
        let mut y = *a;
        if let Some(l) = &self.period {
            for k in 0..D {
                y[k] -= l[k] * ((a[k] - around[k]) / l[k]).round();
            }
        }
        y
    }

    /// The position brought back into the box (unchanged in open space).
    #[inline]
    pub fn wrap(&self, x: &Vector<D>) -> Vector<D> {
        let mut y = *x;
        if let Some(l) = &self.period {
            for k in 0..D {
                let s = y[k] - self.lower[k];
                y[k] = self.lower[k] + s - l[k] * (s / l[k]).floor();
                // Round-off can land exactly on the upper face.
                if y[k] >= self.lower[k] + l[k] {
                    y[k] = self.lower[k];
                }
            }
        }
        y
    }

    /// Calls `f` with `x` and with each of its images across the faces closer than
    /// `radius`, in a fixed order. An error if the box is not wider than 2 `radius`.
    pub fn for_images(
        &self,
        x: &Vector<D>,
        radius: f64,
        mut f: impl FnMut(&Vector<D>),
    ) -> Result<(), SphError> {
        let Some(l) = &self.period else {
            f(x);
            return Ok(());
        };
        let narrowest = l.min();
        if 2.0 * radius >= narrowest {
            return Err(SphError::PeriodicBoxTooSmall {
                radius,
                side: narrowest,
            });
        }
        // Shift along each axis: 0, and ±L where x is within `radius` of a face.
        let mut shifts = [[0.0; 2]; D];
        let mut counts = [1usize; D];
        for k in 0..D {
            let s = x[k] - self.lower[k];
            if s < radius {
                shifts[k][counts[k] - 1] = l[k];
                counts[k] += 1;
            } else if l[k] - s < radius {
                shifts[k][counts[k] - 1] = -l[k];
                counts[k] += 1;
            }
        }
        let total: usize = counts.iter().product();
        for combo in 0..total {
            let mut image = *x;
            let mut rest = combo;
            for k in 0..D {
                let c = rest % counts[k];
                rest /= counts[k];
                if c > 0 {
                    image[k] += shifts[k][c - 1];
                }
            }
            f(&image);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimum_image_and_wrap_in_a_unit_box() {
        let d = Domain::<2>::periodic(Vector::zeros(), Vector::from([1.0, 2.0])).unwrap();
        let s = d.separation(&Vector::from([0.95, 0.1]), &Vector::from([0.05, 1.9]));
        assert!((s - Vector::from([-0.1, 0.2])).norm() < 1e-12, "{s}");
        let w = d.wrap(&Vector::from([1.25, -0.5]));
        assert!((w - Vector::from([0.25, 1.5])).norm() < 1e-12, "{w}");
        // Near a corner: the point and its three images; in the middle: the point alone.
        let mut n = 0;
        d.for_images(&Vector::from([0.05, 1.95]), 0.1, |_| n += 1)
            .unwrap();
        assert_eq!(n, 4);
        n = 0;
        d.for_images(&Vector::from([0.5, 1.0]), 0.1, |_| n += 1)
            .unwrap();
        assert_eq!(n, 1);
        assert!(matches!(
            d.for_images(&Vector::from([0.5, 1.0]), 0.6, |_| {}),
            Err(SphError::PeriodicBoxTooSmall { .. })
        ));
        assert!(Domain::<2>::periodic(Vector::zeros(), Vector::from([1.0, 0.0])).is_err());
    }
}
