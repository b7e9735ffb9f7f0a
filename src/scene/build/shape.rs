//! Shapes: spheres, rectangles, cubes, disks and mesh files.
//!
//! A static `to_world` is applied to the geometry once (world-space shapes); a keyed one leaves
//! the geometry in object space and moves it at render time ([`Shape::animated`]). Every key
//! obeys the rule a static `to_world` of that shape type does.

use super::{Builder, Result};
use crate::anim::Motion;
use crate::geometry::{Mat3, Transform};
use crate::scene::desc::{ShapeDesc, ShapeKindDesc};
use crate::shape::{self, Disk, Mesh, Shape, ShapeKind, Sphere};

impl Builder<'_> {
    pub(super) fn shape(&self, d: &ShapeDesc, path: &str) -> Result<Shape> {
        let c = &d.common;
        let tw_path = format!("{path}.to_world");
        let motion = match &d.kind {
            ShapeKindDesc::Sphere(_) => {
                self.motion(&c.to_world, &tw_path, |t, p| self.uniform_scale(t, p))?
            }
            ShapeKindDesc::Disk(_) => {
                self.motion(&c.to_world, &tw_path, |t, p| self.disk_scale(t, p))?
            }
            _ => self.motion(&c.to_world, &tw_path, |_, _| Ok(()))?,
        };
        // The geometry's own placement: the static transform, or identity (object space).
        let to_world = match &motion {
            Motion::Static(t) => *t,
            Motion::Animated(_) => Transform::IDENTITY,
        };
        let flip = c.flip_normals;
        let kind = match &d.kind {
            ShapeKindDesc::Sphere(s) => {
                let center = self.vec3(s.center, &format!("{path}.center"))?;
                let radius = self.positive(s.radius, &format!("{path}.radius"))?;
                // Effective transform: to_world · translate(center) · scale(radius); the scale
                // is uniform (checked above).
                let sx = to_world.m.x_axis.truncate().length();
                // A rotation turns the sphere's uv (Mitsuba's object-space uv).
                let rotation = Mat3::from_mat4(to_world.m) * (1.0 / sx);
                ShapeKind::Sphere(Sphere {
                    center: to_world.point(center),
                    radius: radius * sx,
                    flip_normals: flip,
                    rotation: (!rotation.abs_diff_eq(Mat3::IDENTITY, 1e-6)).then_some(rotation),
                })
            }
            ShapeKindDesc::Rectangle(_) => {
                let mut m = Mesh::rectangle(&to_world);
                m.flip_normals = flip;
                ShapeKind::Mesh(m)
            }
            ShapeKindDesc::Cube(_) => {
                let mut m = Mesh::cube(&to_world);
                m.flip_normals = flip;
                ShapeKind::Mesh(m)
            }
            ShapeKindDesc::Disk(_) => ShapeKind::Disk(Disk {
                to_world,
                flip_normals: flip,
            }),
            ShapeKindDesc::Obj(f) | ShapeKindDesc::Ply(f) => {
                let file = self.base_dir.join(&f.filename);
                let fpath = format!("{path}.filename");
                let opts = shape::MeshOptions {
                    to_world,
                    face_normals: f.face_normals,
                    flip_normals: flip,
                    flip_tex_coords: f.flip_tex_coords,
                };
                let loaded = if matches!(d.kind, ShapeKindDesc::Obj(_)) {
                    shape::load_obj_with(&file, &opts)
                } else {
                    shape::load_ply_with(&file, &opts)
                };
                let m = loaded.map_err(|e| self.err(fpath.clone(), e.to_string()))?;
                // All the scene's meshes with their BVH must fit in half of the machine's
                // memory; refused here, before the BVH is built.
                let total = self.triangles.get() + m.indices.len() as u64;
                self.triangles.set(total);
                let need = total * shape::input::BYTES_PER_TRIANGLE;
                let memory = shape::input::physical_memory();
                self.check(need <= memory / 2, &fpath, || {
                    format!(
                        "{}: the scene's meshes have {total} triangles so far, which need about {} with their BVH, more than half of this machine's {} of memory",
                        file.display(),
                        shape::input::bytes(need),
                        shape::input::bytes(memory)
                    )
                })?;
                if m.indices.is_empty() {
                    return Err(
                        self.err(fpath, format!("mesh {} has no triangles", file.display()))
                    );
                }
                ShapeKind::Mesh(m)
            }
        };
        match motion {
            Motion::Static(_) => Shape::new(kind),
            Motion::Animated(keys) => Shape::animated(kind, keys),
        }
        .map_err(|e| self.err(path, e.to_string()))
    }

    /// A sphere's `to_world` may scale only uniformly (Mitsuba's rule).
    fn uniform_scale(&self, t: &Transform, path: &str) -> Result<()> {
        let m = t.m;
        let sx = m.x_axis.truncate().length();
        let sy = m.y_axis.truncate().length();
        let sz = m.z_axis.truncate().length();
        let tol = 1e-4 * sx.max(sy).max(sz);
        self.check(
            (sx - sy).abs() <= tol && (sx - sz).abs() <= tol,
            path,
            || format!("a sphere allows only uniform scale, got axis scales ({sx}, {sy}, {sz})"),
        )
    }

    /// A disk's `to_world` must map the unit disk to a circle (Mitsuba's rule).
    fn disk_scale(&self, t: &Transform, path: &str) -> Result<()> {
        let m = t.m;
        let sx = m.x_axis.truncate().length();
        let sy = m.y_axis.truncate().length();
        let orth = m.x_axis.truncate().dot(m.y_axis.truncate()).abs() <= 1e-4 * sx * sy;
        self.check((sx - sy).abs() <= 1e-4 * sx.max(sy) && orth, path, || {
            format!("a disk allows no non-uniform scale in its plane, got ({sx}, {sy})")
        })
    }
}
