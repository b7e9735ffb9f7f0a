//! Choosing one light for next-event estimation, in proportion to its power.

/// A discrete distribution over the scene's lights.
#[derive(Clone, Debug, Default)]
pub struct LightSampler {
    pmf: Vec<f32>,
    cdf: Vec<f32>,
}

impl LightSampler {
    /// Probabilities proportional to `weights`; uniform when they are all zero or not finite.
    pub fn new(weights: &[f32]) -> Self {
        let n = weights.len();
        if n == 0 {
            return Self::default();
        }
        let ok = weights.iter().all(|w| w.is_finite() && *w >= 0.0);
        let total: f64 = if ok {
            weights.iter().map(|&w| w as f64).sum()
        } else {
            0.0
        };
        let pmf: Vec<f32> = if total > 0.0 {
            weights.iter().map(|&w| (w as f64 / total) as f32).collect()
        } else {
            vec![1.0 / n as f32; n]
        };
        let mut cdf = Vec::with_capacity(n);
        let mut acc = 0.0f64;
        for &p in &pmf {
            acc += p as f64;
            cdf.push(acc as f32);
        }
        *cdf.last_mut().unwrap() = 1.0;
        Self { pmf, cdf }
    }

    pub fn is_empty(&self) -> bool {
        self.pmf.is_empty()
    }

    /// Pick a light: (index, probability). Lights with zero probability are never returned.
    #[inline]
    pub fn sample(&self, u: f32) -> Option<(usize, f32)> {
        if self.pmf.is_empty() {
            return None;
        }
        let mut i = self
            .cdf
            .partition_point(|&c| c <= u)
            .min(self.pmf.len() - 1);
        while self.pmf[i] == 0.0 && i > 0 {
            i -= 1;
        }
        (self.pmf[i] > 0.0).then_some((i, self.pmf[i]))
    }

    #[inline]
    pub fn pmf(&self, i: usize) -> f32 {
        self.pmf[i]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::chi2;

    #[test]
    fn proportional_and_fallback() {
        let s = LightSampler::new(&[1.0, 3.0]);
        assert_eq!(s.sample(0.1), Some((0, 0.25)));
        assert_eq!(s.sample(0.3), Some((1, 0.75)));
        assert_eq!(s.sample(0.999_999), Some((1, 0.75)));
        let u = LightSampler::new(&[0.0, 0.0, 0.0]);
        assert!((u.pmf(2) - 1.0 / 3.0).abs() < 1e-7);
        let z = LightSampler::new(&[0.0, 2.0]);
        assert_eq!(z.sample(0.0), Some((1, 1.0)));
    }

    /// The light chosen follows the pmf (the χ² driver over the lights); the light of power 0 is
    /// never chosen (drawing it would be an impossible sample).
    #[test]
    fn chi2_sample() {
        let s = LightSampler::new(&[1.0, 3.0, 0.0, 0.5, 7.0, 0.01]);
        chi2::assert_chi2(
            "light sampler",
            &chi2::Discrete { n: 6 },
            &chi2::Chi2Config::default(),
            |rng| {
                s.sample(rng.next_1d()).map(|(i, p)| {
                    assert_eq!(p, s.pmf(i));
                    i
                })
            },
            |i| s.pmf(i),
        );
    }
}
