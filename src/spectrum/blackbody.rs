//! Planck's law in Mitsuba's absolute units (docs/conventions.md §3.4).

/// Spectral radiance of a blackbody at `lambda_nm` and temperature `t` (K), in W·m⁻²·sr⁻¹·nm⁻¹:
/// `B(λ) = 1e-9 · 2hc² / (λ⁵ (exp(hc/(λkT)) − 1))` with λ in metres inside the formula.
pub fn planck(lambda_nm: f32, t: f32) -> f32 {
    if t <= 0.0 {
        return 0.0;
    }
    const C: f64 = 2.99792458e8;
    const H: f64 = 6.62607004e-34;
    const K: f64 = 1.38064852e-23;
    let l = lambda_nm as f64 * 1e-9;
    let l5 = l * l * l * l * l;
    (1e-9 * 2.0 * H * C * C / (l5 * ((H * C / (l * K * t as f64)).exp() - 1.0))) as f32
}

#[cfg(test)]
mod tests {
    #[test]
    fn planck_matches_mitsuba_value() {
        // docs/conventions.md §3.4: at 5000 K, B(500 nm) = 12107.
        let b = super::planck(500.0, 5000.0);
        assert!((b - 12107.0).abs() < 2.0, "{b}");
    }
}
