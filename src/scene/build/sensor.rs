//! The sensor: film size, camera transform, field of view, clipping and lens.

use super::{Builder, Result};
use crate::camera::{self, Camera, FovAxis};
use crate::scene::desc::SensorDesc;

impl Builder<'_> {
    pub(super) fn camera(&self) -> Result<Camera> {
        let p = self.desc.sensor.params();
        let film = &p.film;
        let max = 1 << 15;
        self.check((1..=max).contains(&film.width), "sensor.film.width", || {
            format!("must be in [1, {max}], got {}", film.width)
        })?;
        self.check(
            (1..=max).contains(&film.height),
            "sensor.film.height",
            || format!("must be in [1, {max}], got {}", film.height),
        )?;
        let to_world = self.motion(&p.to_world, "sensor.to_world", |t, path| {
            let m = t.m;
            for (i, axis) in [m.x_axis, m.y_axis, m.z_axis].iter().enumerate() {
                let len = axis.truncate().length();
                self.check((len - 1.0).abs() < 1e-3, path, || {
                    format!("must not contain scale (axis {i} has length {len})")
                })?;
            }
            Ok(())
        })?;
        let (fov_deg, axis) = self.fov()?;
        let fov_x = camera::horizontal_fov(fov_deg, axis, film.width, film.height);
        let near = self.positive(p.near_clip, "sensor.near_clip")?;
        let far = self.positive(p.far_clip, "sensor.far_clip")?;
        self.check(far > near, "sensor.far_clip", || {
            format!("must exceed near_clip ({near}), got {far}")
        })?;
        let (aperture, focus) = match &self.desc.sensor {
            SensorDesc::Perspective(p) => {
                self.check(
                    p.aperture_radius.is_none(),
                    "sensor.aperture_radius",
                    || "only a `thinlens` sensor has an aperture".into(),
                )?;
                self.check(p.focus_distance.is_none(), "sensor.focus_distance", || {
                    "only a `thinlens` sensor has a focus distance".into()
                })?;
                (0.0, 0.0)
            }
            // Mitsuba: `aperture_radius` is required; `focus_distance` defaults to `far_clip`.
            SensorDesc::Thinlens(p) => (
                self.positive(
                    p.aperture_radius.ok_or_else(|| {
                        self.err("sensor", "missing field `aperture_radius` for a thinlens")
                    })?,
                    "sensor.aperture_radius",
                )?,
                self.positive(p.focus_distance.unwrap_or(far), "sensor.focus_distance")?,
            ),
        };
        let open = self.finite(p.shutter_open, "sensor.shutter_open")?;
        let close = self.finite(p.shutter_close, "sensor.shutter_close")?;
        self.check(close >= open, "sensor.shutter_close", || {
            format!("must be >= shutter_open ({open}), got {close}")
        })?;
        let mut camera = Camera::new(
            to_world,
            film.width,
            film.height,
            fov_x,
            near,
            far,
            aperture,
            focus,
        );
        camera.shutter_open = open;
        camera.shutter_close = close;
        self.camera_derived(&camera, p.fov.is_some())?;
        Ok(camera)
    }

    /// The quantities the camera multiplies together must stay finite for every ray it can
    /// generate, and its rays must start inside the scene's extent ([`super::MAX_COORDINATE`]):
    /// each field is valid alone, yet tan(fov/2), far_clip, focus_distance and aperture_radius
    /// meet in products (a ray's length per unit depth, its focus point, its far end) that can
    /// overflow f32 and reach the integrator as NaN. Each product is checked where it is made,
    /// naming the field that makes it overflow; the corner rays themselves are the backstop.
    fn camera_derived(&self, cam: &Camera, has_fov: bool) -> Result<()> {
        let fov_path = if has_fov {
            "sensor.fov"
        } else {
            "sensor.focal_length"
        };
        let (tx, ty) = cam.tan_half_fov();
        self.check(
            tx.is_finite() && ty.is_finite() && tx >= f32::MIN_POSITIVE && ty >= f32::MIN_POSITIVE,
            fov_path,
            || {
                format!(
                    "gives a {}×{} film the half-angle tangents ({tx:e}, {ty:e}); both must be finite and > 0",
                    cam.width, cam.height
                )
            },
        )?;
        // Length per unit of depth of the film's corner rays: 1 / cos θ.
        let secant = (1.0 + (tx as f64).powi(2) + (ty as f64).powi(2)).sqrt();
        let fits = |x: f64| x.is_finite() && x <= f32::MAX as f64;
        let lens = cam.aperture_radius > 0.0;
        if lens {
            // The focus plane's corners are points of the scene (and their squared distance
            // normalises the lens rays).
            let f = cam.focus_distance;
            self.check(
                f as f64 * secant <= super::MAX_COORDINATE as f64,
                "sensor.focus_distance",
                || {
                    format!(
                        "{f:e} times the corner rays' 1/cos θ ({:.4e}) puts the focus plane's corners beyond ±{:e}, where the triangle test's products of three coordinates overflow 32-bit floats",
                        secant as f32,
                        super::MAX_COORDINATE
                    )
                },
            )?;
        }
        // A ray from the lens' rim to the focus point is steeper than the pinhole's.
        let inv_z = if lens {
            (cam.focus_distance as f64 * secant + cam.aperture_radius as f64)
                / cam.focus_distance as f64
        } else {
            secant
        };
        let far = cam.far_clip as f64;
        self.check(fits(far * inv_z), "sensor.far_clip", || {
            format!(
                "{:e} times the corner rays' length per unit depth ({:.4e}) overflows 32-bit floats",
                cam.far_clip, inv_z as f32
            )
        })?;
        // Where rays start: the camera's position, moved by at most the aperture and by
        // near_clip along the corner rays.
        let lim = super::MAX_COORDINATE;
        self.check(cam.aperture_radius <= lim, "sensor.aperture_radius", || {
            format!(
                "must be at most {lim:e} (rays start on the lens), got {:e}",
                cam.aperture_radius
            )
        })?;
        let near = cam.near_clip as f64 * inv_z;
        self.check(near <= lim as f64, "sensor.near_clip", || {
            format!(
                "{} times the corner rays' length per unit depth ({:.4e}) starts rays beyond {lim:e} from the camera",
                cam.near_clip, inv_z as f32
            )
        })?;
        let mut times = vec![cam.shutter_open, cam.shutter_close];
        if let crate::anim::Motion::Animated(a) = &cam.to_world {
            times.extend(a.key_times());
        }
        for &time in &times {
            let o = cam.to_world.at(time).point(glam::Vec3::ZERO);
            self.check(o.abs().max_element() <= lim, "sensor.to_world", || {
                format!(
                    "places the camera at {o} (time {time}), beyond ±{lim:e}: the triangle test's products of three coordinates would overflow 32-bit floats"
                )
            })?;
        }
        // The backstop: the extreme rays, at every time the shutter can sample.
        for &time in &times {
            for (fx, fy) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (0.5, 0.5)] {
                for lens_u in [(0.5, 0.5), (0.0, 0.5), (1.0, 0.5), (0.5, 0.0), (0.5, 1.0)] {
                    let cs = crate::camera::CameraSample {
                        p_film: glam::Vec2::new(fx * cam.width as f32, fy * cam.height as f32),
                        u_lens: glam::Vec2::new(lens_u.0, lens_u.1),
                        time,
                        u_wavelength: 0.5,
                    };
                    let (ray, t_max) = cam.generate_ray(&cs);
                    self.check(
                        ray.o.is_finite()
                            && ray.d.is_finite()
                            && (ray.d.length() - 1.0).abs() < 1e-3
                            && t_max.is_finite()
                            && t_max > 0.0,
                        "sensor",
                        || {
                            format!(
                                "the camera's rays are not finite (origin {}, direction {}, length {t_max:e} at film corner ({fx}, {fy}), time {time}): its to_world, clip distances and lens overflow 32-bit floats together",
                                ray.o, ray.d
                            )
                        },
                    )?;
                    self.check(ray.o.abs().max_element() <= lim, "sensor", || {
                        format!(
                            "the camera's rays start at {}, beyond ±{lim:e}: the triangle test's products of three coordinates would overflow 32-bit floats",
                            ray.o
                        )
                    })?;
                }
            }
        }
        Ok(())
    }

    /// The field of view in degrees and the axis it spans: `fov` along `fov_axis`, or the
    /// diagonal one of `focal_length` (default 50 mm) on 36×24 mm film.
    pub(super) fn fov(&self) -> Result<(f32, FovAxis)> {
        let p = self.desc.sensor.params();
        let deg = match (p.fov, &p.focal_length) {
            (Some(_), Some(_)) => {
                return Err(self.err(
                    "sensor.fov",
                    "give either `fov` or `focal_length`, not both",
                ));
            }
            (Some(f), None) => {
                self.check(f.is_finite() && f > 0.0 && f < 180.0, "sensor.fov", || {
                    format!("must be in (0, 180) degrees, got {f}")
                })?;
                f
            }
            (None, fl) => {
                let s = fl.as_deref().unwrap_or("50mm");
                let mm = s
                    .strip_suffix("mm")
                    .unwrap_or(s)
                    .trim()
                    .parse::<f32>()
                    .ok()
                    .filter(|v| v.is_finite() && *v > 0.0);
                let mm = mm.ok_or_else(|| {
                    self.err(
                        "sensor.focal_length",
                        format!("expected a finite length > 0 like \"50mm\", got \"{s}\""),
                    )
                })?;
                camera::focal_length_to_diagonal_fov(mm)
            }
        };
        // A focal length gives a diagonal field of view; `fov_axis` is read only with `fov`.
        let axis = match p.fov {
            Some(_) => p.fov_axis,
            None => FovAxis::Diagonal,
        };
        Ok((deg, axis))
    }
}
