//! `to_world` chains to affine transforms, and keys of chains to [`Motion`]s.

use super::{Builder, Result};
use crate::anim::{AnimatedTransform, Motion};
use crate::geometry::{Mat4, Transform, Vec3};
use crate::scene::desc::{LookAtDesc, MatrixDesc, RotateDesc, ScaleDesc, ToWorldDesc, TransformOp};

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
            if i > 0 {
                self.check_step_turns(&keys[i - 1].to_world, &key.to_world, &p, i)?;
            }
        }
        AnimatedTransform::new(&mats)
            .map(Motion::Animated)
            .map_err(|e| self.err(format!("{path}.{}", e.location()), e.reason()))
    }

    /// A `rotate` step animated by its angle, by a half turn or more between two keys, would
    /// be read from the matrices as the shorter turn the other way (200° looks like −160°):
    /// refuse it where the two keys' chains line up step by step (same steps, same axis).
    /// [`AnimatedTransform::new`] refuses what the matrices alone show.
    fn check_step_turns(
        &self,
        prev: &[TransformOp],
        next: &[TransformOp],
        path: &str,
        key: usize,
    ) -> Result<()> {
        if prev.len() != next.len() {
            return Ok(());
        }
        for (j, (a, b)) in prev.iter().zip(next).enumerate() {
            if let (
                TransformOp::Rotate(RotateDesc { axis: a0, angle: x }),
                TransformOp::Rotate(RotateDesc { axis: a1, angle: y }),
            ) = (a, b)
            {
                let (u, v) = (Vec3::from_array(*a0), Vec3::from_array(*a1));
                let parallel = u.cross(v).length() <= 1e-6 * u.length() * v.length();
                let same_sense = u.dot(v) >= 0.0;
                let turn = if same_sense { y - x } else { y + x };
                self.check(!parallel || turn.abs() < 180.0, &format!("{path}[{j}].rotate.angle"), || {
                    format!(
                        "turns by {}° from keys[{}]; a half turn or more between two keys is ambiguous, add a key in between",
                        turn.abs(),
                        key - 1
                    )
                })?;
            }
        }
        Ok(())
    }

    pub(super) fn transform(&self, ops: &[TransformOp], path: &str) -> Result<Transform> {
        let mut m = Mat4::IDENTITY;
        for (i, op) in ops.iter().enumerate() {
            let p = format!("{path}[{i}]");
            let step = match op {
                TransformOp::Translate(t) => {
                    Mat4::from_translation(self.vec3(*t, &format!("{p}.translate"))?)
                }
                TransformOp::Rotate(RotateDesc { axis, angle }) => {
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
                TransformOp::LookAt(LookAtDesc { origin, target, up }) => {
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
        Transform::try_new(m).map_err(|e| self.err(path, e.to_string()))
    }
}
