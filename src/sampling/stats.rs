//! The few special functions the statistical tests need (the image comparison, the χ² harness), in `f64`: ln Γ, the regularised upper
//! incomplete gamma function Q(a, x), the χ² survival function and erfc; the regularised
//! incomplete beta function I_x(a, b) for Student's t, and the normal quantile.
//!
//! Q follows the classic split (Numerical Recipes §6.2): the power series of P(a, x) for
//! x < a + 1 (then Q = 1 − P, which is not small there), and Legendre's continued fraction for
//! Q itself, evaluated by the modified Lentz method, for x ≥ a + 1 — so the tail probabilities
//! we care about are computed directly, without cancellation, down to ~1e-300. Both converge in
//! O(√a) terms, so the thousands of degrees of freedom of a full image are fine.

use std::f64::consts::PI;

/// Lanczos approximation (g = 7, 9 terms), |error| < 1e-14 relative for x > 0.
pub fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x) Γ(1 − x) = π / sin(πx).
        return (PI / (PI * x).sin()).abs().ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    let t = x + 7.5;
    0.5 * (2.0 * PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

const EPS: f64 = 1e-16;
const MAX_ITER: usize = 10_000_000;

/// `x^a e^{−x} / Γ(a)`, the common prefactor, computed in logs.
fn prefactor(a: f64, x: f64) -> f64 {
    (a * x.ln() - x - ln_gamma(a)).exp()
}

/// P(a, x) by its power series (use for x < a + 1).
fn p_series(a: f64, x: f64) -> f64 {
    let mut ap = a;
    let mut del = 1.0 / a;
    let mut sum = del;
    for _ in 0..MAX_ITER {
        ap += 1.0;
        del *= x / ap;
        sum += del;
        if del.abs() < sum.abs() * EPS {
            break;
        }
    }
    sum * prefactor(a, x)
}

/// Q(a, x) by its continued fraction (use for x ≥ a + 1).
fn q_continued_fraction(a: f64, x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let mut b = x + 1.0 - a;
    let mut c = 1.0 / TINY;
    let mut d = 1.0 / b;
    let mut h = d;
    for i in 1..MAX_ITER {
        let an = -(i as f64) * (i as f64 - a);
        b += 2.0;
        d = an * d + b;
        if d.abs() < TINY {
            d = TINY;
        }
        c = b + an / c;
        if c.abs() < TINY {
            c = TINY;
        }
        d = 1.0 / d;
        let del = d * c;
        h *= del;
        if (del - 1.0).abs() < EPS {
            break;
        }
    }
    prefactor(a, x) * h
}

/// The regularised upper incomplete gamma function `Q(a, x) = Γ(a, x) / Γ(a)`, a > 0, x ≥ 0.
pub fn gamma_q(a: f64, x: f64) -> f64 {
    if x.is_nan() || a.is_nan() || a <= 0.0 || x < 0.0 {
        return f64::NAN;
    }
    if x == 0.0 {
        return 1.0;
    }
    if x == f64::INFINITY {
        return 0.0;
    }
    if x < a + 1.0 {
        (1.0 - p_series(a, x)).max(0.0)
    } else {
        q_continued_fraction(a, x)
    }
}

/// P(χ²_k > x): the p-value of a χ² statistic with `k` degrees of freedom.
pub fn chi2_sf(x: f64, k: f64) -> f64 {
    gamma_q(0.5 * k, 0.5 * x)
}

/// The complementary error function, via `erfc(x) = Q(1/2, x²)` for x ≥ 0.
pub fn erfc(x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    if x < 0.0 {
        2.0 - erfc(-x)
    } else {
        gamma_q(0.5, x * x)
    }
}

/// Two-sided normal tail probability P(|N(0,1)| > |z|) = erfc(|z|/√2).
pub fn normal_two_sided_p(z: f64) -> f64 {
    erfc(z.abs() * std::f64::consts::FRAC_1_SQRT_2)
}

/// The regularised incomplete beta function `I_x(a, b)`, a, b > 0, 0 ≤ x ≤ 1: the continued
/// fraction of DLMF 8.17.22 by the modified Lentz method, on the side where it converges fast
/// (x < (a + 1)/(a + b + 2), else through `I_x(a, b) = 1 − I_{1−x}(b, a)`).
pub fn beta_inc(a: f64, b: f64, x: f64) -> f64 {
    if x.is_nan() || !(a > 0.0 && b > 0.0) || !(0.0..=1.0).contains(&x) {
        return f64::NAN;
    }
    if x == 0.0 || x == 1.0 {
        return x;
    }
    if x > (a + 1.0) / (a + b + 2.0) {
        return 1.0 - beta_inc(b, a, 1.0 - x);
    }
    const TINY: f64 = 1e-300;
    let ln_front = a * x.ln() + b * (1.0 - x).ln() - (ln_gamma(a) + ln_gamma(b) - ln_gamma(a + b));
    // 1 / (1 + d_1 / (1 + d_2 / (1 + …))), d_{2m+1} = −(a+m)(a+b+m)x / ((a+2m)(a+2m+1)),
    // d_{2m} = m(b−m)x / ((a+2m−1)(a+2m)).
    let (mut c, mut d) = (1.0, 1.0 - (a + b) * x / (a + 1.0));
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..MAX_ITER {
        let m = m as f64;
        for num in [
            m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m)),
            -(a + m) * (a + b + m) * x / ((a + 2.0 * m) * (a + 2.0 * m + 1.0)),
        ] {
            d = 1.0 + num * d;
            if d.abs() < TINY {
                d = TINY;
            }
            c = 1.0 + num / c;
            if c.abs() < TINY {
                c = TINY;
            }
            d = 1.0 / d;
            h *= d * c;
        }
        if (d * c - 1.0).abs() < EPS {
            break;
        }
    }
    ln_front.exp() * h / a
}

/// Two-sided tail probability of Student's t with `nu` degrees of freedom, P(|T_ν| > |t|) =
/// `I_{ν/(ν+t²)}(ν/2, 1/2)`; the normal's for ν = ∞.
pub fn student_t_two_sided_p(t: f64, nu: f64) -> f64 {
    if nu == f64::INFINITY {
        return normal_two_sided_p(t);
    }
    if t.is_infinite() {
        return 0.0;
    }
    beta_inc(0.5 * nu, 0.5, nu / (nu + t * t))
}

/// The |z| with two-sided normal tail probability `p` (the inverse of [`normal_two_sided_p`]),
/// by bisection on erfc: exact to ~1e-12 for p down to 1e-300; ∞ for p = 0.
pub fn normal_two_sided_quantile(p: f64) -> f64 {
    if p.is_nan() || !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    if p == 0.0 {
        return f64::INFINITY;
    }
    let (mut lo, mut hi) = (0.0f64, 40.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if normal_two_sided_p(mid) > p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-13 {
            break;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    #[test]
    fn ln_gamma_known_values() {
        assert!(rel(ln_gamma(0.5), 0.5 * PI.ln()) < 1e-14);
        assert!(rel(ln_gamma(10.0), 362_880f64.ln()) < 1e-14);
        assert!(ln_gamma(1.0).abs() < 1e-14 && ln_gamma(2.0).abs() < 1e-14);
        // Stirling with three correction terms is exact to ~1e-16 relative at x = 1e5.
        let x = 1e5f64;
        let stirling = (x - 0.5) * x.ln() - x + 0.5 * (2.0 * PI).ln() + 1.0 / (12.0 * x)
            - 1.0 / (360.0 * x.powi(3));
        assert!(rel(ln_gamma(x), stirling) < 1e-13);
    }

    #[test]
    fn chi2_p_values_match_tables() {
        // Critical values of the χ² distribution (upper tail).
        assert!(rel(chi2_sf(3.841_458_820_694_124, 1.0), 0.05) < 1e-9);
        assert!(rel(chi2_sf(6.634_896_601_021_214, 1.0), 0.01) < 1e-9);
        assert!(rel(chi2_sf(18.307_038_053_275_146, 10.0), 0.05) < 1e-9);
        assert!(rel(chi2_sf(149.449_252_779_038_77, 100.0), 0.001) < 1e-6);
        // k = 2 is exponential: Q(1, x/2) = e^{−x/2}, far into the tail too.
        for x in [0.1, 1.0, 10.0, 100.0, 1000.0] {
            assert!(rel(chi2_sf(x, 2.0), (-0.5 * x).exp()) < 1e-12, "x={x}");
        }
        assert_eq!(chi2_sf(0.0, 5.0), 1.0);
        assert_eq!(chi2_sf(f64::INFINITY, 5.0), 0.0);
        assert!(chi2_sf(f64::NAN, 5.0).is_nan());
    }

    #[test]
    fn gamma_q_matches_the_poisson_sum_for_large_integer_a() {
        // For integer n, Q(n, x) = P(Poisson(x) < n) = Σ_{k<n} e^{−x} x^k / k!, summed here in
        // logs by the recurrence t_k = t_{k−1}·x/k — independent of ln Γ.
        for (n, x) in [
            (7u32, 3.0f64),
            (50, 40.0),
            (50, 65.0),
            (5000, 4900.0),
            (5000, 5300.0),
            (20000, 21000.0),
        ] {
            let mut logt = -x;
            let mut terms = vec![logt];
            for k in 1..n {
                logt += (x / k as f64).ln();
                terms.push(logt);
            }
            let m = terms.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            let expect = m.exp() * terms.iter().map(|t| (t - m).exp()).sum::<f64>();
            let got = gamma_q(n as f64, x);
            assert!(rel(got, expect) < 1e-9, "n={n} x={x}: {got} vs {expect}");
        }
    }

    #[test]
    fn student_t_and_normal_quantiles_match_tables() {
        // t_{0.975}(10) = 2.228138851986274, t_{0.9995}(15) = 4.072765195859651.
        assert!(rel(student_t_two_sided_p(2.228_138_851_986_274, 10.0), 0.05) < 1e-9);
        assert!(rel(student_t_two_sided_p(-4.072_765_195_859_651, 15.0), 0.001) < 1e-8);
        // ν = 1 is Cauchy, ν = 2 has a closed form.
        for t in [0.1f64, 1.0, 3.0, 30.0, 1e4] {
            // 1 − (2/π) atan t and 1 − t/√(t² + 2), in forms without cancellation.
            let cauchy = 2.0 / PI * (1.0 / t).atan();
            assert!(rel(student_t_two_sided_p(t, 1.0), cauchy) < 1e-10, "t={t}");
            let r = (t * t + 2.0).sqrt();
            let two = 2.0 / (r * (r + t));
            assert!(rel(student_t_two_sided_p(t, 2.0), two) < 1e-9, "t={t}");
        }
        // ν = 3: 1 − (2/π)(atan(x) + x/(1 + x²)), x = t/√3 (written as its complement).
        for t in [0.5f64, 2.0, 5.0, 20.0, 300.0] {
            let x = t / 3f64.sqrt();
            let three = 2.0 / PI * ((1.0 / x).atan() - x / (1.0 + x * x));
            assert!(rel(student_t_two_sided_p(t, 3.0), three) < 1e-8, "t={t}");
        }
        // t_{0.9995}(7) = 5.407882520, far in the tail of few degrees of freedom.
        assert!(rel(student_t_two_sided_p(5.407_882_520, 7.0), 0.001) < 1e-7);
        // Large ν tends to the normal.
        let z = 3.0;
        assert!(rel(student_t_two_sided_p(z, 1e7), normal_two_sided_p(z)) < 1e-5);
        assert_eq!(student_t_two_sided_p(0.0, 5.0), 1.0);
        // The quantile inverts the normal tail, far out too.
        for z in [0.0f64, 0.5, 1.959_963_984_540_054, 4.0, 10.0, 30.0] {
            let p = normal_two_sided_p(z);
            assert!(
                (normal_two_sided_quantile(p) - z).abs() < 1e-9 * z.max(1.0),
                "z={z}"
            );
        }
        assert_eq!(normal_two_sided_quantile(0.0), f64::INFINITY);
        // I_x(a, b) against the binomial sum: I_x(k, n−k+1) = P(Bin(n, x) ≥ k).
        let (n, x) = (12u32, 0.3f64);
        for k in 1..=n {
            let mut sum = 0.0;
            for j in k..=n {
                let c = (ln_gamma(n as f64 + 1.0)
                    - ln_gamma(j as f64 + 1.0)
                    - ln_gamma((n - j) as f64 + 1.0))
                .exp();
                sum += c * x.powi(j as i32) * (1.0 - x).powi((n - j) as i32);
            }
            let got = beta_inc(k as f64, (n - k + 1) as f64, x);
            assert!(rel(got, sum) < 1e-10, "k={k}: {got} vs {sum}");
        }
    }

    #[test]
    fn erfc_known_values() {
        assert!(rel(erfc(0.5), 0.479_500_122_186_953_5) < 1e-13);
        assert!(rel(erfc(1.0), 0.157_299_207_050_285_13) < 1e-13);
        assert!(rel(erfc(3.0), 2.209_049_699_858_544e-5) < 1e-12);
        assert!(rel(erfc(6.0), 2.151_973_671_249_891_3e-17) < 1e-11);
        assert!(rel(erfc(-1.0), 2.0 - 0.157_299_207_050_285_13) < 1e-14);
        assert_eq!(erfc(0.0), 1.0);
        // Two-sided normal: |z| = 1.959964 gives 5 %.
        assert!(rel(normal_two_sided_p(-1.959_963_984_540_054), 0.05) < 1e-9);
    }
}
