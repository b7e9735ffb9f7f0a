//! `to_world` chains to affine transforms, and keys of chains to [`Motion`]s.

use super::{Builder, Result};
use crate::anim::{AnimatedTransform, Motion};
use crate::geometry::{Mat4, Transform, Vec3};
use crate::scene::desc::{MatrixDesc, ScaleDesc, ToWorldDesc, TransformOp};

impl Builder<'_> {
    /// A static or keyed `to_world` at `path`. `check(transform, path)` applies the owner's own
    /// rule (a sphere's uniform scale, a camera's lack of scale) to the static transform or to
    /// each key, so a keyed `to_world` obeys exactly what a static one does.
    pub(super) fn motion(
        &self,
        d: &ToWorldDesc,
        path: &str,
        check: impl Fn(&Transform, &str) -> Result<()>,
    ) -> Result<Motion> {
        let keys = match d {
            ToWorldDesc::Static(ops) => {
                let t = self.transform(ops, path)?;
                check(&t, path)?;
                return Ok(Motion::Static(t));
            }
            ToWorldDesc::Keys(k) => &k.keys,
        };
        let mut mats = Vec::with_capacity(keys.len());
        for (i, key) in keys.iter().enumerate() {
            let p = format!("{path}.keys[{i}].to_world");
            let t = self.transform(&key.to_world, &p)?;
            check(&t, &p)?;
            mats.push((key.time, t.m));
        }
        AnimatedTransform::new(&mats)
            .map(Motion::Animated)
            .map_err(|e| self.err(format!("{path}.{}", e.location()), e.reason()))
    }

    pub(super) fn transform(&self, ops: &[TransformOp], path: &str) -> Result<Transform> {
        let mut m = Mat4::IDENTITY;
        for (i, op) in ops.iter().enumerate() {
            let p = format!("{path}[{i}]");
            let step = match op {
                TransformOp::Translate(t) => {
                    Mat4::from_translation(self.vec3(*t, &format!("{p}.translate"))?)
                }
                TransformOp::Rotate { axis, angle } => {
                    let a = self.vec3(*axis, &format!("{p}.rotate.axis"))?;
                    self.check(a.length() > 0.0, &format!("{p}.rotate.axis"), || {
                        "must not be zero".into()
                    })?;
                    let ang = self.finite(*angle, &format!("{p}.rotate.angle"))?;
                    Mat4::from_axis_angle(a.normalize(), ang.to_radians())
                }
                TransformOp::Scale(s) => {
                    let v = match s {
                        ScaleDesc::Uniform(s) => Vec3::splat(*s),
                        ScaleDesc::Axes(a) => Vec3::from_array(*a),
                    };
                    self.check(
                        v.is_finite() && v.x != 0.0 && v.y != 0.0 && v.z != 0.0,
                        &format!("{p}.scale"),
                        || format!("must be finite and non-zero, got {v}"),
                    )?;
                    Mat4::from_scale(v)
                }
                TransformOp::Matrix(mat) => {
                    let rows: [[f32; 4]; 4] = match mat {
                        MatrixDesc::Flat(f) => [
                            [f[0], f[1], f[2], f[3]],
                            [f[4], f[5], f[6], f[7]],
                            [f[8], f[9], f[10], f[11]],
                            [f[12], f[13], f[14], f[15]],
                        ],
                        MatrixDesc::Rows(r) => *r,
                    };
                    let affine = rows[3] == [0.0, 0.0, 0.0, 1.0];
                    self.check(affine, &format!("{p}.matrix"), || {
                        format!("must be affine (last row 0 0 0 1), got {:?}", rows[3])
                    })?;
                    Mat4::from_cols_array_2d(&rows).transpose()
                }
                TransformOp::LookAt { origin, target, up } => {
                    let o = self.vec3(*origin, &format!("{p}.look_at.origin"))?;
                    let t = self.vec3(*target, &format!("{p}.look_at.target"))?;
                    let u = self.vec3(*up, &format!("{p}.look_at.up"))?;
                    Transform::look_at(o, t, u)
                        .ok_or_else(|| {
                            self.err(
                                format!("{p}.look_at"),
                                "degenerate: target equals origin or up is parallel to the view direction",
                            )
                        })?
                        .m
                }
            };
            m *= step;
        }
        Transform::new(m).ok_or_else(|| self.err(path, "the transform is singular or not finite"))
    }
}
