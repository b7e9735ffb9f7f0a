//! The canonical description: what a render reads from a scene file, written out in full.
//!
//! `neumann scene --canonical SCENE` prints it, and the Mitsuba converter maps it instead of
//! re-reading the scene file, so defaults, presets and validation live only here. It is itself a
//! valid scene description that renders bit-identically to the original, with:
//!
//! * every field present with its value (defaults filled in), the shape's default BSDF too
//!   (diffuse 0.5, black for an emitter);
//! * `to_world` as one row-major `{"matrix": [[..], [..], [..], [..]]}`: the chain's product;
//! * the sensor's field of view as `fov` with its `fov_axis` (a `focal_length` resolved);
//!   a thin lens' `focus_distance` filled in;
//! * roughness as `alpha_u` and `alpha_v`;
//! * a texture with every field (`color0`, `color1`, `to_uv` as one matrix);
//! * presets resolved: named IORs to numbers, Sellmeier glasses to `B` and `C`, conductor
//!   `material`s to tabulated η and k (and the perfect mirror to η = 0, k = 1);
//! * references into `spectra` replaced by the spectrum (its meaning depends on the role of the
//!   field using it, so it is written at each use; `spectra` is left empty); BSDFs stay shared
//!   by id in `bsdfs`, as in the scene file;
//! * mesh `filename`s as absolute paths;
//! * the `animation` block as parsed (its defaults filled in; checked with the settings).
//!
//! Numbers are the `f32` values the renderer uses.

use super::{Builder, Result, build};
use crate::bsdf::{self, Bsdf, Ior};
use crate::geometry::Transform;
use crate::light::Light;
use crate::scene::Scene;
use crate::scene::desc::*;
use crate::spectrum::Spectrum;
use crate::texture::Texture;
use std::collections::BTreeMap;
use std::path::Path;

/// The canonical form of a parsed description (see the module doc). It validates exactly what
/// [`build`] does, by building the scene; the render settings' own fields (`integrator`,
/// `sensor.sampler`, `sensor.film.rfilter`) are copied with their defaults and checked by
/// `render::RenderSettings::from_desc` (`render::canonical_file` does both, as a render does).
pub fn canonical(desc: &SceneDesc, file: &Path, base_dir: &Path) -> Result<SceneDesc> {
    let scene = build(desc, file, base_dir)?;
    Builder::new(desc, file, base_dir).canonical(&scene)
}

/// The static scene at `time`: [`canonical`] with every keyed `to_world` replaced by its
/// interpolation at `time` (what the Mitsuba reference tool builds for each instant, and checks
/// its own interpolation against), and the shutter closed at `time`.
pub fn canonical_at(
    desc: &SceneDesc,
    file: &Path,
    base_dir: &Path,
    time: f32,
) -> Result<SceneDesc> {
    let scene = build(desc, file, base_dir)?;
    let mut b = Builder::new(desc, file, base_dir);
    b.at_time = Some(time);
    let mut c = b.canonical(&scene)?;
    let p = c.sensor.params_mut();
    p.shutter_open = time;
    p.shutter_close = time;
    Ok(c)
}

impl Builder<'_> {
    fn canonical(&self, scene: &Scene) -> Result<SceneDesc> {
        let desc = self.desc;
        let mut bsdfs = BTreeMap::new();
        for (id, d) in &desc.bsdfs {
            bsdfs.insert(id.clone(), self.canonical_bsdf(d, &format!("bsdfs.{id}"))?);
        }
        let mut shapes = Vec::with_capacity(desc.shapes.len());
        for (i, d) in desc.shapes.iter().enumerate() {
            shapes.push(self.canonical_shape(d, scene, i, &format!("shapes[{i}]"))?);
        }
        let emitters = desc
            .emitters
            .iter()
            .enumerate()
            .map(|(i, e)| match e {
                // A static placement is applied (Mitsuba takes `position` or `to_world`, not
                // both); keys stay keys, around the object-space position or direction.
                EmitterDesc::Point(p) => Ok(EmitterDesc::Point(match scene_light(scene, i) {
                    Light::Point(l) if l.motion.is_none() || self.at_time.is_some() => PointDesc {
                        position: l.position_at(self.at_time.unwrap_or(0.0)).to_array(),
                        intensity: self.resolved(&p.intensity),
                        to_world: ToWorldDesc::default(),
                    },
                    _ => PointDesc {
                        position: p.position,
                        intensity: self.resolved(&p.intensity),
                        to_world: self
                            .canonical_to_world(&p.to_world, &format!("emitters[{i}].to_world"))?,
                    },
                })),
                EmitterDesc::Directional(d) => {
                    Ok(EmitterDesc::Directional(match scene_light(scene, i) {
                        Light::Directional(l) if l.motion.is_none() || self.at_time.is_some() => {
                            DirectionalDesc {
                                direction: l.direction_at(self.at_time.unwrap_or(0.0)).to_array(),
                                irradiance: self.resolved(&d.irradiance),
                                to_world: ToWorldDesc::default(),
                            }
                        }
                        _ => DirectionalDesc {
                            direction: d.direction,
                            irradiance: self.resolved(&d.irradiance),
                            to_world: self.canonical_to_world(
                                &d.to_world,
                                &format!("emitters[{i}].to_world"),
                            )?,
                        },
                    }))
                }
                EmitterDesc::Constant(c) => Ok(EmitterDesc::Constant(ConstantDesc {
                    radiance: self.resolved(&c.radiance),
                })),
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(SceneDesc {
            integrator: desc.integrator.clone(),
            sensor: self.canonical_sensor(scene)?,
            spectra: Default::default(),
            bsdfs,
            shapes,
            emitters,
            // Checked by `render::RenderSettings::from_desc`; parsing filled in its defaults.
            animation: desc.animation.clone(),
        })
    }

    fn canonical_sensor(&self, scene: &Scene) -> Result<SensorDesc> {
        let p = self.desc.sensor.params();
        let cam = &scene.camera;
        let (fov, fov_axis) = self.fov()?;
        let thin = matches!(self.desc.sensor, SensorDesc::Thinlens(_));
        let params = PerspectiveDesc {
            fov: Some(fov),
            fov_axis,
            focal_length: None,
            to_world: self.canonical_to_world(&p.to_world, "sensor.to_world")?,
            near_clip: cam.near_clip,
            far_clip: cam.far_clip,
            aperture_radius: thin.then_some(cam.aperture_radius),
            focus_distance: thin.then_some(cam.focus_distance),
            shutter_open: cam.shutter_open,
            shutter_close: cam.shutter_close,
            film: p.film.clone(),
            sampler: p.sampler.clone(),
        };
        Ok(if thin {
            SensorDesc::Thinlens(params)
        } else {
            SensorDesc::Perspective(params)
        })
    }

    fn canonical_shape(
        &self,
        d: &ShapeDesc,
        scene: &Scene,
        i: usize,
        path: &str,
    ) -> Result<ShapeDesc> {
        let c = &d.common;
        let to_world = self.canonical_to_world(&c.to_world, &format!("{path}.to_world"))?;
        let bsdf = match &c.bsdf {
            Some(BsdfRef::Id(id)) => BsdfRef::Id(id.clone()),
            Some(BsdfRef::Inline(b)) => {
                BsdfRef::Inline(Box::new(self.canonical_bsdf(b, &format!("{path}.bsdf"))?))
            }
            // The default the builder chose (diffuse 0.5, or black for an emitter).
            None => match &scene.bsdfs[scene.shape_bsdf[i] as usize] {
                Bsdf::Diffuse(bsdf::Diffuse {
                    reflectance: Texture::Spectrum(Spectrum::Constant(v)),
                }) => BsdfRef::Inline(Box::new(BsdfDesc::Diffuse(DiffuseDesc {
                    reflectance: SpectrumDesc::Value(*v).into(),
                }))),
                other => {
                    unreachable!("a shape's default BSDF is a constant diffuse, not {other:?}")
                }
            },
        };
        let common = ShapeCommonDesc {
            to_world,
            flip_normals: c.flip_normals,
            bsdf: Some(bsdf),
            emitter: c.emitter.as_ref().map(|e| AreaEmitterDesc {
                kind: e.kind,
                radiance: self.resolved(&e.radiance),
            }),
        };
        let mesh = |f: &MeshFileDesc| -> Result<MeshFileDesc> {
            let file = self.base_dir.join(&f.filename);
            let abs = std::fs::canonicalize(&file).map_err(|e| {
                self.err(
                    format!("{path}.filename"),
                    format!("cannot resolve {}: {e}", file.display()),
                )
            })?;
            Ok(MeshFileDesc {
                filename: abs.to_string_lossy().into_owned(),
                face_normals: f.face_normals,
                flip_tex_coords: f.flip_tex_coords,
            })
        };
        let kind = match &d.kind {
            ShapeKindDesc::Sphere(s) => ShapeKindDesc::Sphere(s.clone()),
            ShapeKindDesc::Rectangle(s) => ShapeKindDesc::Rectangle(s.clone()),
            ShapeKindDesc::Cube(s) => ShapeKindDesc::Cube(s.clone()),
            ShapeKindDesc::Disk(s) => ShapeKindDesc::Disk(s.clone()),
            ShapeKindDesc::Obj(f) => ShapeKindDesc::Obj(mesh(f)?),
            ShapeKindDesc::Ply(f) => ShapeKindDesc::Ply(mesh(f)?),
        };
        Ok(ShapeDesc { common, kind })
    }

    fn canonical_bsdf(&self, d: &BsdfDesc, path: &str) -> Result<BsdfDesc> {
        Ok(match d {
            BsdfDesc::Diffuse(b) => BsdfDesc::Diffuse(DiffuseDesc {
                reflectance: self
                    .canonical_texture(&b.reflectance, &format!("{path}.reflectance"))?,
            }),
            BsdfDesc::Conductor(b) => {
                let (eta, k) = self.canonical_eta_k(&b.material, &b.eta, &b.k, path)?;
                BsdfDesc::Conductor(ConductorDesc {
                    material: None,
                    eta: Some(eta),
                    k: Some(k),
                    specular_reflectance: self.canonical_texture(
                        &b.specular_reflectance,
                        &format!("{path}.specular_reflectance"),
                    )?,
                })
            }
            BsdfDesc::Roughconductor(b) => {
                let (alpha_u, alpha_v) = self.alphas(b.alpha, b.alpha_u, b.alpha_v, path)?;
                let (eta, k) = self.canonical_eta_k(&b.material, &b.eta, &b.k, path)?;
                BsdfDesc::Roughconductor(RoughConductorDesc {
                    distribution: b.distribution,
                    alpha: None,
                    alpha_u: Some(alpha_u),
                    alpha_v: Some(alpha_v),
                    sample_visible: b.sample_visible,
                    material: None,
                    eta: Some(eta),
                    k: Some(k),
                    specular_reflectance: self.canonical_texture(
                        &b.specular_reflectance,
                        &format!("{path}.specular_reflectance"),
                    )?,
                })
            }
            BsdfDesc::Dielectric(b) => BsdfDesc::Dielectric(DielectricDesc {
                int_ior: self.canonical_ior(&b.int_ior, &format!("{path}.int_ior"))?,
                ext_ior: self.canonical_ior(&b.ext_ior, &format!("{path}.ext_ior"))?,
                specular_reflectance: self.canonical_texture(
                    &b.specular_reflectance,
                    &format!("{path}.specular_reflectance"),
                )?,
                specular_transmittance: self.canonical_texture(
                    &b.specular_transmittance,
                    &format!("{path}.specular_transmittance"),
                )?,
            }),
            BsdfDesc::Roughdielectric(b) => {
                let (alpha_u, alpha_v) = self.alphas(b.alpha, b.alpha_u, b.alpha_v, path)?;
                BsdfDesc::Roughdielectric(RoughDielectricDesc {
                    distribution: b.distribution,
                    alpha: None,
                    alpha_u: Some(alpha_u),
                    alpha_v: Some(alpha_v),
                    sample_visible: b.sample_visible,
                    int_ior: self.canonical_ior(&b.int_ior, &format!("{path}.int_ior"))?,
                    ext_ior: self.canonical_ior(&b.ext_ior, &format!("{path}.ext_ior"))?,
                    specular_reflectance: self.canonical_texture(
                        &b.specular_reflectance,
                        &format!("{path}.specular_reflectance"),
                    )?,
                    specular_transmittance: self.canonical_texture(
                        &b.specular_transmittance,
                        &format!("{path}.specular_transmittance"),
                    )?,
                })
            }
        })
    }

    /// η and k as the builder reads them: a given spectrum as written (references resolved),
    /// a preset (or the default mirror) as its table or constant.
    fn canonical_eta_k(
        &self,
        material: &Option<String>,
        eta: &Option<SpectrumDesc>,
        k: &Option<SpectrumDesc>,
        path: &str,
    ) -> Result<(SpectrumDesc, SpectrumDesc)> {
        let (eta_s, k_s) = self.conductor_ior(material, eta, k, path)?;
        let pick = |given: &Option<SpectrumDesc>, s: &Spectrum| match given {
            Some(d) => self.resolved(d),
            None => unbounded_desc(s),
        };
        Ok((pick(eta, &eta_s), pick(k, &k_s)))
    }

    fn canonical_ior(&self, d: &IorDesc, path: &str) -> Result<IorDesc> {
        Ok(match self.ior(d, path)? {
            Ior::Constant(n) => IorDesc::Value(n),
            Ior::Sellmeier { b, c } => IorDesc::Sellmeier(SellmeierDesc {
                kind: SellmeierTag::Sellmeier,
                b: Some(b),
                c: Some(c),
                material: None,
            }),
        })
    }

    /// A reflectance-like parameter: a spectrum resolved, a texture with its defaults filled in
    /// and its `to_uv` chain as one matrix.
    fn canonical_texture(&self, d: &TextureDesc, path: &str) -> Result<TextureDesc> {
        Ok(match d {
            TextureDesc::Spectrum(s) => TextureDesc::Spectrum(self.resolved(s)),
            TextureDesc::Checkerboard(c) => TextureDesc::Checkerboard(CheckerboardDesc {
                color0: self.resolved(&c.color0),
                color1: self.resolved(&c.color1),
                to_uv: matrix(&self.to_uv(c, path)?),
            }),
        })
    }

    /// A spectrum with a reference into `spectra` replaced by what it names.
    fn resolved(&self, d: &SpectrumDesc) -> SpectrumDesc {
        match d {
            SpectrumDesc::Ref(id) => self.desc.spectra[id].clone(),
            other => other.clone(),
        }
    }
}

/// The light built from `emitters[i]` (after the area lights of shapes).
fn scene_light(scene: &Scene, i: usize) -> &Light {
    let areas = scene.shape_light.iter().filter(|l| l.is_some()).count();
    &scene.lights[areas + i]
}

impl Builder<'_> {
    /// A `to_world` as one row-major matrix, or keys of one matrix each; at [`Builder::at_time`]
    /// (when set) the keys interpolated to one static matrix.
    fn canonical_to_world(&self, d: &ToWorldDesc, path: &str) -> Result<ToWorldDesc> {
        Ok(match (d, self.at_time) {
            (ToWorldDesc::Static(ops), _) => {
                ToWorldDesc::Static(matrix(&self.transform(ops, path)?))
            }
            (ToWorldDesc::Keys(_), Some(t)) => {
                ToWorldDesc::Static(matrix(&self.motion(d, path, |_, _| Ok(()))?.at(t)))
            }
            (ToWorldDesc::Keys(k), None) => {
                let mut keys = Vec::with_capacity(k.keys.len());
                for (j, key) in k.keys.iter().enumerate() {
                    let p = format!("{path}.keys[{j}].to_world");
                    keys.push(TransformKeyDesc {
                        time: key.time,
                        to_world: matrix(&self.transform(&key.to_world, &p)?),
                    });
                }
                ToWorldDesc::Keys(KeysDesc { keys })
            }
        })
    }
}

/// `to_world` as one row-major matrix.
fn matrix(t: &Transform) -> Vec<TransformOp> {
    vec![TransformOp::Matrix(MatrixDesc::Rows(
        t.m.transpose().to_cols_array_2d(),
    ))]
}

/// A conductor preset's η or k (a constant or a table) as a description.
fn unbounded_desc(s: &Spectrum) -> SpectrumDesc {
    match s {
        Spectrum::Constant(v) => SpectrumDesc::Value(*v),
        Spectrum::Piecewise(p) => SpectrumDesc::Tabulated(
            p.lambda()
                .iter()
                .zip(p.values())
                .map(|(l, v)| [*l, *v])
                .collect(),
        ),
        other => unreachable!("a conductor preset is constant or tabulated, not {other:?}"),
    }
}
