//! Shapes: spheres, rectangles, cubes, disks and mesh files.

use super::{Builder, Result};
use crate::scene::desc::{ShapeDesc, ShapeKindDesc};
use crate::shape::{self, Disk, Mesh, Shape, ShapeKind, Sphere};

impl Builder<'_> {
    pub(super) fn shape(&self, d: &ShapeDesc, path: &str) -> Result<Shape> {
        let c = &d.common;
        let to_world = self.transform(&c.to_world, &format!("{path}.to_world"))?;
        let flip = c.flip_normals;
        let kind = match &d.kind {
            ShapeKindDesc::Sphere(s) => {
                let center = self.vec3(s.center, &format!("{path}.center"))?;
                let radius = self.positive(s.radius, &format!("{path}.radius"))?;
                // Effective transform: to_world · translate(center) · scale(radius); only uniform scale.
                let m = to_world.m;
                let sx = m.x_axis.truncate().length();
                let sy = m.y_axis.truncate().length();
                let sz = m.z_axis.truncate().length();
                let tol = 1e-4 * sx.max(sy).max(sz);
                self.check(
                    (sx - sy).abs() <= tol && (sx - sz).abs() <= tol,
                    &format!("{path}.to_world"),
                    || {
                        format!(
                            "a sphere allows only uniform scale, got axis scales ({sx}, {sy}, {sz})"
                        )
                    },
                )?;
                ShapeKind::Sphere(Sphere {
                    center: to_world.point(center),
                    radius: radius * sx,
                    flip_normals: flip,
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
            ShapeKindDesc::Disk(_) => {
                let m = to_world.m;
                let sx = m.x_axis.truncate().length();
                let sy = m.y_axis.truncate().length();
                let orth = m.x_axis.truncate().dot(m.y_axis.truncate()).abs() <= 1e-4 * sx * sy;
                self.check(
                    (sx - sy).abs() <= 1e-4 * sx.max(sy) && orth,
                    &format!("{path}.to_world"),
                    || format!("a disk allows no non-uniform scale in its plane, got ({sx}, {sy})"),
                )?;
                ShapeKind::Disk(Disk {
                    to_world,
                    flip_normals: flip,
                })
            }
            ShapeKindDesc::Obj(f) | ShapeKindDesc::Ply(f) => {
                let file = self.base_dir.join(&f.filename);
                let fpath = format!("{path}.filename");
                if !file.is_file() {
                    return Err(self.err(fpath, format!("mesh file not found: {}", file.display())));
                }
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
                if m.indices.is_empty() {
                    return Err(
                        self.err(fpath, format!("mesh {} has no triangles", file.display()))
                    );
                }
                ShapeKind::Mesh(m)
            }
        };
        Shape::new(kind).map_err(|e| self.err(path, e.to_string()))
    }
}
