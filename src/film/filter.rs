//! Reconstruction filters: how much a camera sample counts for each pixel around it.
//!
//! | filter | JSON | parameters | footprint |
//! |---|---|---|---|
//! | box (default) | `{"type": "box"}` | — | only the integer pixel the sample was generated in |
//! | gaussian | `{"type": "gaussian", "stddev": 0.5}` | `stddev` (px, default 0.5) | radius 4σ around the sample |
//!
//! Mitsuba 3 conventions (docs/conventions.md §8): pixel (i, j) covers `[i, i+1) × [j, j+1)` with its centre
//! at `+0.5`; the Gaussian is separable, `w(dx)·w(dy)`, with
//! `w(d) ≈ max(0, exp(−d²/2σ²) − exp(−r²/2σ²))` of the distance `d` from a sample to a pixel
//! centre, evaluated with Mitsuba's own polynomial approximation ([`GaussianKernel`]). Weights
//! are relative: a pixel is `Σ w·x / Σ w`, so no normalisation is needed. The box
//! filter is not a kernel at all: like Mitsuba's image block, it ignores the sub-pixel position.

/// Largest supported filter radius (px); it bounds the per-sample weight table on the stack.
pub const MAX_RADIUS: f32 = 15.0;

/// Smallest Gaussian σ (px): its radius 4σ must reach half a pixel, or samples between pixel
/// centres count for no pixel and a small σ renders black (Mitsuba's box filter adds an epsilon
/// to its 0.5 px radius for the same reason).
pub const MIN_STDDEV: f32 = 0.125;

/// A reconstruction filter. A scene states it as `sensor.film.rfilter`, which the render
/// settings read into this.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Filter {
    /// Each sample counts with weight 1 in the pixel it was generated in, and nowhere else.
    #[default]
    Box,
    /// Truncated, shifted Gaussian of standard deviation `stddev` px and radius `4·stddev`.
    Gaussian { stddev: f32 },
}

impl Filter {
    /// Mitsuba's default filter: a Gaussian with σ = 0.5 px (radius 2 px).
    pub const MITSUBA_DEFAULT: Filter = Filter::Gaussian { stddev: 0.5 };

    /// Checks the parameters; the scene parser reports the error with its JSON path.
    pub fn validate(&self) -> Result<(), String> {
        match *self {
            Filter::Box => Ok(()),
            Filter::Gaussian { stddev } => {
                if stddev.is_nan() || stddev < MIN_STDDEV || 4.0 * stddev > MAX_RADIUS {
                    Err(format!(
                        "gaussian stddev must be in [{MIN_STDDEV}, {}] px (its radius 4σ must cover half a pixel, or samples between pixel centres count for no pixel), got {stddev}",
                        MAX_RADIUS / 4.0
                    ))
                } else {
                    Ok(())
                }
            }
        }
    }

    /// Support radius in pixels (0.5 for the box, as Mitsuba reports it).
    pub fn radius(&self) -> f32 {
        match *self {
            Filter::Box => 0.5,
            Filter::Gaussian { stddev } => 4.0 * stddev,
        }
    }

    /// Pixels a tile must extend beyond the pixels it generates samples in, on each side, so
    /// that no splat is lost: a sample at `p ∈ [x0, x1)` reaches centres `i + 0.5` with
    /// `|i + 0.5 − p| < r`, i.e. `i ∈ [x0 − ⌈r⌉, x1 + ⌈r⌉)`.
    pub fn margin(&self) -> u32 {
        match *self {
            Filter::Box => 0,
            Filter::Gaussian { .. } => self.radius().ceil() as u32,
        }
    }

    /// One-dimensional weight at distance `d` (px) from a pixel centre, relative to `w(0)`'s
    /// unnormalised value `1 − exp(−r²/2σ²)`. The box returns 1 inside `|d| < 0.5`.
    pub fn eval_1d(&self, d: f32) -> f32 {
        match *self {
            Filter::Box => {
                if d.abs() < 0.5 {
                    1.0
                } else {
                    0.0
                }
            }
            Filter::Gaussian { stddev } => GaussianKernel::new(stddev).eval(d),
        }
    }
}

/// The Gaussian with its constants precomputed, for the splatting loop.
///
/// Evaluated as Mitsuba 3 does on the CPU (`src/rfilters/gaussian.cpp`, the kernel its
/// `llvm_*` variants splat with): a degree-9 minimax polynomial `p(x) ≈ exp(−x/2)` on
/// `x = d²/σ² ∈ [0, 16]`, shifted by `p(16)` so that it reaches zero at the radius 4σ, clamped
/// at 0. It differs from the exact truncated Gaussian by up to 7.4e-4 of the peak, so the two
/// renderers splat with the same weights. Checked by `tools/check_gaussian_filter.py`
/// (seed_case1, σ = 0.5, 1024 + 8192 spp, block variances from 32 passes each: χ²/B 1.107 against
/// Mitsuba, 1.09–1.12 between halves of either renderer's passes).
#[derive(Clone, Copy, Debug)]
pub(crate) struct GaussianKernel {
    pub radius: f32,
    /// Coefficients of the polynomial in d² (already divided by σ^2i, constant term shifted).
    coeff: [f32; 10],
}

/// Mitsuba's Remez fit of exp(−x/2) on [0, 16] (degree 9, minus its value at 16).
const REMEZ_EXP_HALF: [f64; 10] = [
    9.992604880e-1,
    -4.977025247e-1,
    1.222248550e-1,
    -1.932406282e-2,
    2.136713061e-3,
    -1.679873860e-4,
    9.202145248e-6,
    -3.329417433e-7,
    7.128382794e-9,
    -6.821193280e-11,
];

impl GaussianKernel {
    pub fn new(stddev: f32) -> Self {
        let radius = 4.0 * stddev;
        let mut coeff = [0.0f32; 10];
        let mut scale = 1.0f64;
        for (c, &r) in coeff.iter_mut().zip(&REMEZ_EXP_HALF) {
            *c = (r * scale) as f32;
            scale /= (stddev as f64) * (stddev as f64);
        }
        coeff[0] -= poly(&coeff, radius * radius);
        Self { radius, coeff }
    }

    #[inline]
    pub fn eval(&self, d: f32) -> f32 {
        if d.abs() >= self.radius {
            return 0.0;
        }
        poly(&self.coeff, d * d).max(0.0)
    }
}

/// Σ cᵢ xⁱ (Horner).
#[inline]
fn poly(c: &[f32; 10], x: f32) -> f32 {
    c.iter().rev().fold(0.0, |acc, &ci| acc * x + ci)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_relative_weights_match_mitsuba() {
        // docs/conventions.md §8.4: w(0.5) = 0.606, w(1) = 0.135, w(2) ≈ 0, relative to w(0).
        let f = Filter::MITSUBA_DEFAULT;
        let w0 = f.eval_1d(0.0);
        assert!((f.eval_1d(0.5) / w0 - 0.606).abs() < 1e-3);
        assert!((f.eval_1d(1.0) / w0 - 0.135).abs() < 1e-3);
        assert!(f.eval_1d(2.0) / w0 < 1e-6);
        assert_eq!(f.eval_1d(2.5), 0.0);
        assert_eq!(f.eval_1d(-0.5), f.eval_1d(0.5));
        assert_eq!(f.radius(), 2.0);
        assert_eq!(f.margin(), 2);
    }

    #[test]
    fn gaussian_is_mitsubas_polynomial_close_to_the_exact_kernel() {
        for stddev in [0.3f32, 0.5, 1.0, 2.0] {
            let k = GaussianKernel::new(stddev);
            let r = 4.0 * stddev;
            let floor = (-8.0f32).exp();
            for i in 0..=400 {
                let d = r * i as f32 / 400.0;
                let exact = ((-d * d / (2.0 * stddev * stddev)).exp() - floor).max(0.0);
                // The minimax error of the fit is 7.4e-4 (its constant term is 0.99926).
                assert!(
                    (k.eval(d) - exact).abs() < 1.0e-3,
                    "σ {stddev}, d {d}: {} vs {exact}",
                    k.eval(d)
                );
                assert!(k.eval(d) >= 0.0 && k.eval(-d) == k.eval(d));
            }
            assert!(k.eval(r * 0.999) < 1e-3 && k.eval(r) == 0.0);
            // Mitsuba's value at 0: its constant 0.99926 minus p(16) ≈ 4e-6 (the fit, not exp(−8)).
            assert!((k.eval(0.0) - 0.999_256).abs() < 2e-5, "{}", k.eval(0.0));
        }
    }

    #[test]
    fn box_is_the_unit_pixel() {
        let f = Filter::Box;
        assert_eq!(f.eval_1d(0.49), 1.0);
        assert_eq!(f.eval_1d(0.5), 0.0);
        assert_eq!(f.margin(), 0);
        assert_eq!(f.radius(), 0.5);
    }

    #[test]
    fn gaussian_stddev_is_validated() {
        assert!(Filter::Box.validate().is_ok());
        assert!(Filter::Gaussian { stddev: 0.5 }.validate().is_ok());
        assert!(
            Filter::Gaussian {
                stddev: MAX_RADIUS / 4.0
            }
            .validate()
            .is_ok()
        );
        assert!(Filter::Gaussian { stddev: MIN_STDDEV }.validate().is_ok());
        for stddev in [0.0, -1.0, f32::NAN, 8.0, 0.1, 1e-3] {
            assert!(Filter::Gaussian { stddev }.validate().is_err(), "{stddev}");
        }
    }
}
