//! Fresnel equations and the mirror/refraction maps, in the local shading frame.
//!
//! Conventions as Mitsuba's `fresnel.h`: `eta` is the relative IOR η = η_int/η_ext of an interface
//! whose normal points to the exterior; `cos_theta_i < 0` means the ray arrives from the interior.

use crate::spectrum::SampledSpectrum;
use glam::{Vec3, Vec4};

/// Result of [`fresnel_dielectric`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DielectricFresnel {
    /// Unpolarised reflectance F ∈ [0, 1] (1 under total internal reflection).
    pub f: f32,
    /// Cosine of the refracted direction with the normal, signed opposite to `cos_theta_i`
    /// (0 under total internal reflection).
    pub cos_theta_t: f32,
    /// Relative IOR in the direction of travel, η_t/η_i: η when entering, 1/η when leaving.
    pub eta_it: f32,
    /// 1/`eta_it`; also the factor on the tangential components of the refracted direction.
    pub eta_ti: f32,
}

/// Exact unpolarised Fresnel reflectance of a dielectric interface (average of the s and p
/// amplitude reflectances squared), with total internal reflection.
#[inline]
pub fn fresnel_dielectric(cos_theta_i: f32, eta: f32) -> DielectricFresnel {
    let (eta_it, eta_ti) = if cos_theta_i >= 0.0 {
        (eta, 1.0 / eta)
    } else {
        (1.0 / eta, eta)
    };
    if eta == 1.0 {
        // Index-matched: no interface at all.
        return DielectricFresnel {
            f: 0.0,
            cos_theta_t: -cos_theta_i,
            eta_it,
            eta_ti,
        };
    }
    let ci = cos_theta_i.abs();
    // Snell: sin²θt = sin²θi / η_it².
    let cos2_t = 1.0 - (1.0 - ci * ci) * eta_ti * eta_ti;
    if cos2_t <= 0.0 {
        return DielectricFresnel {
            f: 1.0,
            cos_theta_t: 0.0,
            eta_it,
            eta_ti,
        };
    }
    let ct = cos2_t.sqrt();
    let rs = (ci - eta_it * ct) / (ci + eta_it * ct);
    let rp = (eta_it * ci - ct) / (eta_it * ci + ct);
    DielectricFresnel {
        f: 0.5 * (rs * rs + rp * rp),
        cos_theta_t: if cos_theta_i >= 0.0 { -ct } else { ct },
        eta_it,
        eta_ti,
    }
}

/// Exact unpolarised Fresnel reflectance of a conductor with complex relative IOR η + i·k, for
/// light arriving from outside (`cos_theta_i` ≥ 0), per wavelength lane.
///
/// Closed form of the s/p reflectances in terms of a² + b² = |n² − sin²θ| and
/// a = Re √(n² − sin²θ) (Moeller, "Optics", 1988, as in Mitsuba's `fresnel_conductor`).
#[inline]
pub fn fresnel_conductor(
    cos_theta_i: f32,
    eta: SampledSpectrum,
    k: SampledSpectrum,
) -> SampledSpectrum {
    let c = cos_theta_i.clamp(0.0, 1.0);
    eta.zip4(k, |eta, k| conductor4(c, eta, k))
}

/// [`fresnel_conductor`] on four lanes (`c` = cos θi clamped to [0, 1]).
#[inline(always)]
fn conductor4(c: f32, eta: Vec4, k: Vec4) -> Vec4 {
    let c2 = c * c;
    let s2 = 1.0 - c2;
    let t1 = eta * eta - k * k - Vec4::splat(s2);
    let a2b2 = (t1 * t1 + 4.0 * eta * eta * k * k)
        .max(Vec4::ZERO)
        .map(f32::sqrt);
    let a = (0.5 * (a2b2 + t1)).max(Vec4::ZERO).map(f32::sqrt);
    let term1 = a2b2 + Vec4::splat(c2);
    let term2 = 2.0 * c * a;
    let rs = (term1 - term2) / (term1 + term2);
    let term3 = a2b2 * c2 + Vec4::splat(s2 * s2);
    let term4 = term2 * s2;
    let denom = term3 + term4;
    // At normal incidence on η = k = 0 (outside a preset's data) term3 = term4 = 0: there the
    // p and s reflectances coincide, so take the ratio as 1 instead of 0/0.
    let ratio = Vec4::select(denom.cmpgt(Vec4::ZERO), (term3 - term4) / denom, Vec4::ONE);
    let rp = rs * ratio;
    (0.5 * (rs + rp)).clamp(Vec4::ZERO, Vec4::ONE)
}

/// Mirror `wi` about the normal +z.
#[inline]
pub fn reflect_z(wi: Vec3) -> Vec3 {
    Vec3::new(-wi.x, -wi.y, wi.z)
}

/// Mirror `wi` about the unit normal `m`.
#[inline]
pub fn reflect(wi: Vec3, m: Vec3) -> Vec3 {
    2.0 * wi.dot(m) * m - wi
}

/// Refract `wi` through the interface with unit normal `m`, given `cos_theta_t` and `eta_ti`
/// from [`fresnel_dielectric`] evaluated at `wi·m`.
#[inline]
pub fn refract(wi: Vec3, m: Vec3, cos_theta_t: f32, eta_ti: f32) -> Vec3 {
    m * (wi.dot(m) * eta_ti + cos_theta_t) - wi * eta_ti
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dielectric_normal_incidence_and_brewster() {
        let f = fresnel_dielectric(1.0, 1.5);
        assert!((f.f - 0.04).abs() < 1e-6);
        assert_eq!(f.cos_theta_t, -1.0);
        assert_eq!((f.eta_it, f.eta_ti), (1.5, 1.0 / 1.5));
        // From inside, the same reflectance and the inverse relative IOR.
        let g = fresnel_dielectric(-1.0, 1.5);
        assert!((g.f - 0.04).abs() < 1e-6);
        assert_eq!(g.cos_theta_t, 1.0);
        assert_eq!(g.eta_it, 1.0 / 1.5);
        // At Brewster's angle p-polarised reflection vanishes: F = rs²/2.
        let tb = 1.5f32.atan();
        let f = fresnel_dielectric(tb.cos(), 1.5);
        let (ci, ct) = (tb.cos(), (1.0 - tb.sin().powi(2) / 2.25).sqrt());
        let rs = (ci - 1.5 * ct) / (ci + 1.5 * ct);
        assert!((f.f - 0.5 * rs * rs).abs() < 1e-6);
        // Grazing incidence reflects everything.
        assert!((fresnel_dielectric(0.0, 1.5).f - 1.0).abs() < 1e-6);
        assert_eq!(fresnel_dielectric(0.3, 1.0).f, 0.0);
    }

    #[test]
    fn dielectric_total_internal_reflection_and_stokes_reciprocity() {
        let crit = (1.0f32 / 1.5).asin();
        let inside = fresnel_dielectric(-(crit + 0.01).cos(), 1.5);
        assert_eq!((inside.f, inside.cos_theta_t), (1.0, 0.0));
        let just = fresnel_dielectric(-(crit - 0.01).cos(), 1.5);
        assert!(just.f < 1.0 && just.cos_theta_t > 0.0);
        // F(θi, η) = F(θt, 1/η), i.e. reflectance is the same either way through the interface.
        for i in 0..20 {
            let ci = 0.05 + 0.95 * i as f32 / 19.0;
            let a = fresnel_dielectric(ci, 1.5);
            let b = fresnel_dielectric(a.cos_theta_t, 1.5);
            assert!((a.f - b.f).abs() < 2e-5, "{ci}: {} {}", a.f, b.f);
            assert!((b.cos_theta_t - ci).abs() < 1e-5);
        }
    }

    #[test]
    fn conductor_limits() {
        let one = SampledSpectrum::ONE;
        let zero = SampledSpectrum::ZERO;
        // η = 0, k = 1 (Mitsuba's "none") and η = k = 0 are perfect mirrors at every angle.
        for c in [1.0, 0.7, 0.2, 0.0] {
            for (e, k) in [(zero, one), (zero, zero)] {
                let r = fresnel_conductor(c, e, k);
                assert!(
                    (r - SampledSpectrum::ONE).abs().max_component() < 1e-6,
                    "{c} {r:?}"
                );
            }
        }
        // Normal incidence: ((n−1)² + k²)/((n+1)² + k²).
        let (n, k) = (0.2f32, 3.0f32);
        let r = fresnel_conductor(1.0, SampledSpectrum::splat(n), SampledSpectrum::splat(k))[0];
        let expect = ((n - 1.0).powi(2) + k * k) / ((n + 1.0).powi(2) + k * k);
        assert!((r - expect).abs() < 1e-6);
        // With k = 0 it must agree with the dielectric formula (below the critical angle).
        for i in 0..10 {
            let c = 0.1 + 0.9 * i as f32 / 9.0;
            let r = fresnel_conductor(c, SampledSpectrum::splat(1.5), zero)[0];
            assert!((r - fresnel_dielectric(c, 1.5).f).abs() < 1e-5, "{c}");
        }
    }

    #[test]
    fn refraction_obeys_snell() {
        let m = Vec3::new(0.2, -0.1, 0.97).normalize();
        let wi = Vec3::new(-0.5, 0.3, 0.8).normalize();
        let f = fresnel_dielectric(wi.dot(m), 1.5);
        let wt = refract(wi, m, f.cos_theta_t, f.eta_ti);
        assert!((wt.length() - 1.0).abs() < 1e-5);
        let sin_i = wi.cross(m).length();
        let sin_t = wt.cross(m).length();
        assert!((sin_i - 1.5 * sin_t).abs() < 1e-5);
        assert!((wt.dot(m) - f.cos_theta_t).abs() < 1e-5);
        // wi, m and wt are coplanar, and wt is on the far side.
        assert!(wi.cross(m).dot(wt).abs() < 1e-5 && wt.dot(m) < 0.0);
        let wr = reflect(wi, m);
        assert!((wr.dot(m) - wi.dot(m)).abs() < 1e-6 && (wr + wi).cross(m).length() < 1e-5);
    }
}
