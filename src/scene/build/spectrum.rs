//! Spectrum-valued parameters, read in the role of the field that holds them.

use super::{Builder, MAX_EMISSION, Result, Role, unknown_id};
use crate::scene::SceneError;
use crate::scene::desc::SpectrumDesc;
use crate::spectrum::{PiecewiseLinear, Spectrum};

impl Builder<'_> {
    /// The spectrum of `d` read in `role`; emission must also stay finite and at most
    /// [`MAX_EMISSION`] at every wavelength ([`Builder::emission_range`]).
    pub(super) fn spectrum(&self, d: &SpectrumDesc, role: Role, path: &str) -> Result<Spectrum> {
        let s = self.spectrum_in_role(d, role, path)?;
        if role == Role::Illuminant {
            let p = match d {
                SpectrumDesc::Value(_) | SpectrumDesc::Ref(_) | SpectrumDesc::Blackbody { .. } => {
                    path.to_string()
                }
                SpectrumDesc::D65 { .. } => format!("{path}.scale"),
                _ => format!("{path}.value"),
            };
            self.emission_range(&s, &p)?;
        }
        Ok(s)
    }

    /// Emission that overflows f32 at some wavelength, or comes so close that the estimator's
    /// weights would, loses its samples without a word: refuse it. The value is checked at every
    /// nm of 360–830 and at a table's own nodes (where a piecewise-linear spectrum peaks).
    fn emission_range(&self, s: &Spectrum, path: &str) -> Result<()> {
        let mut at: Vec<f32> = (360..=830).map(|l| l as f32).collect();
        if let Spectrum::Piecewise(t) = s {
            at.extend(t.lambda().iter().filter(|l| (360.0..=830.0).contains(*l)));
        }
        for &l in &at {
            let v = s.eval_one(l);
            self.check(v.is_finite(), path, || {
                format!(
                    "the emitted spectrum is {v} at {l} nm: it overflows 32-bit floats (must be finite)"
                )
            })?;
        }
        let (peak, l) = at
            .iter()
            .map(|&l| (s.eval_one(l), l))
            .fold((0.0f32, 0.0f32), |a, b| if b.0 > a.0 { b } else { a });
        self.check(peak <= MAX_EMISSION, path, || {
            format!(
                "the emitted spectrum peaks at {peak:e} at {l} nm, above the {MAX_EMISSION:e} neumann accepts: the estimator's weights would overflow 32-bit floats and its samples be lost"
            )
        })?;
        Ok(())
    }

    fn spectrum_in_role(&self, d: &SpectrumDesc, role: Role, path: &str) -> Result<Spectrum> {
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
}
