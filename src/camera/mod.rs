//! Perspective and thin-lens cameras with Mitsuba's conventions (docs/conventions.md §9).
//!
//! ```json
//! { "type": "perspective", "fov": 39.3, "fov_axis": "smaller",
//!   "to_world": [{ "look_at": { "origin": [0, 1, 6.8], "target": [0, 1, 0], "up": [0, 1, 0] } }],
//!   "film": { "width": 256, "height": 256 } }
//! ```
//! Camera-local axes: +x = left, +y = up, +z = forward (Mitsuba's `look_at`); row 0 is the top of
//! the image and the image is not mirrored. Rays start on the near plane.

use crate::anim::Motion;
use crate::geometry::{Ray, UVec2, Vec2, Vec3};
use crate::sampling::{Sampler, dims, warp};
use serde::{Deserialize, Serialize};

/// Everything a camera ray is generated from: one point of the pixel × lens × time × wavelength
/// domain of Kajiya's `L(x, ω, λ, t)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraSample {
    /// Continuous film position in pixels ((0, 0) = the top-left corner of the image).
    pub p_film: Vec2,
    /// Point on the unit square mapped to the aperture (unused by a pinhole).
    pub u_lens: Vec2,
    /// Scene time, in the shutter interval.
    pub time: f32,
    /// The number the wavelengths are drawn from (see [`crate::spectrum::SampledWavelengths`]).
    pub u_wavelength: f32,
}

/// Which image axis `fov` spans (a scene's `sensor.fov_axis`; default `x`, as Mitsuba).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FovAxis {
    #[default]
    X,
    Y,
    Diagonal,
    Smaller,
    Larger,
}

/// The horizontal field of view (radians) for a `fov` in degrees along `axis` (Mitsuba's `parse_fov`).
pub fn horizontal_fov(fov_deg: f32, axis: FovAxis, width: u32, height: u32) -> f32 {
    let (w, h) = (width as f32, height as f32);
    let half = (fov_deg.to_radians() * 0.5).tan();
    let axis = match axis {
        FovAxis::Smaller => {
            if w > h {
                FovAxis::Y
            } else {
                FovAxis::X
            }
        }
        FovAxis::Larger => {
            if w > h {
                FovAxis::X
            } else {
                FovAxis::Y
            }
        }
        a => a,
    };
    let half_x = match axis {
        FovAxis::X => half,
        FovAxis::Y => half * w / h,
        FovAxis::Diagonal => half * w / (w * w + h * h).sqrt(),
        FovAxis::Smaller | FovAxis::Larger => unreachable!(),
    };
    2.0 * half_x.atan()
}

/// Diagonal field of view (degrees) of a focal length on 36×24 mm film.
pub fn focal_length_to_diagonal_fov(focal_mm: f32) -> f32 {
    let diag = (36.0f32 * 36.0 + 24.0 * 24.0).sqrt();
    (2.0 * (diag / (2.0 * focal_mm)).atan()).to_degrees()
}

#[derive(Clone, Debug)]
pub struct Camera {
    /// Camera to world: static, or keyed (read at each sample's time).
    pub to_world: Motion,
    pub width: u32,
    pub height: u32,
    /// tan(fov_x / 2)
    tan_half_x: f32,
    /// tan(fov_y / 2) = tan_half_x · H / W
    tan_half_y: f32,
    pub near_clip: f32,
    pub far_clip: f32,
    /// Thin lens: aperture radius (0 = pinhole) and focus distance along the view axis.
    pub aperture_radius: f32,
    pub focus_distance: f32,
    pub shutter_open: f32,
    pub shutter_close: f32,
}

impl Camera {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        to_world: Motion,
        width: u32,
        height: u32,
        fov_x_rad: f32,
        near_clip: f32,
        far_clip: f32,
        aperture_radius: f32,
        focus_distance: f32,
    ) -> Self {
        let tan_half_x = (fov_x_rad * 0.5).tan();
        Self {
            to_world,
            width,
            height,
            tan_half_x,
            tan_half_y: tan_half_x * height as f32 / width as f32,
            near_clip,
            far_clip,
            aperture_radius,
            focus_distance,
            shutter_open: 0.0,
            shutter_close: 0.0,
        }
    }

    /// tan(fov_x / 2) and tan(fov_y / 2): the film's half extent at unit depth.
    pub fn tan_half_fov(&self) -> (f32, f32) {
        (self.tan_half_x, self.tan_half_y)
    }

    pub fn needs_lens_sample(&self) -> bool {
        self.aperture_radius > 0.0
    }

    /// The shutter is open for a non-zero interval: camera samples draw a time.
    pub fn needs_time_sample(&self) -> bool {
        self.shutter_close > self.shutter_open
    }

    /// The camera sample of `pixel` from the sampler's next dimensions. The one place their
    /// order is decided (as Mitsuba's sensor): film position (2D), wavelengths (1D), then the
    /// lens (2D) for a thin lens and the time (1D) when the shutter is open, each at its dimension
    /// of [`crate::sampling::dims`]; a pinhole with a closed shutter draws neither, so a static
    /// scene pays nothing for time.
    #[inline]
    pub fn sample(&self, pixel: UVec2, sampler: &mut impl Sampler) -> CameraSample {
        let p_film = Vec2::new(pixel.x as f32, pixel.y as f32) + sampler.next_2d();
        let u_wavelength = sampler.next_1d();
        let u_lens = if self.needs_lens_sample() {
            sampler.start_dimension(dims::LENS);
            sampler.next_2d()
        } else {
            Vec2::ZERO
        };
        let time = if self.needs_time_sample() {
            sampler.start_dimension(dims::TIME);
            let u = sampler.next_1d();
            self.shutter_open + u * (self.shutter_close - self.shutter_open)
        } else {
            self.shutter_open
        };
        CameraSample {
            p_film,
            u_lens,
            time,
            u_wavelength,
        }
    }

    /// The camera ray of `cs`: through its film position, from its point on the aperture, at its
    /// time. Returns the ray (origin on the near plane) and its extent.
    #[inline]
    pub fn generate_ray(&self, cs: &CameraSample) -> (Ray, f32) {
        let (pos, u_lens) = (cs.p_film, cs.u_lens);
        let u = pos.x / self.width as f32;
        let v = pos.y / self.height as f32;
        // Local +x is "left", so image-right is −x.
        let d_local = Vec3::new(
            -(2.0 * u - 1.0) * self.tan_half_x,
            (1.0 - 2.0 * v) * self.tan_half_y,
            1.0,
        );
        let (o_local, d_local) = if self.aperture_radius > 0.0 {
            // Thin lens: all rays through the lens meet at the point at depth focus_distance.
            let p_focus = d_local * self.focus_distance;
            let l = warp::square_to_uniform_disk_concentric(u_lens) * self.aperture_radius;
            let o = Vec3::new(l.x, l.y, 0.0);
            (o, p_focus - o)
        } else {
            (Vec3::ZERO, d_local)
        };
        let d_local = d_local.normalize();
        // Start at the near plane, end at the far plane (depth measured along +z).
        let inv_z = 1.0 / d_local.z;
        let to_world = self.to_world.at(cs.time);
        let o = to_world.point(o_local + d_local * (self.near_clip * inv_z));
        let d = to_world.vector(d_local).normalize();
        let t_max = (self.far_clip - self.near_clip) * inv_z;
        (
            Ray {
                o,
                d,
                time: cs.time,
            },
            t_max,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(p_film: Vec2, u_lens: Vec2) -> CameraSample {
        CameraSample {
            p_film,
            u_lens,
            time: 0.0,
            u_wavelength: 0.5,
        }
    }

    #[test]
    fn fov_axes() {
        // docs/conventions.md §9.1: a 64×32 film, fov = 2·atan(1/5) on y → horizontal tan = 2/5.
        let f = 2.0 * (1.0f32 / 5.0).atan();
        let fx = horizontal_fov(f.to_degrees(), FovAxis::Y, 64, 32);
        assert!(((fx * 0.5).tan() - 0.4).abs() < 1e-5);
        let fs = horizontal_fov(f.to_degrees(), FovAxis::Smaller, 64, 32);
        assert_eq!(fx, fs);
        let fl = horizontal_fov(f.to_degrees(), FovAxis::Larger, 64, 32);
        assert!(((fl * 0.5).tan() - 0.2).abs() < 1e-5);
    }

    #[test]
    fn orientation_is_not_mirrored() {
        // Looking down −z from +z with up +y: world +x must appear on the right, +y at the top.
        let t = crate::geometry::Transform::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y)
            .unwrap();
        let cam = Camera::new(
            Motion::Static(t),
            64,
            64,
            40f32.to_radians(),
            0.01,
            1e4,
            0.0,
            0.0,
        );
        let (r, _) = cam.generate_ray(&at(Vec2::new(63.5, 32.0), Vec2::ZERO));
        assert!(r.d.x > 0.0, "right column must look towards +x: {:?}", r.d);
        let (r, _) = cam.generate_ray(&at(Vec2::new(32.0, 0.5), Vec2::ZERO));
        assert!(r.d.y > 0.0, "top row must look towards +y: {:?}", r.d);
        let (r, _) = cam.generate_ray(&at(Vec2::new(32.0, 32.0), Vec2::ZERO));
        assert!((r.d - Vec3::NEG_Z).length() < 1e-5);
        assert!((r.o.z - 4.99).abs() < 1e-5, "starts on the near plane");
    }

    /// Counts the dimensions drawn; every number is 0.25.
    struct Counting(u32);
    impl Sampler for Counting {
        fn start_pixel_sample(&mut self, _: UVec2, _: u32) {
            self.0 = 0;
        }
        fn next_1d(&mut self) -> f32 {
            self.0 += 1;
            0.25
        }
        fn next_2d(&mut self) -> Vec2 {
            self.0 += 2;
            Vec2::splat(0.25)
        }
    }

    #[test]
    fn camera_sample_draws_lens_and_time_only_when_needed() {
        let t = crate::geometry::Transform::look_at(Vec3::ZERO, Vec3::Z, Vec3::Y).unwrap();
        let pinhole = Camera::new(Motion::Static(t), 8, 8, 0.5, 0.01, 1e4, 0.0, 0.0);
        let mut s = Counting(0);
        let cs = pinhole.sample(UVec2::new(3, 5), &mut s);
        assert_eq!(
            s.0, 3,
            "a static pinhole draws film (2) and wavelength (1) only"
        );
        assert_eq!(cs.p_film, Vec2::new(3.25, 5.25));
        assert_eq!((cs.time, cs.u_lens), (0.0, Vec2::ZERO));
        let mut lens = Camera::new(Motion::Static(t), 8, 8, 0.5, 0.01, 1e4, 0.1, 2.0);
        lens.shutter_open = 1.0;
        lens.shutter_close = 3.0;
        let mut s = Counting(0);
        let cs = lens.sample(UVec2::new(0, 0), &mut s);
        assert_eq!(s.0, 6, "lens (2) and time (1) follow");
        assert_eq!(cs.time, 1.5, "time = open + u·(close − open)");
        assert_eq!(
            lens.generate_ray(&cs).0.time,
            1.5,
            "the ray carries the time"
        );
    }

    #[test]
    fn thin_lens_focuses() {
        let t = crate::geometry::Transform::look_at(Vec3::ZERO, Vec3::Z, Vec3::Y).unwrap();
        let cam = Camera::new(
            Motion::Static(t),
            32,
            32,
            30f32.to_radians(),
            0.01,
            1e4,
            0.2,
            3.0,
        );
        let pos = Vec2::new(10.3, 20.7);
        let mut pts = vec![];
        for u in [
            Vec2::new(0.1, 0.2),
            Vec2::new(0.9, 0.5),
            Vec2::new(0.4, 0.95),
        ] {
            let (r, _) = cam.generate_ray(&at(pos, u));
            let t = (3.0 - r.o.z) / r.d.z;
            pts.push(r.at(t));
        }
        assert!((pts[0] - pts[1]).length() < 1e-4 && (pts[0] - pts[2]).length() < 1e-4);
    }
}
