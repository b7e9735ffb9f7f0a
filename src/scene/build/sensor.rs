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
        Ok(camera)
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
                    .filter(|v| *v > 0.0);
                let mm = mm.ok_or_else(|| {
                    self.err(
                        "sensor.focal_length",
                        format!("expected a length like \"50mm\", got \"{s}\""),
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
