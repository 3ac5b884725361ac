//! The seal's estimate of its own sensitivity: the smallest amplitude of
//! uniform patch noise that its cells flag on 97% of the odd vertices.
//!
//! A noised odd vertex's edge stays valid when its coefficient stays in its
//! cell (or lands in another valid cell, 1 in `1 / valid_density`). The
//! estimate keeps only the odd vertex's own noise, uniform in [-a, a] per
//! coordinate (standard deviation a / sqrt 3 along any axis of the edge's
//! frame, taken as normal), and the distances from the sealed coefficient to
//! its cell's faces. It leaves out what the noise of the even vertices adds
//! (their share of the coefficient, a turned frame, a new descriptor key):
//! each of those only makes a miss less likely, so the amplitude it states is
//! caught at least as often as it says. An even vertex is flagged when any of
//! its edges is, so the share of all noised vertices flagged is at least that
//! of the odd ones.

/// The share of odd vertices the stated amplitude flags.
pub const TARGET: f64 = 0.97;
/// Edges sampled (evenly spread over the mesh) for the estimate.
pub const SAMPLES: usize = 4096;

/// Distances (absolute, along the frame's axes) from a sealed coefficient to
/// the faces of its cell, on the axes that are read (two on a flat frame).
#[derive(Clone, Copy, Debug)]
pub struct Margins {
    pub lo: [f64; 3],
    pub hi: [f64; 3],
    pub axes: usize,
}

impl Margins {
    /// The chance that noise of amplitude `a` keeps the coefficient in its cell.
    fn stays(&self, a: f64) -> f64 {
        let sigma = a / 3f64.sqrt();
        (0..self.axes)
            .map(|k| {
                0.5 * (erf(self.hi[k] / (sigma * 2f64.sqrt()))
                    + erf(self.lo[k] / (sigma * 2f64.sqrt())))
            })
            .product()
    }
}

/// The stride that samples about [`SAMPLES`] of `n` edges.
pub fn stride(n: usize) -> usize {
    n.div_ceil(SAMPLES).max(1)
}

/// The smallest amplitude (absolute) whose noise flags [`TARGET`] of the
/// odd vertices of `margins`, and 0 without any.
pub fn estimate(margins: &[Margins], valid_density: f64) -> f64 {
    if margins.is_empty() {
        return 0.0;
    }
    let flagged = |a: f64| {
        let stay: f64 = margins.iter().map(|m| m.stays(a)).sum::<f64>() / margins.len() as f64;
        (1.0 - stay) * (1.0 - valid_density)
    };
    // Below 1 - valid_density no amplitude reaches the target (not at M = 2).
    if flagged(f64::MAX.sqrt()) < TARGET {
        return f64::INFINITY;
    }
    let widest = margins
        .iter()
        .flat_map(|m| m.lo[..m.axes].iter().chain(&m.hi[..m.axes]).copied())
        .fold(0.0f64, f64::max);
    if widest <= 0.0 {
        return 0.0;
    }
    // Bisection on log a: the chance of a miss falls as a grows.
    let (mut lo, mut hi) = (widest * 1e-6, widest * 1e3);
    while flagged(hi) < TARGET {
        hi *= 16.0;
    }
    for _ in 0..40 {
        let mid = (lo * hi).sqrt();
        if flagged(mid) >= TARGET {
            hi = mid;
        } else {
            lo = mid;
        }
        if hi / lo < 1.0 + 1e-3 {
            break;
        }
    }
    hi
}

/// The error function (Abramowitz and Stegun 7.1.26, absolute error below
/// 1.5e-7: far below what the estimate's noise model resolves).
fn erf(x: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.327_591_1 * x.abs());
    let poly = t
        * (0.254_829_592
            + t * (-0.284_496_736
                + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let y = 1.0 - poly * (-x * x).exp();
    if x < 0.0 {
        -y
    } else {
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn centred(h: f64, axes: usize) -> Margins {
        Margins {
            lo: [h; 3],
            hi: [h; 3],
            axes,
        }
    }

    #[test]
    fn erf_matches_known_values() {
        for (x, want) in [
            (0.0, 0.0),
            (0.5, 0.520_499_877_8),
            (1.0, 0.842_700_792_9),
            (2.0, 0.995_322_265),
        ] {
            assert!((erf(x) - want).abs() < 2e-7, "erf({x}) = {}", erf(x));
            assert!((erf(-x) + want).abs() < 2e-7);
        }
    }

    #[test]
    fn one_centred_cell_on_one_axis_leaves_at_the_normal_quantile() {
        // One axis, the coefficient h from both faces: a miss needs |N| < h / sigma,
        // which has chance 3% at h / sigma = 0.0376 (two-sided normal quantile).
        let a = estimate(&[centred(1.0, 1)], 0.0);
        let sigma = a / 3f64.sqrt();
        assert!(
            (1.0 / sigma - 0.037_62).abs() < 2e-4,
            "h / sigma = {}",
            1.0 / sigma
        );
    }

    #[test]
    fn more_axes_and_smaller_cells_need_less_noise() {
        let one = estimate(&[centred(1.0, 1)], 1.0 / 1024.0);
        let three = estimate(&[centred(1.0, 3)], 1.0 / 1024.0);
        let small = estimate(&[centred(0.5, 3)], 1.0 / 1024.0);
        assert!(three < one, "{three} vs {one}");
        assert!((small / three - 0.5).abs() < 1e-2, "{small} vs {three}");
    }

    #[test]
    fn a_coefficient_on_a_face_leaves_half_the_time_on_that_axis() {
        // Half of all noise leaves through the near face, however small it is,
        // so the far face alone sets how much noise reaches the target.
        let near = Margins {
            lo: [0.0; 3],
            hi: [1.0; 3],
            axes: 1,
        };
        let a = estimate(&[near], 0.0);
        assert!(a > 0.0 && a < estimate(&[centred(1.0, 1)], 0.0));
    }

    #[test]
    fn the_valid_density_can_put_the_target_out_of_reach() {
        assert_eq!(estimate(&[centred(1.0, 3)], 0.5), f64::INFINITY);
        assert_eq!(estimate(&[], 0.001), 0.0);
    }
}
