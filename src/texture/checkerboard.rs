//! Checkerboard (Mitsuba's `checkerboard` texture): two spectra in alternating cells of uv space.
//!
//! ```
//! # use neumann::{bsdf::Bsdf, texture::Texture};
//! let texture = r#"{ "type": "checkerboard", "color0": 0.8,
//!                    "color1": { "type": "rgb", "value": [0.1, 0.2, 0.6] },
//!                    "to_uv": [{ "scale": [4, 4, 1] }] }"#;
//! # let json = format!(r#"{{ "sensor": {{ "type": "perspective", "fov": 40 }},
//! #     "shapes": [{{ "type": "rectangle",
//! #                   "bsdf": {{ "type": "diffuse", "reflectance": {texture} }} }}] }}"#);
//! # let scene = neumann::scene::load_str(&json, "t.json".as_ref(), ".".as_ref()).unwrap();
//! # let Bsdf::Diffuse(d) = &scene.bsdfs[0] else { panic!() };
//! # let Texture::Checkerboard(c) = &d.reflectance else { panic!() };
//! # assert!(!c.is_color0(glam::Vec2::new(0.2, 0.05)));
//! ```
//! | name | type | default |
//! |---|---|---|
//! | `color0`, `color1` | spectrum (in the role of the field holding the texture) | 0.4, 0.2 |
//! | `to_uv` | transform steps, as `to_world` | identity |
//!
//! The lookup, as Mitsuba 3.9.1's `Checkerboard::eval`: `p = to_uv(uv)`, `f = p − ⌊p⌋` per
//! component (so uv wraps with period 1, negative uv included), and the cell is `color0` where
//! `f.x > ½` and `f.y > ½` agree (both or neither), `color1` where they differ. A unit square of
//! p thus holds 2 × 2 cells, `color0` at its lower left; a boundary `f = ½` belongs to the lower
//! cell. (Mitsuba's `eval_1`, the monochrome lookup used for e.g. a textured roughness, swaps the
//! two colours; spectral reflectances use `eval`, which this is.)
//!
//! `to_uv` is a 2D affine map. Mitsuba stores a 3×3 `ScalarAffineTransform3f` and, given a 4×4
//! transform, keeps its upper-left 2×2 block and the first two entries of its translation column
//! (`Transform::extract`), which is the 4×4 applied to the point (u, v, 0), reading x and y. The
//! scene's `to_uv` chain is that 4×4, so `{"scale": [4, 4, 1]}` repeats the pattern 4 times in
//! each direction and `{"rotate": {"axis": [0, 0, 1], "angle": 45}}` turns it in the uv plane.

use crate::spectrum::Spectrum;
use glam::{Affine2, Vec2};

#[derive(Clone, Debug, PartialEq)]
pub struct Checkerboard {
    pub color0: Spectrum,
    pub color1: Spectrum,
    /// Maps a hit's uv to the pattern's coordinates.
    pub to_uv: Affine2,
}

impl Checkerboard {
    /// True where the pattern shows `color0`.
    #[inline]
    pub fn is_color0(&self, uv: Vec2) -> bool {
        let p = self.to_uv.transform_point2(uv);
        let f = p - p.floor();
        (f.x > 0.5) == (f.y > 0.5)
    }

    /// The spectrum of the cell that `uv` lies in.
    #[inline]
    pub fn at(&self, uv: Vec2) -> &Spectrum {
        if self.is_color0(uv) {
            &self.color0
        } else {
            &self.color1
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Mat2;

    fn board(to_uv: Affine2) -> Checkerboard {
        Checkerboard {
            color0: Spectrum::Constant(0.4),
            color1: Spectrum::Constant(0.2),
            to_uv,
        }
    }

    #[test]
    fn cells_of_the_unit_square() {
        let b = board(Affine2::IDENTITY);
        // Lower left and upper right are color0, the other two color1.
        assert!(b.is_color0(Vec2::new(0.25, 0.25)));
        assert!(b.is_color0(Vec2::new(0.75, 0.75)));
        assert!(!b.is_color0(Vec2::new(0.75, 0.25)));
        assert!(!b.is_color0(Vec2::new(0.25, 0.75)));
        assert_eq!(b.at(Vec2::new(0.1, 0.9)), &Spectrum::Constant(0.2));
        assert_eq!(b.at(Vec2::new(0.9, 0.9)), &Spectrum::Constant(0.4));
        // f = ½ belongs to the lower cell (Mitsuba's test is `f > ½`); 0 and 1 start a cell.
        assert!(b.is_color0(Vec2::new(0.5, 0.5)));
        assert!(!b.is_color0(Vec2::new(0.5 + 1e-6, 0.5)));
        assert!(b.is_color0(Vec2::new(0.0, 0.0)));
        assert!(b.is_color0(Vec2::new(1.0, 0.25)));
    }

    #[test]
    fn uv_wraps_with_period_one_also_below_zero() {
        let b = board(Affine2::IDENTITY);
        for (u, v) in [
            (0.25, 0.25),
            (0.75, 0.25),
            (0.3, 0.8),
            (0.9, 0.6),
            (0.5, 0.1),
        ] {
            let p = Vec2::new(u, v);
            for shift in [
                Vec2::new(1.0, 0.0),
                Vec2::new(-1.0, 0.0),
                Vec2::new(0.0, -3.0),
                Vec2::new(-2.0, 5.0),
            ] {
                assert_eq!(b.is_color0(p), b.is_color0(p + shift), "{p} + {shift}");
            }
        }
        // −0.25 lies in [−0.5, 0) → f = 0.75, the upper half: same cell as 0.75.
        assert!(!b.is_color0(Vec2::new(-0.25, 0.25)));
        assert!(b.is_color0(Vec2::new(-0.25, -0.25)));
        assert!(b.is_color0(Vec2::new(-0.75, 0.25)));
    }

    #[test]
    fn to_uv_scales_turns_and_shifts_the_pattern() {
        // Scale 4: cells are 1/8 wide.
        let b = board(Affine2::from_scale(Vec2::splat(4.0)));
        assert!(b.is_color0(Vec2::new(0.06, 0.06)));
        assert!(!b.is_color0(Vec2::new(0.19, 0.06)));
        assert!(b.is_color0(Vec2::new(0.31, 0.06)));
        // Translation by ½ in u swaps the colours.
        let s = board(Affine2::from_translation(Vec2::new(0.5, 0.0)));
        for uv in [
            Vec2::new(0.1, 0.2),
            Vec2::new(0.7, 0.3),
            Vec2::new(0.6, 0.9),
        ] {
            assert_ne!(
                s.is_color0(uv),
                board(Affine2::IDENTITY).is_color0(uv),
                "{uv}"
            );
        }
        // A quarter turn maps (u, v) to (−v, u).
        let r = board(Affine2::from_mat2(Mat2::from_angle(
            std::f32::consts::FRAC_PI_2,
        )));
        let id = board(Affine2::IDENTITY);
        for uv in [
            Vec2::new(0.1, 0.2),
            Vec2::new(0.3, 0.7),
            Vec2::new(0.6, 0.9),
        ] {
            assert_eq!(
                r.is_color0(uv),
                id.is_color0(Vec2::new(-uv.y, uv.x)),
                "{uv}"
            );
        }
        // Scaling u only: cells half as wide along u, as tall as before along v.
        let st = board(Affine2::from_scale(Vec2::new(2.0, 1.0)));
        assert!(st.is_color0(Vec2::new(0.2, 0.2)));
        assert!(!st.is_color0(Vec2::new(0.3, 0.2)));
        assert!(st.is_color0(Vec2::new(0.6, 0.2)));
    }
}
