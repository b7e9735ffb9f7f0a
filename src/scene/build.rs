//! From the description to the render scene: resolves references, checks every value's range
//! (errors carry the JSON path), loads meshes, builds the BVH and the light sampler.

use super::desc::*;
use super::{Scene, SceneError};
use crate::accel::Aggregate;
use crate::bsdf::{self, Bsdf, Diffuse};
use crate::camera::{self, Camera};
use crate::geometry::{Mat4, Transform, Vec3};
use crate::light::{
    AreaLight, ConstantLight, DirectionalLight, Emitter, Light, LightSampler, PointLight,
};
use crate::shape::{self, Disk, Mesh, Shape, ShapeKind, Sphere};
use crate::spectrum::{PiecewiseLinear, Spectrum};
use std::collections::HashMap;
use std::path::Path;

type Result<T> = std::result::Result<T, SceneError>;

/// How a spectrum-valued parameter is read (STYLE.md §5).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Role {
    /// Reflectance-like, bounded in [0, 1]; a number is a constant.
    Reflectance,
    /// Unbounded, e.g. a complex IOR's η or k; a number is a constant; RGB is refused
    /// (Mitsuba clamps RGB IORs to [0, 1] silently, pitfall 4).
    Unbounded,
    /// Emission; a number v means v·D65 and RGB is D65-based (Mitsuba §4.3).
    Illuminant,
}

struct Builder<'a> {
    desc: &'a SceneDesc,
    file: &'a Path,
    base_dir: &'a Path,
    bsdfs: Vec<Bsdf>,
    named_bsdf: HashMap<String, u32>,
}

/// Build the render scene from a parsed description.
pub fn build(desc: &SceneDesc, file: &Path, base_dir: &Path) -> Result<Scene> {
    let mut b = Builder {
        desc,
        file,
        base_dir,
        bsdfs: Vec::new(),
        named_bsdf: HashMap::new(),
    };
    b.build()
}

fn fmt_num(v: f32) -> String {
    format!("{v}")
}

impl Builder<'_> {
    fn err(&self, path: impl Into<String>, msg: impl Into<String>) -> SceneError {
        SceneError::new(self.file, path, msg)
    }

    fn check(&self, ok: bool, path: &str, msg: impl FnOnce() -> String) -> Result<()> {
        if ok {
            Ok(())
        } else {
            Err(self.err(path, msg()))
        }
    }

    fn finite(&self, v: f32, path: &str) -> Result<f32> {
        self.check(v.is_finite(), path, || {
            format!("must be a finite number, got {v}")
        })?;
        Ok(v)
    }

    fn positive(&self, v: f32, path: &str) -> Result<f32> {
        self.check(v.is_finite() && v > 0.0, path, || {
            format!("must be > 0, got {}", fmt_num(v))
        })?;
        Ok(v)
    }

    fn non_negative(&self, v: f32, path: &str) -> Result<f32> {
        self.check(v.is_finite() && v >= 0.0, path, || {
            format!("must be >= 0, got {}", fmt_num(v))
        })?;
        Ok(v)
    }

    fn vec3(&self, v: [f32; 3], path: &str) -> Result<Vec3> {
        self.check(v.iter().all(|x| x.is_finite()), path, || {
            format!("must be finite, got {v:?}")
        })?;
        Ok(Vec3::from_array(v))
    }

    // -----------------------------------------------------------------------------------------
    // Spectra

    fn spectrum(&self, d: &SpectrumDesc, role: Role, path: &str) -> Result<Spectrum> {
        let bounded = role == Role::Reflectance;
        match d {
            SpectrumDesc::Ref(id) => {
                let Some(inner) = self.desc.spectra.get(id) else {
                    return Err(self.err(
                        path,
                        unknown_id("spectrum", id, "spectra", self.desc.spectra.keys()),
                    ));
                };
                if matches!(inner, SpectrumDesc::Ref(_)) {
                    return Err(self.err(
                        format!("spectra.{id}"),
                        "a named spectrum cannot be a reference",
                    ));
                }
                self.spectrum(inner, role, &format!("spectra.{id}"))
                    .map_err(|e| SceneError {
                        msg: format!("{} (used by {path})", e.msg),
                        ..e
                    })
            }
            SpectrumDesc::Value(v) => {
                self.non_negative(*v, path)?;
                if bounded {
                    self.check(*v <= 1.0, path, || {
                        format!("a reflectance must be in [0, 1], got {v}")
                    })?;
                }
                Ok(match role {
                    Role::Illuminant => Spectrum::D65 { scale: *v },
                    _ => Spectrum::Constant(*v),
                })
            }
            SpectrumDesc::Uniform(v) => {
                self.non_negative(*v, &format!("{path}.value"))?;
                if bounded {
                    self.check(*v <= 1.0, &format!("{path}.value"), || {
                        format!("a reflectance must be in [0, 1], got {v}")
                    })?;
                }
                Ok(Spectrum::Constant(*v))
            }
            SpectrumDesc::Rgb(rgb) => {
                let p = format!("{path}.value");
                for (i, c) in rgb.iter().enumerate() {
                    self.non_negative(*c, &format!("{p}[{i}]"))?;
                }
                match role {
                    Role::Reflectance => {
                        self.check(rgb.iter().all(|c| *c <= 1.0), &p, || {
                            format!("an RGB reflectance must be in [0, 1], got {rgb:?}")
                        })?;
                        Ok(Spectrum::from_rgb_reflectance(*rgb))
                    }
                    Role::Illuminant => Ok(Spectrum::from_rgb_illuminant(*rgb)),
                    Role::Unbounded => Err(self.err(
                        path,
                        "RGB is not accepted for an index of refraction; give a number, a tabulated \
                         spectrum or a `material` preset",
                    )),
                }
            }
            SpectrumDesc::Tabulated(t) => {
                let p = format!("{path}.value");
                self.check(t.len() >= 2, &p, || {
                    format!(
                        "needs at least 2 [wavelength, value] pairs, got {}",
                        t.len()
                    )
                })?;
                for (i, [l, v]) in t.iter().enumerate() {
                    self.positive(*l, &format!("{p}[{i}][0]"))?;
                    self.non_negative(*v, &format!("{p}[{i}][1]"))?;
                    if bounded {
                        self.check(*v <= 1.0, &format!("{p}[{i}][1]"), || {
                            format!("a reflectance must be in [0, 1], got {v}")
                        })?;
                    }
                    if i > 0 {
                        let prev = t[i - 1][0];
                        self.check(*l > prev, &format!("{p}[{i}][0]"), || {
                            format!("wavelengths must strictly increase, got {l} after {prev}")
                        })?;
                    }
                }
                Ok(Spectrum::Piecewise(PiecewiseLinear::new(
                    t.iter().map(|x| x[0]).collect(),
                    t.iter().map(|x| x[1]).collect(),
                )))
            }
            SpectrumDesc::Blackbody { temperature, scale } => {
                self.check(role == Role::Illuminant, path, || {
                    "a blackbody is only valid as emission".into()
                })?;
                self.positive(*temperature, &format!("{path}.temperature"))?;
                self.non_negative(*scale, &format!("{path}.scale"))?;
                Ok(Spectrum::Blackbody {
                    temperature: *temperature,
                    scale: *scale,
                })
            }
            SpectrumDesc::D65 { scale } => {
                self.non_negative(*scale, &format!("{path}.scale"))?;
                self.check(
                    role != Role::Reflectance || *scale <= 1.0,
                    &format!("{path}.scale"),
                    || format!("a reflectance must be in [0, 1], got D65 × {scale}"),
                )?;
                Ok(Spectrum::D65 { scale: *scale })
            }
        }
    }

    // -----------------------------------------------------------------------------------------
    // Transforms

    fn transform(&self, ops: &[TransformOp], path: &str) -> Result<Transform> {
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

    // -----------------------------------------------------------------------------------------
    // BSDFs

    fn bsdf_ref(&mut self, r: &BsdfRef, path: &str) -> Result<u32> {
        match r {
            BsdfRef::Id(id) => {
                if let Some(&i) = self.named_bsdf.get(id) {
                    return Ok(i);
                }
                let Some(d) = self.desc.bsdfs.get(id) else {
                    return Err(self.err(
                        path,
                        unknown_id("bsdf", id, "bsdfs", self.desc.bsdfs.keys()),
                    ));
                };
                let b = self.bsdf(d, &format!("bsdfs.{id}"))?;
                let i = self.push_bsdf(b);
                self.named_bsdf.insert(id.clone(), i);
                Ok(i)
            }
            BsdfRef::Inline(d) => {
                let b = self.bsdf(d, path)?;
                Ok(self.push_bsdf(b))
            }
        }
    }

    fn push_bsdf(&mut self, b: Bsdf) -> u32 {
        self.bsdfs.push(b);
        (self.bsdfs.len() - 1) as u32
    }

    fn alphas(
        &self,
        alpha: Option<f32>,
        au: Option<f32>,
        av: Option<f32>,
        path: &str,
    ) -> Result<(f32, f32)> {
        match (alpha, au, av) {
            (Some(_), Some(_), _) | (Some(_), _, Some(_)) => {
                Err(self.err(path, "give either `alpha` or `alpha_u`/`alpha_v`, not both"))
            }
            (None, Some(u), Some(v)) => Ok((
                self.positive(u, &format!("{path}.alpha_u"))?,
                self.positive(v, &format!("{path}.alpha_v"))?,
            )),
            (None, Some(_), None) => Err(self.err(
                format!("{path}.alpha_v"),
                "missing: `alpha_u` needs `alpha_v`",
            )),
            (None, None, Some(_)) => Err(self.err(
                format!("{path}.alpha_u"),
                "missing: `alpha_v` needs `alpha_u`",
            )),
            (Some(a), None, None) => {
                let a = self.positive(a, &format!("{path}.alpha"))?;
                Ok((a, a))
            }
            (None, None, None) => Ok((0.1, 0.1)),
        }
    }

    /// η and k of a conductor from `material` or explicit spectra (default: perfect mirror).
    fn conductor_ior(
        &self,
        material: &Option<String>,
        eta: &Option<SpectrumDesc>,
        k: &Option<SpectrumDesc>,
        path: &str,
    ) -> Result<(Spectrum, Spectrum)> {
        match (material, eta, k) {
            (Some(_), Some(_), _) | (Some(_), _, Some(_)) => Err(self.err(
                format!("{path}.material"),
                "give either `material` or `eta`/`k`, not both",
            )),
            (Some(m), None, None) => bsdf::ior::conductor_preset(m).ok_or_else(|| {
                self.err(
                    format!("{path}.material"),
                    format!(
                        "unknown conductor `{m}`; valid: {}",
                        bsdf::ior::CONDUCTOR_PRESETS.join(", ")
                    ),
                )
            }),
            (None, None, None) => Ok(bsdf::ior::conductor_preset("none").expect("`none` preset")),
            (None, e, k) => {
                let eta = match e {
                    Some(e) => self.spectrum(e, Role::Unbounded, &format!("{path}.eta"))?,
                    None => Spectrum::Constant(0.0),
                };
                let k = match k {
                    Some(k) => self.spectrum(k, Role::Unbounded, &format!("{path}.k"))?,
                    None => Spectrum::Constant(1.0),
                };
                Ok((eta, k))
            }
        }
    }

    fn ior(&self, d: &IorDesc, path: &str) -> Result<bsdf::Ior> {
        match d {
            IorDesc::Value(v) => Ok(bsdf::Ior::Constant(self.positive(*v, path)?)),
            IorDesc::Named(n) => bsdf::ior::dielectric_preset(n)
                .map(bsdf::Ior::Constant)
                .ok_or_else(|| {
                    self.err(
                        path,
                        format!(
                            "unknown IOR preset `{n}`; valid: {}",
                            bsdf::ior::DIELECTRIC_PRESETS.join(", ")
                        ),
                    )
                }),
            IorDesc::Sellmeier(s) => match (&s.material, s.b, s.c) {
                (Some(m), None, None) => bsdf::ior::sellmeier_preset(m).ok_or_else(|| {
                    self.err(
                        format!("{path}.material"),
                        format!(
                            "unknown Sellmeier glass `{m}`; valid: {}",
                            bsdf::ior::SELLMEIER_PRESETS.join(", ")
                        ),
                    )
                }),
                (None, Some(b), Some(c)) => {
                    for i in 0..3 {
                        self.non_negative(b[i], &format!("{path}.B[{i}]"))?;
                        self.non_negative(c[i], &format!("{path}.C[{i}]"))?;
                    }
                    let ior = bsdf::Ior::Sellmeier { b, c };
                    // The IOR must be real and ≥ 1 over the whole spectral range.
                    for l in (360..=830).step_by(10) {
                        let n = ior.eval(l as f32);
                        self.check(n.is_finite() && n >= 1.0, path, || {
                            format!("the Sellmeier IOR is {n} at {l} nm; it must be real and >= 1 over 360-830 nm")
                        })?;
                    }
                    Ok(ior)
                }
                _ => Err(self.err(
                    path,
                    "a sellmeier IOR needs either `material` or both `B` and `C`",
                )),
            },
        }
    }

    fn bsdf(&self, d: &BsdfDesc, path: &str) -> Result<Bsdf> {
        let spec =
            |s: &SpectrumDesc, role, name: &str| self.spectrum(s, role, &format!("{path}.{name}"));
        Ok(match d {
            BsdfDesc::Diffuse(b) => Bsdf::Diffuse(Diffuse {
                reflectance: spec(&b.reflectance, Role::Reflectance, "reflectance")?,
            }),
            BsdfDesc::Conductor(b) => {
                let (eta, k) = self.conductor_ior(&b.material, &b.eta, &b.k, path)?;
                Bsdf::Conductor(bsdf::Conductor {
                    eta,
                    k,
                    specular_reflectance: spec(
                        &b.specular_reflectance,
                        Role::Reflectance,
                        "specular_reflectance",
                    )?,
                })
            }
            BsdfDesc::Roughconductor(b) => {
                let (alpha_u, alpha_v) = self.alphas(b.alpha, b.alpha_u, b.alpha_v, path)?;
                let (eta, k) = self.conductor_ior(&b.material, &b.eta, &b.k, path)?;
                Bsdf::RoughConductor(bsdf::RoughConductor {
                    distribution: distribution(b.distribution),
                    alpha_u,
                    alpha_v,
                    sample_visible: b.sample_visible,
                    eta,
                    k,
                    specular_reflectance: spec(
                        &b.specular_reflectance,
                        Role::Reflectance,
                        "specular_reflectance",
                    )?,
                })
            }
            BsdfDesc::Dielectric(b) => Bsdf::Dielectric(bsdf::Dielectric {
                int_ior: self.ior(&b.int_ior, &format!("{path}.int_ior"))?,
                ext_ior: self.ior(&b.ext_ior, &format!("{path}.ext_ior"))?,
                specular_reflectance: spec(
                    &b.specular_reflectance,
                    Role::Reflectance,
                    "specular_reflectance",
                )?,
                specular_transmittance: spec(
                    &b.specular_transmittance,
                    Role::Reflectance,
                    "specular_transmittance",
                )?,
            }),
            BsdfDesc::Roughdielectric(b) => {
                let (alpha_u, alpha_v) = self.alphas(b.alpha, b.alpha_u, b.alpha_v, path)?;
                let int_ior = self.ior(&b.int_ior, &format!("{path}.int_ior"))?;
                let ext_ior = self.ior(&b.ext_ior, &format!("{path}.ext_ior"))?;
                self.check(int_ior != ext_ior, &format!("{path}.int_ior"), || {
                    "must differ from `ext_ior` (Mitsuba's roughdielectric requires it)".into()
                })?;
                Bsdf::RoughDielectric(bsdf::RoughDielectric {
                    distribution: distribution(b.distribution),
                    alpha_u,
                    alpha_v,
                    sample_visible: b.sample_visible,
                    int_ior,
                    ext_ior,
                    specular_reflectance: spec(
                        &b.specular_reflectance,
                        Role::Reflectance,
                        "specular_reflectance",
                    )?,
                    specular_transmittance: spec(
                        &b.specular_transmittance,
                        Role::Reflectance,
                        "specular_transmittance",
                    )?,
                })
            }
        })
    }

    // -----------------------------------------------------------------------------------------
    // Shapes

    fn shape(&self, d: &ShapeDesc, path: &str) -> Result<Shape> {
        let c = d.common();
        let to_world = self.transform(c.to_world, &format!("{path}.to_world"))?;
        let flip = c.flip_normals;
        let kind = match d {
            ShapeDesc::Sphere(s) => {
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
            ShapeDesc::Rectangle(_) => {
                let mut m = Mesh::rectangle(&to_world);
                m.flip_normals = flip;
                ShapeKind::Mesh(m)
            }
            ShapeDesc::Cube(_) => {
                let mut m = Mesh::cube(&to_world);
                m.flip_normals = flip;
                ShapeKind::Mesh(m)
            }
            ShapeDesc::Disk(_) => {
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
            ShapeDesc::Obj(f) | ShapeDesc::Ply(f) => {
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
                let loaded = if matches!(d, ShapeDesc::Obj(_)) {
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

    // -----------------------------------------------------------------------------------------

    fn build(&mut self) -> Result<Scene> {
        let desc = self.desc;
        let mut shapes = Vec::with_capacity(desc.shapes.len());
        let mut shape_bsdf = Vec::with_capacity(desc.shapes.len());
        let mut shape_light = Vec::with_capacity(desc.shapes.len());
        let mut lights = Vec::new();
        let mut black: Option<u32> = None;
        let mut grey: Option<u32> = None;

        for (i, sd) in desc.shapes.iter().enumerate() {
            let path = format!("shapes[{i}]");
            let shape = self.shape(sd, &path)?;
            let c = sd.common();
            let emitter = match c.emitter {
                Some(e) => Some(self.spectrum(
                    &e.radiance,
                    Role::Illuminant,
                    &format!("{path}.emitter.radiance"),
                )?),
                None => None,
            };
            let bsdf = match c.bsdf {
                Some(r) => self.bsdf_ref(r, &format!("{path}.bsdf"))?,
                // Mitsuba: black for emitters, diffuse 0.5 otherwise.
                None if emitter.is_some() => *black.get_or_insert_with(|| {
                    self.bsdfs.push(Bsdf::Diffuse(Diffuse {
                        reflectance: Spectrum::Constant(0.0),
                    }));
                    (self.bsdfs.len() - 1) as u32
                }),
                None => *grey.get_or_insert_with(|| {
                    self.bsdfs.push(Bsdf::Diffuse(Diffuse {
                        reflectance: Spectrum::Constant(0.5),
                    }));
                    (self.bsdfs.len() - 1) as u32
                }),
            };
            shape_bsdf.push(bsdf);
            shape_light.push(emitter.map(|radiance| {
                lights.push(Light::Area(AreaLight {
                    shape: i as u32,
                    radiance,
                }));
                lights.len() - 1
            }));
            shapes.push(shape);
        }

        let mut env_lights = Vec::new();
        for (i, ed) in desc.emitters.iter().enumerate() {
            let path = format!("emitters[{i}]");
            let light = match ed {
                EmitterDesc::Point(p) => Light::Point(PointLight {
                    position: self.vec3(p.position, &format!("{path}.position"))?,
                    intensity: self.spectrum(
                        &p.intensity,
                        Role::Illuminant,
                        &format!("{path}.intensity"),
                    )?,
                }),
                EmitterDesc::Directional(dl) => {
                    let d = self.vec3(dl.direction, &format!("{path}.direction"))?;
                    self.check(d.length() > 0.0, &format!("{path}.direction"), || {
                        "must not be zero".into()
                    })?;
                    Light::Directional(DirectionalLight {
                        direction: d.normalize(),
                        irradiance: self.spectrum(
                            &dl.irradiance,
                            Role::Illuminant,
                            &format!("{path}.irradiance"),
                        )?,
                    })
                }
                EmitterDesc::Constant(cd) => {
                    // Mitsuba allows one environment emitter per scene.
                    if !env_lights.is_empty() {
                        return Err(
                            self.err(path, "only one `constant` environment emitter is allowed")
                        );
                    }
                    env_lights.push(lights.len());
                    Light::Constant(ConstantLight {
                        radiance: self.spectrum(
                            &cd.radiance,
                            Role::Illuminant,
                            &format!("{path}.radiance"),
                        )?,
                    })
                }
            };
            lights.push(light);
        }

        // Named spectra and BSDFs that nothing references are still checked, so a typo in one
        // is reported rather than ignored. A spectrum's valid range depends on the role of the
        // field that uses it; as emission, every well-formed spectrum is accepted, so that is
        // the structural check for unreferenced ones (referenced ones were checked in role).
        for (id, s) in &desc.spectra {
            if matches!(s, SpectrumDesc::Ref(_)) {
                return Err(self.err(
                    format!("spectra.{id}"),
                    "a named spectrum cannot be a reference",
                ));
            }
            self.spectrum(s, Role::Illuminant, &format!("spectra.{id}"))?;
        }
        for (id, b) in &desc.bsdfs {
            if !self.named_bsdf.contains_key(id) {
                self.bsdf(b, &format!("bsdfs.{id}"))?;
            }
        }

        let camera = self.camera()?;
        let aggregate = Aggregate::new(shapes);
        let (_, radius) = aggregate.bounds().bounding_sphere();
        let powers: Vec<f32> = lights
            .iter()
            .map(|l| l.power(&aggregate, radius.max(1e-3)))
            .collect();
        let light_sampler = LightSampler::new(&powers);

        Ok(Scene {
            aggregate,
            bsdfs: std::mem::take(&mut self.bsdfs),
            shape_bsdf,
            shape_light,
            lights,
            light_sampler,
            env_lights,
            camera,
        })
    }

    fn camera(&self) -> Result<Camera> {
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
        let to_world = self.transform(&p.to_world, "sensor.to_world")?;
        let m = to_world.m;
        for (i, axis) in [m.x_axis, m.y_axis, m.z_axis].iter().enumerate() {
            let len = axis.truncate().length();
            self.check((len - 1.0).abs() < 1e-3, "sensor.to_world", || {
                format!("must not contain scale (axis {i} has length {len})")
            })?;
        }
        let fov_deg = match (p.fov, &p.focal_length) {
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
        let axis = match (p.fov, p.fov_axis) {
            (None, _) => camera::FovAxis::Diagonal,
            (_, FovAxis::X) => camera::FovAxis::X,
            (_, FovAxis::Y) => camera::FovAxis::Y,
            (_, FovAxis::Diagonal) => camera::FovAxis::Diagonal,
            (_, FovAxis::Smaller) => camera::FovAxis::Smaller,
            (_, FovAxis::Larger) => camera::FovAxis::Larger,
        };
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
        Ok(Camera::new(
            to_world,
            film.width,
            film.height,
            fov_x,
            near,
            far,
            aperture,
            focus,
        ))
    }
}

/// "unknown bsdf id `x`; defined in `bsdfs`: a, b" (or "none").
fn unknown_id<'a>(
    kind: &str,
    id: &str,
    table: &str,
    known: impl Iterator<Item = &'a String>,
) -> String {
    let known: Vec<&str> = known.map(|s| s.as_str()).collect();
    let list = if known.is_empty() {
        "none".to_string()
    } else {
        known.join(", ")
    };
    format!("unknown {kind} id `{id}`; defined in `{table}`: {list}")
}

fn distribution(d: DistributionDesc) -> bsdf::MicrofacetDistribution {
    match d {
        DistributionDesc::Beckmann => bsdf::MicrofacetDistribution::Beckmann,
        DistributionDesc::Ggx => bsdf::MicrofacetDistribution::Ggx,
    }
}
