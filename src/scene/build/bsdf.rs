//! BSDFs: references into `bsdfs`, roughness, conductor and dielectric IORs.

use super::{Builder, Result, Role, unknown_id};
use crate::bsdf::{self, Bsdf, Diffuse};
use crate::scene::desc::*;
use crate::spectrum::Spectrum;

impl Builder<'_> {
    pub(super) fn bsdf_ref(&mut self, r: &BsdfRef, path: &str) -> Result<u32> {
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

    pub(super) fn push_bsdf(&mut self, b: Bsdf) -> u32 {
        self.bsdfs.push(b);
        (self.bsdfs.len() - 1) as u32
    }

    pub(super) fn alphas(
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
    pub(super) fn conductor_ior(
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

    pub(super) fn ior(&self, d: &IorDesc, path: &str) -> Result<bsdf::Ior> {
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

    pub(super) fn bsdf(&self, d: &BsdfDesc, path: &str) -> Result<Bsdf> {
        // Reflectance-like parameters, where Mitsuba accepts a texture too.
        let tex = |t: &TextureDesc, name: &str| {
            self.texture(t, Role::Reflectance, &format!("{path}.{name}"))
        };
        Ok(match d {
            BsdfDesc::Diffuse(b) => Bsdf::Diffuse(Diffuse {
                reflectance: tex(&b.reflectance, "reflectance")?,
            }),
            BsdfDesc::Conductor(b) => {
                let (eta, k) = self.conductor_ior(&b.material, &b.eta, &b.k, path)?;
                Bsdf::Conductor(bsdf::Conductor {
                    eta,
                    k,
                    specular_reflectance: tex(&b.specular_reflectance, "specular_reflectance")?,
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
                    specular_reflectance: tex(&b.specular_reflectance, "specular_reflectance")?,
                })
            }
            BsdfDesc::Dielectric(b) => Bsdf::Dielectric(bsdf::Dielectric {
                int_ior: self.ior(&b.int_ior, &format!("{path}.int_ior"))?,
                ext_ior: self.ior(&b.ext_ior, &format!("{path}.ext_ior"))?,
                specular_reflectance: tex(&b.specular_reflectance, "specular_reflectance")?,
                specular_transmittance: tex(&b.specular_transmittance, "specular_transmittance")?,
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
                    specular_reflectance: tex(&b.specular_reflectance, "specular_reflectance")?,
                    specular_transmittance: tex(
                        &b.specular_transmittance,
                        "specular_transmittance",
                    )?,
                })
            }
        })
    }
}

fn distribution(d: DistributionDesc) -> bsdf::MicrofacetDistribution {
    match d {
        DistributionDesc::Beckmann => bsdf::MicrofacetDistribution::Beckmann,
        DistributionDesc::Ggx => bsdf::MicrofacetDistribution::Ggx,
    }
}
