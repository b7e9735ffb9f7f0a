//! Unidirectional path tracing with next-event estimation and MIS (Mitsuba 3's `path`).
//!
//! The Neumann series `L = Le + T Le + T² Le + …` is estimated one path at a time: at each vertex
//! a light is sampled (NEE) and the BSDF is sampled to continue; both estimates of emission are
//! combined with the power heuristic. The series is truncated by `max_depth` (number of path
//! segments, Mitsuba's meaning: 1 = directly visible emitters only, −1 = unlimited) and, without
//! bias, by Russian roulette from `rr_depth` with survival probability
//! `q = min(max_λ(β) · η², 0.95)` (docs/conventions.md §7.2).
//!
//! Sample dimensions are drawn in the order [`crate::sampling`] documents: per vertex the light
//! choice and light point from one 2D draw (NEE, when used), the BSDF lobe and direction, then
//! Russian roulette.
//! They are drawn only when they apply, so a vertex consumes 3, 4, 6 or 7 dimensions; each group
//! starts at its fixed dimension of [`crate::sampling::dims`] (`Sampler::start_dimension`), so a
//! sampler that stratifies per bounce (`zsobol`) sees each purpose at the same dimension in every
//! path, and the independent sampler, which ignores the positions, draws as it always did.
//!
//! `strategy` selects the estimators for stability studies: `mis` (default), `bsdf` (no NEE;
//! emission found by BSDF sampling counts fully; delta lights are then invisible), `nee` (emission
//! found by BSDF sampling after a smooth bounce counts zero).

use super::{Stats, Strategy, mis_power};
use crate::bsdf::Bxdf;
use crate::geometry::{Frame, Ray, Vec2, Vec3};
use crate::light::Emitter;
use crate::sampling::{Sampler, dims};
use crate::scene::Scene;
use crate::spectrum::{SampledSpectrum, SampledWavelengths};

// The sampler's layout has a lane for the unsplit path and one per wavelength's sub-path.
const _: () = assert!(dims::LANES as usize == 1 + crate::spectrum::N_LAMBDA);

/// Relative shortening of shadow rays so they stop before the light's surface.
const SHADOW_EPSILON: f32 = 1e-4;

#[derive(Clone, Copy, Debug)]
pub struct PathIntegrator {
    /// Maximum number of segments (`u32::MAX` = unlimited).
    pub max_depth: u32,
    pub rr_depth: u32,
    pub hide_emitters: bool,
    pub strategy: Strategy,
}

impl Default for PathIntegrator {
    fn default() -> Self {
        Self {
            max_depth: u32::MAX,
            rr_depth: 5,
            hide_emitters: false,
            strategy: Strategy::Mis,
        }
    }
}

/// The state of a path between two vertices.
#[derive(Clone, Copy, Debug)]
struct PathState {
    ray: Ray,
    t_max: f32,
    /// Throughput: product of BSDF weights (and 1/q of Russian roulette).
    beta: SampledSpectrum,
    /// Product of the relative IORs crossed (for Russian roulette, as Mitsuba).
    eta: f32,
    /// Segments traced so far.
    depth: u32,
    /// The previous vertex, for weighting emission found by BSDF sampling.
    prev_delta: bool,
    prev_pdf: f32,
    prev_p: Vec3,
    /// Its shading normal (`Vec3::ZERO` at the camera), for the light sampler's pmf there.
    prev_n: Vec3,
    /// The light sampler's [`LightSampler::infinite_share`] there, as next-event estimation
    /// computed it; NaN where it did not (the camera, a vertex without NEE).
    ///
    /// [`LightSampler::infinite_share`]: crate::light::LightSampler::infinite_share
    prev_share: f32,
    /// The emission at the next hit was already counted (a path split at a dispersive vertex
    /// re-traces the ray that reached it).
    skip_emission: bool,
    /// The lane of the sampler's dimension layout: 0 for the path from the camera, k + 1 for
    /// wavelength lane k's sub-path after a dispersive split ([`dims::LANES`]).
    lane: u32,
}

impl PathIntegrator {
    /// Radiance along `ray` (valid for `t_max`) at the wavelengths `wl`, which the caller then
    /// passes to the film with the result.
    ///
    /// At the first dispersive interface the path is split into single-wavelength paths, one per
    /// active lane of a parity picked at random (each continues with its own IOR, counted twice),
    /// rather than keeping only the hero wavelength: lane k's estimate `L_k / pdf_k` stays
    /// unbiased, and four stratified wavelengths of the camera sample survive, which cuts the
    /// colour noise of dispersion.
    /// Each sub-path draws from its own lane of the sampler's dimensions, so the sub-paths'
    /// numbers are independent (the sum of unbiased estimates is unbiased whatever their
    /// correlation; independent numbers are what the independent sampler gives them too).
    pub fn li(
        &self,
        scene: &Scene,
        ray: Ray,
        t_max: f32,
        wl: &mut SampledWavelengths,
        sampler: &mut impl Sampler,
        stats: &mut Stats,
    ) -> SampledSpectrum {
        if self.max_depth == 0 {
            return SampledSpectrum::ZERO;
        }
        let st = PathState {
            ray,
            t_max,
            beta: SampledSpectrum::ONE,
            eta: 1.0,
            depth: 0,
            prev_delta: true,
            prev_pdf: 1.0,
            prev_p: ray.o,
            prev_n: Vec3::ZERO,
            prev_share: f32::NAN,
            skip_emission: false,
            lane: 0,
        };
        self.trace(scene, st, wl, sampler, stats)
    }

    fn trace(
        &self,
        scene: &Scene,
        mut st: PathState,
        wl: &mut SampledWavelengths,
        sampler: &mut impl Sampler,
        stats: &mut Stats,
    ) -> SampledSpectrum {
        let use_nee = self.strategy != Strategy::Bsdf;
        let use_mis = self.strategy == Strategy::Mis;
        let mut l = SampledSpectrum::ZERO;

        loop {
            if !st.ray.is_finite() {
                // Overflowed arithmetic upstream: the sample is lost, counted, not traced.
                stats.nonfinite_rays += 1;
                return SampledSpectrum::splat(f32::NAN);
            }
            stats.rays += 1;
            let skip_emission = std::mem::take(&mut st.skip_emission);
            let Some(its) = scene.aggregate.intersect(&st.ray, st.t_max) else {
                if !(self.hide_emitters && st.depth == 0) && !skip_emission {
                    for &env in &scene.env_lights {
                        let light = &scene.lights[env];
                        let w = self.emission_weight(scene, env, &st, || {
                            light.pdf_li(
                                &scene.aggregate,
                                st.prev_p,
                                st.ray.time,
                                Vec3::ZERO,
                                Vec3::ZERO,
                            )
                        });
                        if w > 0.0 {
                            l += st.beta * light.eval_environment(st.ray.d, wl) * w;
                        }
                    }
                }
                break;
            };
            let wo_world = -st.ray.d;
            let shape = its.shape as usize;

            // Emission from an area light that was hit.
            if let Some(light) = scene.shape_light[shape] {
                if self.hide_emitters && st.depth == 0 {
                    // Invisible to the camera: continue straight through (Mitsuba's hide_emitters).
                    st.ray.o = its.spawn_origin(st.ray.d);
                    st.t_max -= its.t;
                    continue;
                }
                if !skip_emission {
                    let le = scene.lights[light].le(its.ns, wo_world, wl);
                    if !le.is_black() {
                        let w = self.emission_weight(scene, light, &st, || {
                            scene.lights[light].pdf_li(
                                &scene.aggregate,
                                st.prev_p,
                                st.ray.time,
                                its.p,
                                its.ng,
                            )
                        });
                        l += st.beta * le * w;
                    }
                }
            }

            if st.depth.saturating_add(1) >= self.max_depth {
                break;
            }

            let bsdf = &scene.bsdfs[scene.shape_bsdf[shape] as usize];
            if bsdf.is_dispersive() && !wl.secondary_terminated() {
                // Split: lane k continues alone as the hero of its own path (see `li`). Half of
                // the lanes do, those of one parity, picked by one number (the NEE slot's first
                // dimension, which this vertex leaves unused), each counted twice: every lane is
                // traced with probability 1/2, so the sum stays unbiased, and the four sub-paths
                // cost what they did when a path carried four wavelengths (tracing all eight
                // halved prism_dispersion's relMSE for twice the time: no gain per second).
                let mut sub = st;
                sub.skip_emission = true;
                sampler.start_dimension(dims::vertex(st.depth, st.lane, dims::Slot::Nee));
                let parity = ((sampler.next_1d() * 2.0) as usize).min(1);
                for k in (parity..crate::spectrum::N_LAMBDA).step_by(2) {
                    if wl.pdf[k] == 0.0 {
                        continue;
                    }
                    let mut wl_k = SampledWavelengths {
                        lambda: SampledSpectrum::splat(wl.lambda[k]),
                        pdf: SampledSpectrum::lane0(wl.pdf[k]),
                    };
                    sub.beta = SampledSpectrum::splat(st.beta[k]);
                    debug_assert_eq!(st.lane, 0, "a path splits once: its lanes are terminated");
                    sub.lane = k as u32 + 1;
                    l[k] += 2.0 * self.trace(scene, sub, &mut wl_k, sampler, stats)[0];
                }
                break;
            }
            let frame = Frame::from_normal_tangent(its.ns, its.dpdu);
            let wi = frame.to_local(wo_world);

            // Next-event estimation.
            let depth = st.depth;
            let mut share = f32::NAN;
            if use_nee && bsdf.has_smooth() {
                // One 2D draw picks the light (its first coordinate, when there is a choice) and
                // the point on it (that coordinate remapped within the chosen light's interval,
                // and the second): Mitsuba's sample reuse, which keeps each light's points
                // stratified. The slot's first dimension is unused, so that the draws of a
                // one-light scene are where they were. A number no estimator reads (the point on
                // a delta light) is skipped, not drawn: the draws after it are unchanged.
                sampler.start_dimension(dims::vertex(depth, st.lane, dims::Slot::Nee));
                sampler.skip_1d();
                share = scene.light_sampler.infinite_share(its.p, its.ns);
                let (chosen, u) = if scene.light_sampler.samples_choice() {
                    let u = sampler.next_2d();
                    let chosen = scene
                        .light_sampler
                        .sample_with_share(its.p, its.ns, share, u.x);
                    let u = chosen.map_or(Vec2::ZERO, |(_, _, x)| Vec2::new(x, u.y));
                    (chosen.map(|(li, pmf, _)| (li, pmf)), u)
                } else {
                    let chosen = scene
                        .light_sampler
                        .sample_with_share(its.p, its.ns, share, 0.0)
                        .map(|(li, pmf, _)| (li, pmf));
                    let u = match chosen {
                        Some((li, _)) if !scene.lights[li].is_delta() => sampler.next_2d(),
                        _ => {
                            sampler.skip_2d();
                            Vec2::ZERO
                        }
                    };
                    (chosen, u)
                };
                if let Some((li, pmf)) = chosen
                    && let Some(ls) =
                        scene.lights[li].sample_li(&scene.aggregate, its.p, st.ray.time, wl, u)
                    && !self_occluded(scene.aggregate.shape(its.shape), &its, &ls)
                {
                    let wo = frame.to_local(ls.wi);
                    let (f, bsdf_pdf) = bsdf.eval_pdf(wl, its.uv, wi, wo);
                    if !f.is_black() && !ls.li.is_black() {
                        // Aimed from the offset origin at the light's point (Mitsuba's
                        // `spawn_ray_to`), not along `wi` from the hit: parallel to `wi` but
                        // offset, a ray that grazes a sphere light ends inside it and is counted
                        // occluded, by a fraction of the samples that grows with the offset.
                        let o = its.spawn_origin(ls.wi);
                        let (d, dist) = if ls.dist.is_finite() {
                            let to = ls.p - o;
                            let len = to.length();
                            let d = if len > 0.0 { to / len } else { ls.wi };
                            (d, len * (1.0 - SHADOW_EPSILON))
                        } else {
                            (ls.wi, f32::INFINITY)
                        };
                        stats.shadow_rays += 1;
                        let shadow = Ray {
                            o,
                            d,
                            time: st.ray.time,
                        };
                        if !scene.aggregate.occluded(&shadow, dist) {
                            let pdf_light = ls.pdf * pmf;
                            let w = if ls.delta || !use_mis {
                                1.0
                            } else {
                                mis_power(pdf_light, bsdf_pdf)
                            };
                            l += st.beta * f * ls.li * (w / pdf_light);
                        }
                    }
                }
            }

            // Continue the path by sampling the BSDF.
            sampler.start_dimension(dims::vertex(depth, st.lane, dims::Slot::Bsdf));
            let flags = bsdf.flags();
            let u1 = if flags.samples_lobe {
                sampler.next_1d()
            } else {
                sampler.skip_1d();
                0.5
            };
            let u2 = if flags.samples_direction {
                sampler.next_2d()
            } else {
                sampler.skip_2d();
                Vec2::splat(0.5)
            };
            let Some(bs) = bsdf.sample(wl, its.uv, wi, u1, u2) else {
                break;
            };
            st.beta *= bs.weight;
            st.eta *= bs.eta;
            if st.beta.is_black() || !st.beta.is_finite() {
                break;
            }
            st.prev_delta = bs.delta;
            st.prev_pdf = bs.pdf;
            st.prev_p = its.p;
            st.prev_n = its.ns;
            st.prev_share = share;
            let d = frame.to_world(bs.wo).normalize();
            st.ray = Ray {
                o: its.spawn_origin(d),
                d,
                time: st.ray.time,
            };
            st.t_max = f32::INFINITY;
            st.depth += 1;

            if st.depth >= self.rr_depth {
                let q = (st.beta.active(wl.pdf).max_component() * st.eta * st.eta).min(0.95);
                sampler.start_dimension(dims::vertex(depth, st.lane, dims::Slot::Roulette));
                if sampler.next_1d() >= q {
                    break;
                }
                st.beta /= q;
            }
        }
        l
    }

    /// Weight of emission from light `light` found by BSDF sampling from the previous vertex
    /// (whose position and normal the light sampler's pmf depends on, as NEE's choice there).
    #[inline]
    fn emission_weight(
        &self,
        scene: &Scene,
        light: usize,
        st: &PathState,
        pdf_li: impl FnOnce() -> f32,
    ) -> f32 {
        if st.prev_delta {
            return 1.0;
        }
        match self.strategy {
            Strategy::Bsdf => 1.0,
            Strategy::Nee => 0.0,
            Strategy::Mis => {
                let ls = &scene.light_sampler;
                let share = if st.prev_share.is_nan() {
                    ls.infinite_share(st.prev_p, st.prev_n)
                } else {
                    st.prev_share
                };
                let pmf = ls.pmf_with_share(st.prev_p, st.prev_n, share, light);
                if pmf == 0.0 {
                    return 1.0;
                }
                mis_power(st.prev_pdf, pmf * pdf_li())
            }
        }
    }
}

/// Whether the next-event sample `ls` seen from the hit `its` on `shape` is occluded by that
/// shape itself, known without tracing: its direction enters the solid the shape bounds
/// ([`crate::shape::Shape::enters_interior`]) and the light's point lies outside the shape's
/// bounds (an environment or directional light at infinity always does), so the shadow ray
/// must cross the shape's surface on its way. Exact, so the image is bit for bit the traced
/// one's; it only saves the BSDF evaluation and the shadow ray (on torus_knot 15 % of the
/// shadow rays: from the glass knot towards the light through its own inside; paths/s
/// 1.01–1.12 in five interleaved A/B runs, validation/bench/optimisations.md).
#[inline]
fn self_occluded(
    shape: &crate::shape::Shape,
    its: &crate::shape::SurfaceInteraction,
    ls: &crate::light::LightSample,
) -> bool {
    shape.enters_interior(its.ng, ls.wi) && {
        let b = shape.bounds();
        !ls.dist.is_finite() || !(ls.p.cmpge(b.min).all() && ls.p.cmple(b.max).all())
    }
}
