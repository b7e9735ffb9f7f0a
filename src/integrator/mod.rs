//! Integrators: estimators of the radiance arriving along a camera ray.

pub mod path;

pub use path::PathIntegrator;

/// Which estimators the path tracer combines (for stability studies); `Mis` is the default.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Strategy {
    /// BSDF sampling and next-event estimation, weighted by the power heuristic.
    #[default]
    Mis,
    /// BSDF sampling only: emission found by it counts fully; delta lights are invisible.
    Bsdf,
    /// Next-event estimation only: emission found by BSDF sampling after a smooth bounce counts 0.
    Nee,
}

/// Counters gathered per tile and summed (for Mrays/s and `--stats`).
#[derive(Clone, Copy, Debug, Default)]
pub struct Stats {
    /// Closest-hit rays traced (camera and continuation rays).
    pub rays: u64,
    /// Shadow rays traced.
    pub shadow_rays: u64,
    /// Camera samples (paths).
    pub paths: u64,
    /// Rays with a non-finite origin or direction (overflowed arithmetic): not traced, their
    /// samples dropped as non-finite.
    pub nonfinite_rays: u64,
}

impl std::ops::AddAssign for Stats {
    fn add_assign(&mut self, o: Self) {
        self.rays += o.rays;
        self.shadow_rays += o.shadow_rays;
        self.paths += o.paths;
        self.nonfinite_rays += o.nonfinite_rays;
    }
}

/// Power heuristic with β = 2 (Veach 1997, eq. 9.13); non-finite results become 0 as in Mitsuba.
#[inline]
pub fn mis_power(a: f32, b: f32) -> f32 {
    let (a2, b2) = (a * a, b * b);
    let w = a2 / (a2 + b2);
    if w.is_finite() { w } else { 0.0 }
}
