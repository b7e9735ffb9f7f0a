//! Choosing one light for next-event estimation.
//!
//! Four rules (`integrator.light_sampler`, scenes/README.md):
//! * `bvh`: pbrt-v4's `BVHLightSampler` (Conty Estevez & Kulla 2018, "Importance
//!   sampling of many lights with adaptive tree splitting"). Infinite lights (constant,
//!   directional) share a fixed probability `n_inf / (n_inf + 1)` (the 1 standing for all the
//!   bounded lights together); bounded lights (area lights, point lights) are leaves of a BVH of
//!   [`LightBounds`], descended at the shading point `p` with normal `n` by choosing each child
//!   in proportion to its [`LightBounds::importance`]. The probability of a light is the product
//!   of the choices on its path from the root, which [`LightSampler::pmf`] recomputes the same
//!   way (so `sample` and `pmf` agree exactly, as MIS needs).
//! * `bvh_adaptive` (default): the same tree, but the infinite lights' share is set at each shading point:
//!   their total [`super::Emitter::infinite_importance`] (π times the largest irradiance they
//!   give a surface, the scale of an importance) over itself plus the root's importance at `p`,
//!   `n`; among themselves they are chosen in proportion to theirs. A small light close by then
//!   takes most picks from the sky, and a bright point light keeps its share on the seed scenes.
//! * `power`: in proportion to each light's power estimate, wherever the shading point is.
//! * `uniform`: every light alike (Mitsuba's rule).
//!
//! A scene with one light never traverses anything: the light has probability 1.

use crate::geometry::{Aabb, Vec3};
use std::f32::consts::PI;

/// Which rule picks the light (see the module documentation).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LightSamplerKind {
    Bvh,
    /// The light BVH with the infinite lights' share set at each shading point, in proportion
    /// to their [`super::Emitter::infinite_importance`] against the tree root's importance.
    #[default]
    BvhAdaptive,
    Power,
    Uniform,
}

/// What a bounded light looks like from afar: where it is, how much it emits and towards which
/// directions (pbrt-v4's `LightBounds`). Emission leaves the points of `bounds` along directions
/// within `θe` of some direction within `θo` of `w`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightBounds {
    pub bounds: Aabb,
    /// Axis of the cone of emitting normals (unit).
    pub w: Vec3,
    /// Power estimate (the light's [`super::Emitter::power`]).
    pub phi: f32,
    /// Cosine of the half-angle of the cone of normals (−1: any direction).
    pub cos_theta_o: f32,
    /// Cosine of the angle around a normal that light leaves in (0: a hemisphere).
    pub cos_theta_e: f32,
    pub two_sided: bool,
}

/// Extra half-angle (radians) given to each cone union, against rounding.
const CONE_SLACK: f32 = 1e-4;

#[inline]
fn safe_sqrt(x: f32) -> f32 {
    x.max(0.0).sqrt()
}

/// cos(max(0, a − b)) from the sines and cosines of angles a, b in [0, π].
#[inline]
fn cos_sub_clamped(sin_a: f32, cos_a: f32, sin_b: f32, cos_b: f32) -> f32 {
    if cos_a > cos_b {
        1.0
    } else {
        cos_a * cos_b + sin_a * sin_b
    }
}

/// sin(max(0, a − b)).
#[inline]
fn sin_sub_clamped(sin_a: f32, cos_a: f32, sin_b: f32, cos_b: f32) -> f32 {
    if cos_a > cos_b {
        0.0
    } else {
        sin_a * cos_b - cos_a * sin_b
    }
}

impl LightBounds {
    /// A point light's bounds (or a moving one's swept box): isotropic emission.
    pub fn isotropic(bounds: Aabb, phi: f32) -> Self {
        Self {
            bounds,
            w: Vec3::Z,
            phi,
            cos_theta_o: -1.0,
            cos_theta_e: 0.0,
            two_sided: false,
        }
    }

    /// The bounds of both (pbrt-v4's `Union`): boxes and cones joined, powers added.
    pub fn union(&self, o: &LightBounds) -> LightBounds {
        if self.phi == 0.0 {
            return *o;
        }
        if o.phi == 0.0 {
            return *self;
        }
        let (w, cos_theta_o) = cone_union((self.w, self.cos_theta_o), (o.w, o.cos_theta_o));
        LightBounds {
            bounds: self.bounds.union(o.bounds),
            w,
            phi: self.phi + o.phi,
            cos_theta_o,
            cos_theta_e: self.cos_theta_e.min(o.cos_theta_e),
            two_sided: self.two_sided || o.two_sided,
        }
    }

    /// An upper-bound-like estimate of the light's contribution at `p` on a surface with normal
    /// `n` (`Vec3::ZERO`: no surface), pbrt-v4's `LightBounds::Importance`: φ · cos θ' / d² with
    /// θ' the smallest angle between an emitting direction and the directions from the box to
    /// `p`, times the largest |cos| at `n` of the directions to the box. Zero only where the
    /// bounds prove that nothing inside them can light `p`. Finite.
    pub fn importance(&self, p: Vec3, n: Vec3) -> f32 {
        Importance::new(self).eval(p, n)
    }
}

/// [`LightBounds::importance`] with what depends on the bounds alone computed once (the tree's
/// nodes store this): the same arithmetic, so the same bits, with three square roots fewer.
#[derive(Clone, Copy, Debug)]
struct Importance {
    /// The box's centre, which is also its bounding sphere's.
    center: Vec3,
    /// Squared radius of the bounding sphere.
    radius2: f32,
    /// The floor of the squared distance: the square of half the box's diagonal. (pbrt-v4 floors
    /// d² at half the diagonal itself, a length, which makes the picks depend on the scene's
    /// scale: at 1e-4 the floor of a 2e-4-wide area light is 1e4 times its squared distances,
    /// and a point light beside it took nearly every pick.)
    half_diagonal2: f32,
    w: Vec3,
    phi: f32,
    cos_theta_o: f32,
    sin_theta_o: f32,
    cos_theta_e: f32,
    two_sided: bool,
    /// A point that emits in every direction (radius 0, θo = π): [`Importance::eval_point`].
    point: bool,
}

impl Importance {
    fn new(lb: &LightBounds) -> Self {
        let (center, r) = if lb.bounds.is_empty() {
            (lb.bounds.center(), 0.0)
        } else {
            lb.bounds.bounding_sphere()
        };
        Self {
            center,
            radius2: r * r,
            half_diagonal2: 0.25 * lb.bounds.extent().length_squared(),
            w: lb.w,
            phi: lb.phi,
            cos_theta_o: lb.cos_theta_o,
            sin_theta_o: safe_sqrt(1.0 - lb.cos_theta_o * lb.cos_theta_o),
            cos_theta_e: lb.cos_theta_e,
            two_sided: lb.two_sided,
            point: r == 0.0 && lb.cos_theta_o == -1.0 && lb.cos_theta_e < 1.0,
        }
    }

    #[inline]
    fn eval(&self, p: Vec3, n: Vec3) -> f32 {
        if self.point {
            self.eval_point(p, n)
        } else {
            self.eval_general(p, n)
        }
    }

    /// [`Importance::eval_general`] of an isotropic point, bit for bit, without its angle
    /// arithmetic: with a zero radius the cone to the light is a line (cos θb = 1, sin θb = 0,
    /// or cos θb = 0 at the point itself, where n is not used), and with θo = π every cone
    /// difference clamps to 0, so θ' = 0 and the importance is φ / d² times |cos θi|, the
    /// products by exact 1s and 0s of the general form dropped (seed_case1/2's point light:
    /// four square roots and two divisions fewer per evaluation).
    #[inline]
    fn eval_point(&self, p: Vec3, n: Vec3) -> f32 {
        let (d, d2) = self.offset(p);
        let mut importance = self.phi / d2;
        if n != Vec3::ZERO {
            let wi = d.normalize_or_zero();
            if wi != Vec3::ZERO {
                importance *= wi.dot(n).abs().min(1.0);
            }
        }
        if importance.is_nan() {
            return 0.0;
        }
        importance.clamp(0.0, f32::MAX)
    }

    /// `p` relative to the centre, and its squared length floored at `half_diagonal2`.
    #[inline(always)]
    fn offset(&self, p: Vec3) -> (Vec3, f32) {
        let d = p - self.center;
        let d2 = d
            .length_squared()
            .max(self.half_diagonal2)
            .max(f32::MIN_POSITIVE);
        (d, d2)
    }

    #[inline]
    fn eval_general(&self, p: Vec3, n: Vec3) -> f32 {
        let (d, d2) = self.offset(p);
        let wi = d.normalize_or_zero();
        let mut cos_w = if wi == Vec3::ZERO {
            1.0
        } else {
            self.w.dot(wi)
        };
        if self.two_sided {
            cos_w = cos_w.abs();
        }
        let cos_w = cos_w.clamp(-1.0, 1.0);
        let sin_w = safe_sqrt(1.0 - cos_w * cos_w);

        // The cone of directions from p to the box's bounding sphere.
        let dist2 = d.length_squared();
        let cos_b = if dist2 < self.radius2 {
            -1.0
        } else {
            safe_sqrt(1.0 - self.radius2 / dist2)
        };
        let sin_b = safe_sqrt(1.0 - cos_b * cos_b);

        let (sin_o, cos_o) = (self.sin_theta_o, self.cos_theta_o);
        let cos_x = cos_sub_clamped(sin_w, cos_w, sin_o, cos_o);
        let sin_x = sin_sub_clamped(sin_w, cos_w, sin_o, cos_o);
        let cos_p = cos_sub_clamped(sin_x, cos_x, sin_b, cos_b);
        if cos_p <= self.cos_theta_e {
            return 0.0;
        }
        let mut importance = self.phi * cos_p / d2;
        if n != Vec3::ZERO && wi != Vec3::ZERO {
            let cos_i = wi.dot(n).abs().min(1.0);
            let sin_i = safe_sqrt(1.0 - cos_i * cos_i);
            importance *= cos_sub_clamped(sin_i, cos_i, sin_b, cos_b);
        }
        if importance.is_nan() {
            return 0.0;
        }
        importance.clamp(0.0, f32::MAX)
    }
}

/// The smallest cone (axis, cos half-angle) pbrt-v4's `DirectionCone::Union` gives holding two.
fn cone_union(a: (Vec3, f32), b: (Vec3, f32)) -> (Vec3, f32) {
    const SPHERE: (Vec3, f32) = (Vec3::Z, -1.0);
    let theta_a = a.1.clamp(-1.0, 1.0).acos();
    let theta_b = b.1.clamp(-1.0, 1.0).acos();
    let theta_d = a.0.dot(b.0).clamp(-1.0, 1.0).acos();
    if (theta_d + theta_b).min(PI) <= theta_a {
        return a;
    }
    if (theta_d + theta_a).min(PI) <= theta_b {
        return b;
    }
    let theta_o = 0.5 * (theta_a + theta_d + theta_b) + CONE_SLACK;
    if theta_o >= PI {
        return SPHERE;
    }
    let axis = a.0.cross(b.0);
    if axis.length_squared() == 0.0 {
        return SPHERE;
    }
    // Rotate a's axis towards b's by θo − θa (Rodrigues; `axis` ⟂ a.0).
    let k = axis.normalize();
    let t = theta_o - CONE_SLACK - theta_a;
    let w = (a.0 * t.cos() + k.cross(a.0) * t.sin()).normalize();
    (w, theta_o.cos())
}

/// A light chooser: see the module documentation.
#[derive(Clone, Debug, Default)]
pub struct LightSampler {
    inner: Inner,
}

#[derive(Clone, Debug, Default)]
enum Inner {
    #[default]
    Empty,
    /// One light: probability 1, nothing computed.
    Single,
    /// A fixed distribution (`power`, `uniform`).
    Table(Table),
    Bvh(Box<Bvh>),
}

impl LightSampler {
    /// A sampler of `kind` over lights with power estimates `powers` and, for bounded lights,
    /// `bounds` (`None`: infinite).
    pub fn new(kind: LightSamplerKind, powers: &[f32], bounds: &[Option<LightBounds>]) -> Self {
        Self::with_infinite(kind, powers, bounds, &vec![0.0; powers.len()])
    }

    /// As [`LightSampler::new`], with the infinite lights' importances (for `BvhAdaptive`).
    pub fn with_infinite(
        kind: LightSamplerKind,
        powers: &[f32],
        bounds: &[Option<LightBounds>],
        infinite: &[f32],
    ) -> Self {
        assert_eq!(powers.len(), bounds.len());
        assert_eq!(powers.len(), infinite.len());
        let inner = match (powers.len(), kind) {
            (0, _) => Inner::Empty,
            (1, _) => Inner::Single,
            (_, LightSamplerKind::Power) => Inner::Table(Table::new(powers)),
            (n, LightSamplerKind::Uniform) => Inner::Table(Table::new(&vec![1.0; n])),
            (_, LightSamplerKind::Bvh) => Inner::Bvh(Box::new(Bvh::new(bounds, None))),
            (_, LightSamplerKind::BvhAdaptive) => {
                Inner::Bvh(Box::new(Bvh::new(bounds, Some(infinite))))
            }
        };
        Self { inner }
    }

    pub fn is_empty(&self) -> bool {
        matches!(self.inner, Inner::Empty)
    }

    /// [`LightSampler::sample`] reads its number `u`: there is a choice (two lights or more).
    #[inline]
    pub fn samples_choice(&self) -> bool {
        matches!(self.inner, Inner::Table(_) | Inner::Bvh(_))
    }

    /// Pick a light for the shading point `p` with normal `n` (`Vec3::ZERO` if none):
    /// (index, probability). Lights with zero probability there are never returned.
    #[inline]
    pub fn sample(&self, p: Vec3, n: Vec3, u: f32) -> Option<(usize, f32)> {
        self.sample_with_share(p, n, self.infinite_share(p, n), u)
            .map(|(light, pmf, _)| (light, pmf))
    }

    /// The probability that [`LightSampler::sample`] at `p`, `n` returns `light`.
    #[inline]
    pub fn pmf(&self, p: Vec3, n: Vec3, light: usize) -> f32 {
        self.pmf_with_share(p, n, self.infinite_share(p, n), light)
    }

    /// The part of [`LightSampler::sample`]'s choice at `p`, `n` that [`LightSampler::pmf`]
    /// there needs again: the infinite lights' share (an importance evaluation at `p` under
    /// `bvh_adaptive`; a constant, or unused, under the other rules). A path computes it once
    /// per vertex, for next-event estimation, and keeps it for the MIS weight of the emission
    /// its BSDF sample finds (`sample_with_share`, `pmf_with_share`: the same values bit for
    /// bit as `sample` and `pmf`).
    #[inline]
    pub fn infinite_share(&self, p: Vec3, n: Vec3) -> f32 {
        match &self.inner {
            Inner::Bvh(b) => b.p_infinite_at(p, n),
            _ => 0.0,
        }
    }

    /// [`LightSampler::sample`] with `share` from [`LightSampler::infinite_share`] at `p`, `n`,
    /// and `u` remapped: (light, probability, `u'`). The numbers `u` that choose a light form
    /// one interval (a run of the table's CDF, or the nested intervals down the tree), and `u'`
    /// is `u`'s place in it, so `u'` is uniform on [0, 1) and independent of the choice: it can
    /// be the light's own first sample coordinate (Mitsuba's sample reuse in
    /// `sample_emitter_direction`), which keeps a stratified `u` stratified among the samples
    /// of each light instead of handing each light an unstratified subset of another draw.
    /// `u'` has log2(1/probability) bits fewer than `u` (18 of f32's 24 left at probability
    /// 1/64).
    #[inline]
    pub fn sample_with_share(
        &self,
        p: Vec3,
        n: Vec3,
        share: f32,
        u: f32,
    ) -> Option<(usize, f32, f32)> {
        match &self.inner {
            Inner::Empty => None,
            Inner::Single => Some((0, 1.0, u)),
            Inner::Table(t) => t.sample(u),
            Inner::Bvh(b) => b.sample(p, n, share, u),
        }
    }

    /// [`LightSampler::pmf`] with `share` from [`LightSampler::infinite_share`] at `p`, `n`.
    #[inline]
    pub fn pmf_with_share(&self, p: Vec3, n: Vec3, share: f32, light: usize) -> f32 {
        match &self.inner {
            Inner::Empty => 0.0,
            Inner::Single => 1.0,
            Inner::Table(t) => t.pmf[light],
            Inner::Bvh(b) => b.pmf(p, n, share, light),
        }
    }
}

/// A discrete distribution over the scene's lights.
#[derive(Clone, Debug, Default)]
struct Table {
    pmf: Vec<f32>,
    cdf: Vec<f32>,
}

impl Table {
    /// Probabilities proportional to `weights`; uniform when they are all zero or not finite.
    fn new(weights: &[f32]) -> Self {
        let n = weights.len();
        let ok = weights.iter().all(|w| w.is_finite() && *w >= 0.0);
        let total: f64 = if ok {
            weights.iter().map(|&w| w as f64).sum()
        } else {
            0.0
        };
        let pmf: Vec<f32> = if total > 0.0 {
            weights.iter().map(|&w| (w as f64 / total) as f32).collect()
        } else {
            vec![1.0 / n as f32; n]
        };
        let mut cdf = Vec::with_capacity(n);
        let mut acc = 0.0f64;
        for &p in &pmf {
            acc += p as f64;
            cdf.push(acc as f32);
        }
        *cdf.last_mut().unwrap() = 1.0;
        Self { pmf, cdf }
    }

    /// (light, probability, `u` remapped to [0, 1) within the light's CDF interval).
    #[inline]
    fn sample(&self, u: f32) -> Option<(usize, f32, f32)> {
        let mut i = self
            .cdf
            .partition_point(|&c| c <= u)
            .min(self.pmf.len() - 1);
        while self.pmf[i] == 0.0 && i > 0 {
            i -= 1;
        }
        let pmf = self.pmf[i];
        let lo = if i == 0 { 0.0 } else { self.cdf[i - 1] };
        // Stepping back over lights of probability 0 (or rounding at the CDF's ends) can put
        // u a rounding error outside [lo, lo + pmf).
        (pmf > 0.0).then(|| (i, pmf, ((u - lo) / pmf).clamp(0.0, ONE_MINUS_EPSILON)))
    }
}

/// The largest f32 below 1.
const ONE_MINUS_EPSILON: f32 = 1.0 - f32::EPSILON / 2.0;

/// Depth from which the build splits by count (so a bit trail fits in 64 bits).
const MAX_SAH_DEPTH: u32 = 48;

#[derive(Clone, Debug)]
struct Node {
    lb: Importance,
    /// Leaf: the light; interior: the second child (the first is the next node).
    index: u32,
    leaf: bool,
}

/// pbrt-v4's `BVHLightSampler`: infinite lights apart, bounded ones in a tree.
#[derive(Clone, Debug)]
struct Bvh {
    infinite: Vec<u32>,
    nodes: Vec<Node>,
    /// Per light: its path from the root (bit k: which child at depth k), or `NONE` for
    /// infinite lights and lights of zero power.
    trail: Vec<u64>,
    /// Probability of choosing an infinite light (rather than the tree), when fixed.
    p_infinite: f32,
    /// Adaptive share: the infinite lights' total importance (the share at `p` is this over
    /// itself plus the root's importance there) and each one's probability among them.
    adaptive: Option<(f32, Vec<f32>)>,
}

const NONE: u64 = u64::MAX;

impl Bvh {
    fn new(bounds: &[Option<LightBounds>], infinite_importance: Option<&[f32]>) -> Self {
        let mut infinite = Vec::new();
        let mut bounded = Vec::new();
        for (i, b) in bounds.iter().enumerate() {
            match b {
                None => infinite.push(i as u32),
                Some(lb) if lb.phi > 0.0 && lb.phi.is_finite() => bounded.push((i as u32, *lb)),
                Some(_) => {}
            }
        }
        let mut bvh = Bvh {
            infinite,
            nodes: Vec::new(),
            trail: vec![NONE; bounds.len()],
            p_infinite: 0.0,
            adaptive: None,
        };
        if !bounded.is_empty() {
            bvh.build(&mut bounded, 0, 0);
        }
        let n_inf = bvh.infinite.len() as f32;
        let n_tree = if bvh.nodes.is_empty() { 0.0 } else { 1.0 };
        bvh.p_infinite = if n_inf > 0.0 {
            n_inf / (n_inf + n_tree)
        } else {
            0.0
        };
        if let Some(imp) = infinite_importance {
            let w: Vec<f32> = bvh
                .infinite
                .iter()
                .map(|&i| imp[i as usize].max(0.0))
                .collect();
            let total: f32 = w.iter().sum();
            if n_inf > 0.0 && n_tree > 0.0 && total > 0.0 && total.is_finite() {
                bvh.adaptive = Some((total, w.iter().map(|x| x / total).collect()));
            }
        }
        bvh
    }

    /// The infinite lights' share at `p`, `n`.
    #[inline]
    fn p_infinite_at(&self, p: Vec3, n: Vec3) -> f32 {
        match &self.adaptive {
            None => self.p_infinite,
            Some((total, _)) => {
                let root = self.nodes[0].lb.eval(p, n) as f64;
                (*total as f64 / (*total as f64 + root)) as f32
            }
        }
    }

    /// Probability of infinite light number `k` among the infinite lights.
    #[inline]
    fn p_among_infinite(&self, k: usize) -> f32 {
        match &self.adaptive {
            None => 1.0 / self.infinite.len() as f32,
            Some((_, w)) => w[k],
        }
    }

    /// Append the subtree over `lights` (depth `depth`, path `trail`); returns its bounds.
    fn build(&mut self, lights: &mut [(u32, LightBounds)], depth: u32, trail: u64) -> LightBounds {
        if lights.len() == 1 {
            let (light, lb) = lights[0];
            self.trail[light as usize] = trail;
            self.nodes.push(Node {
                lb: Importance::new(&lb),
                index: light,
                leaf: true,
            });
            return lb;
        }
        let mid = if depth < MAX_SAH_DEPTH {
            sah_split(lights)
        } else {
            None
        }
        .unwrap_or(lights.len() / 2);
        let me = self.nodes.len();
        self.nodes.push(Node {
            lb: Importance::new(&lights[0].1),
            index: 0,
            leaf: false,
        });
        let (a, b) = lights.split_at_mut(mid);
        let la = self.build(a, depth + 1, trail);
        self.nodes[me].index = self.nodes.len() as u32;
        let lb = self.build(b, depth + 1, trail | (1u64 << depth));
        let u = la.union(&lb);
        self.nodes[me].lb = Importance::new(&u);
        u
    }

    /// Probability of the first child of interior node `i` at `p`, `n`; `None` if neither
    /// child can contribute.
    #[inline]
    fn p_first(&self, i: usize, p: Vec3, n: Vec3) -> Option<f32> {
        let c0 = self.nodes[i + 1].lb.eval(p, n) as f64;
        let c1 = self.nodes[self.nodes[i].index as usize].lb.eval(p, n) as f64;
        let total = c0 + c1;
        (total > 0.0).then(|| (c0 / total) as f32)
    }

    /// `p_inf`: [`Bvh::p_infinite_at`] at `p`, `n`.
    /// (light, probability, `u` remapped: see [`LightSampler::sample_with_share`]).
    fn sample(&self, p: Vec3, n: Vec3, p_inf: f32, u: f32) -> Option<(usize, f32, f32)> {
        let n_inf = self.infinite.len();
        if u < p_inf {
            // v: u's place among the infinite lights, then within the chosen one's interval.
            let (k, v) = match &self.adaptive {
                None => {
                    let x = u / p_inf * n_inf as f32;
                    let k = (x as usize).min(n_inf - 1);
                    (k, x - k as f32)
                }
                Some((_, w)) => {
                    let mut v = u / p_inf;
                    let mut k = 0;
                    while k + 1 < n_inf && (v >= w[k] || w[k] == 0.0) {
                        v -= w[k];
                        k += 1;
                    }
                    (k, v / w[k])
                }
            };
            let pk = self.p_among_infinite(k);
            return (pk > 0.0).then(|| {
                let v = v.clamp(0.0, ONE_MINUS_EPSILON);
                (self.infinite[k] as usize, p_inf * pk, v)
            });
        }
        if self.nodes.is_empty() {
            return None;
        }
        let mut u = ((u - p_inf) / (1.0 - p_inf)).min(ONE_MINUS_EPSILON);
        let mut pmf = 1.0 - p_inf;
        let mut i = 0;
        loop {
            let node = &self.nodes[i];
            if node.leaf {
                return Some((node.index as usize, pmf, u));
            }
            let p0 = self.p_first(i, p, n)?;
            if u < p0 {
                pmf *= p0;
                u = (u / p0).min(ONE_MINUS_EPSILON);
                i += 1;
            } else {
                let p1 = 1.0 - p0;
                pmf *= p1;
                u = ((u - p0) / p1).min(ONE_MINUS_EPSILON);
                i = node.index as usize;
            }
        }
    }

    /// `p_inf`: [`Bvh::p_infinite_at`] at `p`, `n`.
    fn pmf(&self, p: Vec3, n: Vec3, p_inf: f32, light: usize) -> f32 {
        let mut trail = self.trail[light];
        if trail == NONE {
            return match self.infinite.iter().position(|&i| i as usize == light) {
                Some(k) => p_inf * self.p_among_infinite(k),
                None => 0.0,
            };
        }
        let mut pmf = 1.0 - p_inf;
        let mut i = 0;
        loop {
            let node = &self.nodes[i];
            if node.leaf {
                debug_assert_eq!(node.index as usize, light);
                return pmf;
            }
            let Some(p0) = self.p_first(i, p, n) else {
                return 0.0;
            };
            if trail & 1 == 0 {
                pmf *= p0;
                i += 1;
            } else {
                pmf *= 1.0 - p0;
                i = node.index as usize;
            }
            trail >>= 1;
        }
    }
}

/// pbrt-v4's cost of a node's bounds for the split search: φ · M_Ω · (box area) · Kr.
fn split_cost(b: &LightBounds, dim: usize, extent: Vec3) -> f32 {
    let theta_o = b.cos_theta_o.clamp(-1.0, 1.0).acos();
    let theta_e = b.cos_theta_e.clamp(-1.0, 1.0).acos();
    let theta_w = (theta_o + theta_e).min(PI);
    let sin_o = safe_sqrt(1.0 - b.cos_theta_o * b.cos_theta_o);
    let m_omega = 2.0 * PI * (1.0 - b.cos_theta_o)
        + PI / 2.0
            * (2.0 * theta_w * sin_o - (theta_o - 2.0 * theta_w).cos() - 2.0 * theta_o * sin_o
                + b.cos_theta_o);
    let kr = extent.max_element() / extent[dim].max(f32::MIN_POSITIVE);
    b.phi * m_omega * kr * b.bounds.surface_area()
}

/// Reorder `lights` for the cheapest of 12 bucket splits per axis of their centroids and return
/// the split index; `None` when the centroids coincide.
fn sah_split(lights: &mut [(u32, LightBounds)]) -> Option<usize> {
    const BUCKETS: usize = 12;
    let bounds = lights
        .iter()
        .fold(Aabb::EMPTY, |b, (_, lb)| b.union(lb.bounds));
    let centroids = lights
        .iter()
        .fold(Aabb::EMPTY, |b, (_, lb)| b.grow(lb.bounds.center()));
    let extent = bounds.extent();
    let cext = centroids.extent();
    let bucket = |c: f32, dim: usize| -> usize {
        let t = (c - centroids.min[dim]) / cext[dim];
        ((t * BUCKETS as f32) as usize).min(BUCKETS - 1)
    };
    let mut best: Option<(f32, usize, usize)> = None;
    for dim in 0..3 {
        if cext[dim] <= 0.0 {
            continue;
        }
        let mut buckets: [Option<LightBounds>; BUCKETS] = [None; BUCKETS];
        for (_, lb) in lights.iter() {
            let k = bucket(lb.bounds.center()[dim], dim);
            buckets[k] = Some(buckets[k].map_or(*lb, |b| b.union(lb)));
        }
        let join = |s: &[Option<LightBounds>]| {
            s.iter()
                .flatten()
                .fold(None, |acc: Option<LightBounds>, b| {
                    Some(acc.map_or(*b, |a| a.union(b)))
                })
        };
        for split in 1..BUCKETS {
            let (Some(a), Some(b)) = (join(&buckets[..split]), join(&buckets[split..])) else {
                continue;
            };
            let cost = split_cost(&a, dim, extent) + split_cost(&b, dim, extent);
            if cost.is_finite() && best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, dim, split));
            }
        }
    }
    let (_, dim, split) = best?;
    lights.sort_by_key(|(_, lb)| bucket(lb.bounds.center()[dim], dim) >= split);
    let mid = lights
        .iter()
        .position(|(_, lb)| bucket(lb.bounds.center()[dim], dim) >= split)?;
    (mid > 0 && mid < lights.len()).then_some(mid)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::Rng;
    use crate::sampling::chi2;

    fn table(w: &[f32]) -> LightSampler {
        LightSampler::new(LightSamplerKind::Power, w, &vec![None; w.len()])
    }

    #[test]
    fn proportional_and_fallback() {
        let s = table(&[1.0, 3.0]);
        let o = Vec3::ZERO;
        assert_eq!(s.sample(o, o, 0.1), Some((0, 0.25)));
        assert_eq!(s.sample(o, o, 0.3), Some((1, 0.75)));
        assert_eq!(s.sample(o, o, 0.999_999), Some((1, 0.75)));
        let u = table(&[0.0, 0.0, 0.0]);
        assert!((u.pmf(o, o, 2) - 1.0 / 3.0).abs() < 1e-7);
        let z = table(&[0.0, 2.0]);
        assert_eq!(z.sample(o, o, 0.0), Some((1, 1.0)));
        let un = LightSampler::new(LightSamplerKind::Uniform, &[1.0, 9.0], &[None, None]);
        assert_eq!(un.pmf(o, o, 1), 0.5);
    }

    /// The light chosen follows the pmf (the χ² driver over the lights); the light of power 0 is
    /// never chosen (drawing it would be an impossible sample).
    #[test]
    fn chi2_sample() {
        let s = table(&[1.0, 3.0, 0.0, 0.5, 7.0, 0.01]);
        let o = Vec3::ZERO;
        chi2::assert_chi2(
            "light sampler",
            &chi2::Discrete { n: 6 },
            &chi2::Chi2Config::default(),
            |rng| {
                s.sample(o, o, rng.next_1d()).map(|(i, p)| {
                    assert_eq!(p, s.pmf(o, o, i));
                    i
                })
            },
            |i| s.pmf(o, o, i),
        );
    }

    fn quad(center: Vec3, half: f32, n: Vec3, phi: f32) -> LightBounds {
        let e = Vec3::splat(half) * (Vec3::ONE - n.abs());
        LightBounds {
            bounds: Aabb::new(center - e, center + e),
            w: n,
            phi,
            cos_theta_o: 1.0,
            cos_theta_e: 0.0,
            two_sided: false,
        }
    }

    /// A mixed scene: an environment, a directional light, quads facing every way, points.
    fn mixed() -> (Vec<f32>, Vec<Option<LightBounds>>) {
        let mut rng = Rng::from_u64(7);
        let mut bounds = vec![None, None];
        for k in 0..14 {
            let c = Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) * 8.0 - 4.0;
            let phi = 0.1 + 5.0 * rng.next_1d();
            bounds.push(Some(if k % 3 == 0 {
                LightBounds::isotropic(Aabb::from_point(c), phi)
            } else {
                let axes = [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z];
                quad(c, 0.3, axes[k % 6], phi)
            }));
        }
        // A light of zero power and a moving one (swept box, any direction).
        bounds.push(Some(LightBounds::isotropic(
            Aabb::from_point(Vec3::ONE),
            0.0,
        )));
        bounds.push(Some(LightBounds::isotropic(
            Aabb::new(Vec3::splat(-1.0), Vec3::new(3.0, -0.5, 0.0)),
            2.0,
        )));
        let powers = bounds.iter().map(|b| b.map_or(10.0, |b| b.phi)).collect();
        (powers, bounds)
    }

    /// The infinite lights' importances for [`mixed`]'s `n` lights: 3 and 0.5 for its two
    /// infinite ones (the first two), 0 for the bounded ones.
    fn infinite_importance(n: usize) -> Vec<f32> {
        (0..n)
            .map(|i| [3.0, 0.5].get(i).copied().unwrap_or(0.0))
            .collect()
    }

    fn random_point(rng: &mut Rng) -> (Vec3, Vec3) {
        let p = Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) * 10.0 - 5.0;
        let n = crate::sampling::warp::square_to_uniform_sphere(rng.next_2d());
        (p, n)
    }

    /// At random shading points the light probabilities sum to 1 (or to 0 where no bounded
    /// light can reach and there is no infinite one), and every light sampled is returned
    /// with exactly the pmf `pmf` gives it.
    #[test]
    fn bvh_pmf_sums_to_one_and_matches_sample() {
        let (powers, bounds) = mixed();
        let infinite = infinite_importance(bounds.len());
        for kind in [LightSamplerKind::Bvh, LightSamplerKind::BvhAdaptive] {
            let s = LightSampler::with_infinite(kind, &powers, &bounds, &infinite);
            pmf_sums_to_one(&s, bounds.len(), kind == LightSamplerKind::Bvh);
        }
    }

    fn pmf_sums_to_one(s: &LightSampler, n_lights: usize, fixed_share: bool) {
        let mut rng = Rng::from_u64(3);
        for _ in 0..500 {
            let (p, n) = random_point(&mut rng);
            let total: f64 = (0..n_lights).map(|i| s.pmf(p, n, i) as f64).sum();
            assert!((total - 1.0).abs() < 1e-5, "Σ pmf = {total} at {p}");
            assert_eq!(s.pmf(p, n, n_lights - 2), 0.0, "zero power");
            if fixed_share {
                assert_eq!(s.pmf(p, n, 0), 1.0 / 3.0, "infinite share: 2/3 for two");
            } else {
                assert!((s.pmf(p, n, 0) / s.pmf(p, n, 1) - 6.0).abs() < 1e-4);
            }
            for _ in 0..20 {
                let (i, pmf) = s.sample(p, n, rng.next_1d()).expect("an infinite light");
                assert!(pmf > 0.0);
                assert_eq!(pmf, s.pmf(p, n, i), "light {i} at {p}");
            }
        }
    }

    /// The picks do not depend on the scene's size: with every box and shading point scaled by
    /// s and every power by s² (an area light's power grows with its area, a point light's
    /// intensity must for the same irradiance), each light keeps its probability, at s = 1e-4
    /// and 1e4 as at 1 (tests/stress.rs checks whole scaled scenes).
    #[test]
    fn bvh_picks_are_scale_invariant() {
        let (powers, bounds) = mixed();
        let infinite = infinite_importance(bounds.len());
        for kind in [LightSamplerKind::Bvh, LightSamplerKind::BvhAdaptive] {
            let unit = LightSampler::with_infinite(kind, &powers, &bounds, &infinite);
            for scale in [1e-4f32, 1e4] {
                let sb: Vec<Option<LightBounds>> = bounds
                    .iter()
                    .map(|b| {
                        b.map(|b| LightBounds {
                            bounds: Aabb::new(b.bounds.min * scale, b.bounds.max * scale),
                            phi: b.phi * scale * scale,
                            ..b
                        })
                    })
                    .collect();
                let sp: Vec<f32> = powers.iter().map(|p| p * scale * scale).collect();
                let scaled = LightSampler::with_infinite(kind, &sp, &sb, &infinite);
                let mut rng = Rng::from_u64(5);
                for _ in 0..200 {
                    let (p, n) = random_point(&mut rng);
                    for i in 0..bounds.len() {
                        let (a, b) = (unit.pmf(p, n, i), scaled.pmf(p * scale, n, i));
                        assert!(
                            (a - b).abs() <= 1e-3 * a.max(1e-6),
                            "{kind:?} at scale {scale}: light {i} at {p}: pmf {a} at 1, {b} scaled"
                        );
                    }
                }
            }
        }
    }

    /// The remapped number is `u`'s place in the chosen light's interval: over a fine
    /// stratified grid of `u`, each light's remapped numbers fill [0, 1) as evenly as the grid
    /// (so they are uniform and independent of the choice, and a stratified `u` stays
    /// stratified per light), for the table, the fixed-share tree and the adaptive share, with
    /// infinite and bounded lights and a light of zero power. A remap that only rescaled, or
    /// forgot the interval's start, would bunch them.
    #[test]
    fn remapped_number_is_stratified_per_light() {
        let (powers, bounds) = mixed();
        let infinite = infinite_importance(bounds.len());
        let samplers = [
            table(&[1.0, 3.0, 0.0, 0.5, 7.0, 0.01]),
            LightSampler::with_infinite(LightSamplerKind::Bvh, &powers, &bounds, &infinite),
            LightSampler::with_infinite(LightSamplerKind::BvhAdaptive, &powers, &bounds, &infinite),
        ];
        const N: usize = 1 << 20;
        const BINS: usize = 8;
        for (which, s) in samplers.iter().enumerate() {
            for (p, n) in [
                (Vec3::new(0.5, -0.2, 0.1), Vec3::new(0.0, 0.6, 0.8)),
                (Vec3::new(-1.5, 2.0, 0.3), Vec3::new(0.8, 0.0, 0.6)),
            ] {
                let share = s.infinite_share(p, n);
                let mut bins = vec![[0u32; BINS]; bounds.len()];
                for k in 0..N {
                    let u = (k as f32 + 0.5) / N as f32;
                    let Some((i, pmf, v)) = s.sample_with_share(p, n, share, u) else {
                        continue;
                    };
                    assert_eq!(Some((i, pmf)), s.sample(p, n, u));
                    assert!((0.0..1.0).contains(&v), "sampler {which}: u' = {v}");
                    bins[i][(v * BINS as f32) as usize] += 1;
                }
                for (i, b) in bins.iter().enumerate() {
                    let total: u32 = b.iter().sum();
                    let expected = total as f32 / BINS as f32;
                    // The grid's step, remapped, is 1/(N pmf): ±2 grid points per bin edge,
                    // plus f32 rounding of u's place (a few ulps of 1/pmf).
                    let slack = 2.0 + 1e-4 * expected;
                    for (j, &c) in b.iter().enumerate() {
                        assert!(
                            (c as f32 - expected).abs() <= slack,
                            "sampler {which}, light {i} at {p}: bin {j} holds {c} of {total}"
                        );
                    }
                }
            }
        }
    }

    /// The adaptive share's pick follows its pmf too.
    #[test]
    fn bvh_adaptive_chi2_sample() {
        let (powers, bounds) = mixed();
        let mut infinite = vec![0.0; bounds.len()];
        infinite[0] = 2.0;
        infinite[1] = 0.7;
        let s =
            LightSampler::with_infinite(LightSamplerKind::BvhAdaptive, &powers, &bounds, &infinite);
        let (p, n) = (Vec3::new(-1.5, 2.0, 0.3), Vec3::new(0.8, 0.0, 0.6));
        assert_picks_follow_pmf(
            "light BVH sampler, adaptive infinite share",
            &s,
            bounds.len(),
            p,
            n,
        );
    }

    /// χ² of the lights that `s` picks at `p`, `n` against its pmf there.
    fn assert_picks_follow_pmf(name: &str, s: &LightSampler, lights: usize, p: Vec3, n: Vec3) {
        chi2::assert_chi2(
            name,
            &chi2::Discrete { n: lights },
            &chi2::Chi2Config::default(),
            |rng| s.sample(p, n, rng.next_1d()).map(|(i, _)| i),
            |i| s.pmf(p, n, i),
        );
    }

    /// The lights picked at a shading point follow the pmf there (χ² over the lights).
    #[test]
    fn bvh_chi2_sample() {
        let (powers, bounds) = mixed();
        let s = LightSampler::new(LightSamplerKind::Bvh, &powers, &bounds);
        let (p, n) = (Vec3::new(0.5, -0.2, 0.1), Vec3::new(0.0, 0.6, 0.8));
        assert_picks_follow_pmf("light BVH sampler", &s, bounds.len(), p, n);
    }

    /// Of two equal point lights, the nearer one is chosen more often, by about the ratio of
    /// squared distances; a quad facing away is never chosen.
    #[test]
    fn bvh_importance_prefers_near_and_facing() {
        let near = LightBounds::isotropic(Aabb::from_point(Vec3::new(1.0, 0.0, 0.0)), 1.0);
        let far = LightBounds::isotropic(Aabb::from_point(Vec3::new(-4.0, 0.0, 0.0)), 1.0);
        let away = quad(Vec3::new(0.0, 2.0, 0.0), 0.5, Vec3::Y, 100.0);
        let s = LightSampler::new(
            LightSamplerKind::Bvh,
            &[1.0, 1.0, 100.0],
            &[Some(near), Some(far), Some(away)],
        );
        let (p, n) = (Vec3::ZERO, Vec3::ZERO);
        let (pn, pf) = (s.pmf(p, n, 0), s.pmf(p, n, 1));
        assert!((pn / pf - 16.0).abs() < 1e-3, "near/far = {}", pn / pf);
        assert_eq!(s.pmf(p, n, 2), 0.0);
        // A surface facing along x sees both points head-on; facing along y, both lie in its
        // tangent plane and light nothing.
        assert!((s.pmf(p, Vec3::X, 0) / s.pmf(p, Vec3::X, 1) - 16.0).abs() < 1e-3);
        assert_eq!(s.pmf(p, Vec3::Y, 0) + s.pmf(p, Vec3::Y, 1), 0.0);
    }

    /// The point-light shortcut gives the general formula's bits: at random points and normals
    /// over several scales, at the light itself and with no surface normal.
    #[test]
    fn point_importance_is_the_general_one_exactly() {
        let mut rng = Rng::from_u64(31);
        for scale in [1e-4f32, 1.0, 1e4] {
            for _ in 0..20_000 {
                let c = Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) * scale;
                let phi = 0.01 + 100.0 * rng.next_1d();
                let imp = Importance::new(&LightBounds::isotropic(Aabb::from_point(c), phi));
                assert!(imp.point);
                let (p, n) = random_point(&mut rng);
                let n = if rng.next_1d() < 0.1 { Vec3::ZERO } else { n };
                let p = if rng.next_1d() < 0.05 {
                    c
                } else {
                    c + p * scale
                };
                let (fast, general) = (imp.eval_point(p, n), imp.eval_general(p, n));
                assert_eq!(
                    fast.to_bits(),
                    general.to_bits(),
                    "{c} {p} {n}: {fast} {general}"
                );
            }
        }
        // Boxes with a size, and cones narrower than the sphere, take the general path.
        let b = Aabb::from_point(Vec3::ZERO).union(Aabb::from_point(Vec3::ONE));
        assert!(!Importance::new(&LightBounds::isotropic(b, 1.0)).point);
        let cone = quad(Vec3::ZERO, 0.0, Vec3::Z, 1.0);
        assert!(!Importance::new(&cone).point);
    }

    /// One light: probability 1 without looking at the shading point (NaN would poison any
    /// traversal), for every rule.
    #[test]
    fn one_light_costs_nothing() {
        let nan = Vec3::splat(f32::NAN);
        let lb = Some(LightBounds::isotropic(Aabb::from_point(Vec3::ZERO), 1.0));
        for kind in [
            LightSamplerKind::Bvh,
            LightSamplerKind::Power,
            LightSamplerKind::Uniform,
        ] {
            let s = LightSampler::new(kind, &[1.0], &[lb]);
            assert!(matches!(s.inner, Inner::Single));
            assert_eq!(s.sample(nan, nan, 0.7), Some((0, 1.0)));
            assert_eq!(s.pmf(nan, nan, 0), 1.0);
        }
        let e = LightSampler::new(LightSamplerKind::Bvh, &[], &[]);
        assert!(e.is_empty() && e.sample(Vec3::ZERO, Vec3::ZERO, 0.5).is_none());
    }

    /// The union of two cones holds both, and the cone of a set of normals holds each.
    #[test]
    fn cones_hold_their_parts() {
        let mut rng = Rng::from_u64(11);
        for _ in 0..2000 {
            let a = crate::sampling::warp::square_to_uniform_sphere(rng.next_2d());
            let b = crate::sampling::warp::square_to_uniform_sphere(rng.next_2d());
            let (ca, cb) = (rng.next_1d() * 2.0 - 1.0, rng.next_1d() * 2.0 - 1.0);
            let (w, c) = cone_union((a, ca), (b, cb));
            for (axis, cos) in [(a, ca), (b, cb)] {
                // The far edge of each part lies inside the union (angles in f64: acos near 1
                // is ill-conditioned).
                let angle = |x: f32| (x as f64).clamp(-1.0, 1.0).acos();
                let (w, axis) = (w.as_dvec3().normalize(), axis.as_dvec3().normalize());
                let theta = w.dot(axis).clamp(-1.0, 1.0).acos() + angle(cos);
                assert!(
                    theta.min(std::f64::consts::PI) <= angle(c) + 1e-4,
                    "{a} {ca} {b} {cb} -> {w} {c}"
                );
            }
        }
        let ns = [Vec3::Z, Vec3::new(0.0, 0.6, 0.8), Vec3::new(0.6, 0.0, 0.8)];
        let (w, c) = crate::geometry::normal_cone(ns.iter().copied());
        assert!(ns.iter().all(|n| w.dot(*n) >= c));
    }
}
