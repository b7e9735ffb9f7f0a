//! Indices of refraction: Mitsuba 3's named dielectric IORs, Sellmeier glasses for dispersion, and
//! complex (η, k) presets for conductors.
//!
//! Dielectric names (`int_ior: "bk7"`) follow Mitsuba's `ior.h` table exactly, so a scene with the
//! defaults `int_ior = "bk7"`, `ext_ior = "air"` gets η = 1.5046/1.000277 = 1.50418 as in Mitsuba
//! (docs/conventions.md §6.4). Sellmeier glasses are a neumann extension: Mitsuba 3.9.1 has no
//! dispersion, so the converter must build its reference another way.

// The tables keep the digits of the published data, more than f32 holds.
#![allow(clippy::excessive_precision, clippy::approx_constant)]

use crate::spectrum::{PiecewiseLinear, Spectrum};

/// An index of refraction, constant or wavelength dependent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Ior {
    /// The same index at every wavelength (all Mitsuba 3.9.1 dielectrics).
    Constant(f32),
    /// Sellmeier's equation `n²(λ) = 1 + Σᵢ Bᵢ λ² / (λ² − Cᵢ)` with λ in µm and `c` in µm².
    Sellmeier { b: [f32; 3], c: [f32; 3] },
}

impl Ior {
    /// The index at `lambda_nm` (nm).
    #[inline]
    pub fn eval(&self, lambda_nm: f32) -> f32 {
        match *self {
            Ior::Constant(n) => n,
            Ior::Sellmeier { b, c } => {
                let l2 = (lambda_nm * 1e-3) * (lambda_nm * 1e-3);
                let n2 = 1.0
                    + b[0] * l2 / (l2 - c[0])
                    + b[1] * l2 / (l2 - c[1])
                    + b[2] * l2 / (l2 - c[2]);
                n2.max(0.0).sqrt()
            }
        }
    }

    /// Depends on wavelength, so a refraction must keep only the hero wavelength.
    #[inline]
    pub fn is_dispersive(&self) -> bool {
        matches!(self, Ior::Sellmeier { .. })
    }
}

impl Default for Ior {
    fn default() -> Self {
        Ior::Constant(1.0)
    }
}

/// Mitsuba's named IORs (`include/mitsuba/render/ior.h`, values "from Hecht, Optics, 4th ed.,
/// measured between 0 and 20 °C at ~589 nm"), in its order.
const DIELECTRIC_TABLE: &[(&str, f32)] = &[
    ("vacuum", 1.0),
    ("helium", 1.000036),
    ("hydrogen", 1.000132),
    ("air", 1.000277),
    ("carbon dioxide", 1.00045),
    ("water", 1.3330),
    ("acetone", 1.36),
    ("ethanol", 1.361),
    ("carbon tetrachloride", 1.461),
    ("glycerol", 1.4729),
    ("benzene", 1.501),
    ("silicone oil", 1.52045),
    ("bromine", 1.661),
    ("water ice", 1.31),
    ("fused quartz", 1.458),
    ("pyrex", 1.470),
    ("acrylic glass", 1.49),
    ("polypropylene", 1.49),
    ("bk7", 1.5046),
    ("sodium chloride", 1.544),
    ("amber", 1.55),
    ("pet", 1.5750),
    ("diamond", 2.419),
];

/// Names accepted by [`dielectric_preset`], in Mitsuba's order.
pub const DIELECTRIC_PRESETS: &[&str] = &[
    "vacuum",
    "helium",
    "hydrogen",
    "air",
    "carbon dioxide",
    "water",
    "acetone",
    "ethanol",
    "carbon tetrachloride",
    "glycerol",
    "benzene",
    "silicone oil",
    "bromine",
    "water ice",
    "fused quartz",
    "pyrex",
    "acrylic glass",
    "polypropylene",
    "bk7",
    "sodium chloride",
    "amber",
    "pet",
    "diamond",
];

/// Mitsuba's named IOR (case-insensitive, as Mitsuba lower-cases the name), e.g. `"bk7"` → 1.5046.
pub fn dielectric_preset(name: &str) -> Option<f32> {
    DIELECTRIC_TABLE
        .iter()
        .find(|(n, _)| n.eq_ignore_ascii_case(name))
        .map(|&(_, v)| v)
}

/// Names accepted by [`sellmeier_preset`].
pub const SELLMEIER_PRESETS: &[&str] = &["bk7", "sf11", "fused silica"];

/// Dispersive glasses (case-insensitive):
/// * `"bk7"` (alias `"n-bk7"`): Schott N-BK7 catalogue coefficients, n_d = 1.5168.
/// * `"sf11"`: Schott SF11 (as listed by refractiveindex.info, SCHOTT-SF/SF11), n_d = 1.7847.
/// * `"fused silica"` (alias `"fused quartz"`): I. H. Malitson, "Interspecimen comparison of the
///   refractive index of fused silica", JOSA 55, 1205 (1965), n_d = 1.4585.
pub fn sellmeier_preset(name: &str) -> Option<Ior> {
    let lower = name.to_ascii_lowercase();
    let (b, c) = match lower.as_str() {
        "bk7" | "n-bk7" => (
            [1.03961212, 0.231792344, 1.01046945],
            [0.00600069867, 0.0200179144, 103.560653],
        ),
        "sf11" => (
            [1.73848403, 0.311168974, 1.17490871],
            [0.0136068604, 0.0615960463, 121.922711],
        ),
        // Malitson gives the resonance wavelengths (µm); C is their square.
        "fused silica" | "fused quartz" => (
            [0.6961663, 0.4079426, 0.8974794],
            [
                0.0684043 * 0.0684043,
                0.1162414 * 0.1162414,
                9.896161 * 9.896161,
            ],
        ),
        _ => return None,
    };
    Some(Ior::Sellmeier { b, c })
}

/// Names accepted by [`conductor_preset`].
pub const CONDUCTOR_PRESETS: &[&str] = &["none", "Ag", "Al", "Au", "Cu"];

/// Complex IOR (η, k) of a named conductor, as piecewise-linear spectra over the measured range
/// (zero outside it, as Mitsuba's `irregular` spectra: docs/conventions.md §3.2).
///
/// `"none"` is Mitsuba's default: η = 0, k = 1, a perfect mirror (R = 1 at every angle).
/// The metal tables are the luxpop.com compilation that Mitsuba ships as `data/ior/<name>.eta.spd`
/// and `.k.spd` (its file headers cite "www.luxpop.com database"; pbrt-v4 carries the same numbers
/// as `metal-<name>-eta/k`), 298.8–885.6 nm on a uniform photon-energy grid, so that
/// `material: "Au"` here matches Mitsuba's `material: "Au"`.
pub fn conductor_preset(name: &str) -> Option<(Spectrum, Spectrum)> {
    let (eta, k): (&[f32], &[f32]) = match name {
        "none" => return Some((Spectrum::Constant(0.0), Spectrum::Constant(1.0))),
        "Ag" => (&AG_ETA, &AG_K),
        "Al" => (&AL_ETA, &AL_K),
        "Au" => (&AU_ETA, &AU_K),
        "Cu" => (&CU_ETA, &CU_K),
        _ => return None,
    };
    let table =
        |v: &[f32]| Spectrum::Piecewise(PiecewiseLinear::new(METAL_LAMBDA.to_vec(), v.to_vec()));
    Some((table(eta), table(k)))
}

// Wavelengths (nm) shared by the four metal tables (Mitsuba's Cu files start at the second node;
// the first, 298.76 nm, is outside the rendered 360–830 nm range anyway).
const METAL_LAMBDA: [f32; 56] = [
    298.75705, 302.400421, 306.133759, 309.960449, 313.884003, 317.908142, 322.036835, 326.274139,
    330.624481, 335.092377, 339.682678, 344.400482, 349.251221, 354.240509, 359.37442, 364.659332,
    370.10202, 375.709625, 381.489777, 387.450562, 393.600555, 399.948975, 406.505493, 413.280579,
    420.285339, 427.531647, 435.032196, 442.800629, 450.851562, 459.200653, 467.864838, 476.862213,
    486.212463, 495.936707, 506.057861, 516.600769, 527.592224, 539.061646, 551.040771, 563.564453,
    576.670593, 590.400818, 604.800842, 619.920898, 635.816284, 652.548279, 670.184753, 688.800964,
    708.481018, 729.318665, 751.41925, 774.901123, 799.897949, 826.561157, 855.063293, 885.601257,
];

const AG_ETA: [f32; 56] = [
    1.519, 1.496, 1.4325, 1.323, 1.142062, 0.932, 0.719062, 0.526, 0.388125, 0.294, 0.253313,
    0.238, 0.221438, 0.209, 0.194813, 0.186, 0.192063, 0.2, 0.198063, 0.192, 0.182, 0.173,
    0.172625, 0.173, 0.166688, 0.16, 0.1585, 0.157, 0.151063, 0.144, 0.137313, 0.132, 0.13025,
    0.13, 0.129938, 0.13, 0.130063, 0.129, 0.124375, 0.12, 0.119313, 0.121, 0.1255, 0.131,
    0.136125, 0.14, 0.140063, 0.14, 0.144313, 0.148, 0.145875, 0.143, 0.142563, 0.145, 0.151938,
    0.163,
];

const AG_K: [f32; 56] = [
    1.08, 0.882, 0.761063, 0.647, 0.550875, 0.504, 0.554375, 0.663, 0.818563, 0.986, 1.120687,
    1.24, 1.34525, 1.44, 1.53375, 1.61, 1.641875, 1.67, 1.735, 1.81, 1.87875, 1.95, 2.029375, 2.11,
    2.18625, 2.26, 2.329375, 2.4, 2.47875, 2.56, 2.64, 2.72, 2.798125, 2.88, 2.97375, 3.07,
    3.159375, 3.25, 3.348125, 3.45, 3.55375, 3.66, 3.76625, 3.88, 4.010625, 4.15, 4.293125, 4.44,
    4.58625, 4.74, 4.908125, 5.09, 5.28875, 5.5, 5.720624, 5.95,
];

const AL_ETA: [f32; 56] = [
    0.273375, 0.28, 0.286813, 0.294, 0.301875, 0.31, 0.317875, 0.326, 0.33475, 0.344, 0.353813,
    0.364, 0.374375, 0.385, 0.39575, 0.407, 0.419125, 0.432, 0.445688, 0.46, 0.474688, 0.49,
    0.506188, 0.523, 0.540063, 0.558, 0.577313, 0.598, 0.620313, 0.644, 0.668625, 0.695, 0.72375,
    0.755, 0.789, 0.826, 0.867, 0.912, 0.963, 1.02, 1.08, 1.15, 1.22, 1.3, 1.39, 1.49, 1.6, 1.74,
    1.91, 2.14, 2.41, 2.63, 2.8, 2.74, 2.58, 2.24,
];

const AL_K: [f32; 56] = [
    3.59375, 3.64, 3.689375, 3.74, 3.789375, 3.84, 3.894375, 3.95, 4.005, 4.06, 4.11375, 4.17,
    4.23375, 4.3, 4.365, 4.43, 4.49375, 4.56, 4.63375, 4.71, 4.784375, 4.86, 4.938125, 5.02,
    5.10875, 5.2, 5.29, 5.38, 5.48, 5.58, 5.69, 5.8, 5.915, 6.03, 6.15, 6.28, 6.42, 6.55, 6.7,
    6.85, 7.0, 7.15, 7.31, 7.48, 7.65, 7.82, 8.01, 8.21, 8.39, 8.57, 8.62, 8.6, 8.45, 8.31, 8.21,
    8.21,
];

const AU_ETA: [f32; 56] = [
    1.795, 1.812, 1.822625, 1.83, 1.837125, 1.84, 1.83425, 1.824, 1.812, 1.798, 1.782, 1.766,
    1.7525, 1.74, 1.727625, 1.716, 1.705875, 1.696, 1.68475, 1.674, 1.666, 1.658, 1.64725, 1.636,
    1.628, 1.616, 1.59625, 1.562, 1.502125, 1.426, 1.345875, 1.242, 1.08675, 0.916, 0.7545, 0.608,
    0.49175, 0.402, 0.3455, 0.306, 0.267625, 0.236, 0.212375, 0.194, 0.17775, 0.166, 0.161, 0.16,
    0.160875, 0.164, 0.1695, 0.176, 0.181375, 0.188, 0.198125, 0.21,
];

const AU_K: [f32; 56] = [
    1.920375, 1.92, 1.918875, 1.916, 1.911375, 1.904, 1.891375, 1.878, 1.86825, 1.86, 1.85175,
    1.846, 1.84525, 1.848, 1.852375, 1.862, 1.883, 1.906, 1.9225, 1.936, 1.94775, 1.956, 1.959375,
    1.958, 1.951375, 1.94, 1.9245, 1.904, 1.875875, 1.846, 1.814625, 1.796, 1.797375, 1.84, 1.9565,
    2.12, 2.32625, 2.54, 2.730625, 2.88, 2.940625, 2.97, 3.015, 3.06, 3.07, 3.15, 3.445812, 3.8,
    4.087687, 4.357, 4.610188, 4.86, 5.125813, 5.39, 5.63125, 5.88,
];

const CU_ETA: [f32; 56] = [
    1.400313, 1.38, 1.358438, 1.34, 1.329063, 1.325, 1.3325, 1.34, 1.334375, 1.325, 1.317812, 1.31,
    1.300313, 1.29, 1.281563, 1.27, 1.249062, 1.225, 1.2, 1.18, 1.174375, 1.175, 1.1775, 1.18,
    1.178125, 1.175, 1.172812, 1.17, 1.165312, 1.16, 1.155312, 1.15, 1.142812, 1.135, 1.131562,
    1.12, 1.092437, 1.04, 0.950375, 0.826, 0.645875, 0.468, 0.35125, 0.272, 0.230813, 0.214,
    0.20925, 0.213, 0.21625, 0.223, 0.2365, 0.25, 0.254188, 0.26, 0.28, 0.3,
];

const CU_K: [f32; 56] = [
    1.662125, 1.687, 1.703313, 1.72, 1.744563, 1.77, 1.791625, 1.81, 1.822125, 1.834, 1.85175,
    1.872, 1.89425, 1.916, 1.931688, 1.95, 1.972438, 2.015, 2.121562, 2.21, 2.177188, 2.13,
    2.160063, 2.21, 2.249938, 2.289, 2.326, 2.362, 2.397625, 2.433, 2.469187, 2.504, 2.535875,
    2.564, 2.589625, 2.605, 2.595562, 2.583, 2.5765, 2.599, 2.678062, 2.809, 3.01075, 3.24,
    3.458187, 3.67, 3.863125, 4.05, 4.239563, 4.43, 4.619563, 4.817, 5.034125, 5.26, 5.485625,
    5.717,
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dielectric_presets_match_mitsuba_table() {
        assert_eq!(DIELECTRIC_PRESETS.len(), DIELECTRIC_TABLE.len());
        for (name, (tname, _)) in DIELECTRIC_PRESETS.iter().zip(DIELECTRIC_TABLE) {
            assert_eq!(name, tname);
            assert!(dielectric_preset(name).is_some());
        }
        assert_eq!(dielectric_preset("bk7"), Some(1.5046));
        assert_eq!(dielectric_preset("BK7"), Some(1.5046));
        assert_eq!(dielectric_preset("Water Ice"), Some(1.31));
        assert_eq!(dielectric_preset("glass"), None);
        // docs/conventions.md §6.4: the default bk7/air gives 1.50418, and polypropylene/air 1.48959.
        let eta = dielectric_preset("bk7").unwrap() / dielectric_preset("air").unwrap();
        assert!((eta - 1.50418).abs() < 5e-6, "{eta}");
        let eta = dielectric_preset("polypropylene").unwrap() / dielectric_preset("air").unwrap();
        assert!((eta - 1.48959).abs() < 5e-6, "{eta}");
    }

    #[test]
    fn sellmeier_glasses_have_catalogue_indices() {
        // n_d at the helium d line, 587.56 nm (Schott catalogue / Malitson 1965).
        let nd = |name: &str| sellmeier_preset(name).unwrap().eval(587.56);
        assert!((nd("BK7") - 1.5168).abs() < 1e-4, "{}", nd("BK7"));
        assert!((nd("sf11") - 1.78472).abs() < 2e-4, "{}", nd("sf11"));
        assert!(
            (nd("fused silica") - 1.4585).abs() < 1e-4,
            "{}",
            nd("fused silica")
        );
        // N-BK7 at the F (486.13 nm) and C (656.27 nm) lines: 1.52238 and 1.51432 (Abbe 64.17).
        let bk7 = sellmeier_preset("n-bk7").unwrap();
        assert!((bk7.eval(486.13) - 1.52238).abs() < 1e-4);
        assert!((bk7.eval(656.27) - 1.51432).abs() < 1e-4);
        assert!(bk7.is_dispersive() && !Ior::Constant(1.5).is_dispersive());
        assert_eq!(Ior::Constant(1.33).eval(400.0), 1.33);
        assert!(sellmeier_preset("unobtainium").is_none());
    }

    #[test]
    fn conductor_presets_cover_the_visible_range() {
        for name in CONDUCTOR_PRESETS {
            let (eta, k) = conductor_preset(name).unwrap();
            for l in [360.0, 500.0, 830.0] {
                assert!(eta.eval_one(l) >= 0.0 && k.eval_one(l) > 0.0, "{name} {l}");
            }
        }
        let (eta, k) = conductor_preset("none").unwrap();
        assert_eq!((eta.eval_one(550.0), k.eval_one(550.0)), (0.0, 1.0));
        // Zero outside the tabulated range, as Mitsuba's irregular spectra.
        let (eta, k) = conductor_preset("Au").unwrap();
        assert_eq!((eta.eval_one(290.0), k.eval_one(900.0)), (0.0, 0.0));
        // A node of the table, and linear interpolation between nodes.
        assert!((eta.eval_one(619.920898) - 0.194).abs() < 1e-6);
        let mid = 0.5 * (604.800842 + 619.920898);
        assert!((k.eval_one(mid) - 0.5 * (3.015 + 3.06)).abs() < 1e-5);
        assert!(conductor_preset("au").is_none() && conductor_preset("Unobtainium").is_none());
    }
}
