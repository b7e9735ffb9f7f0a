//! Keyframed transforms: the one interpolation helper everything animated is read through.
//!
//! An [`AnimatedTransform`] holds two or more keys `(time, matrix)` with strictly increasing
//! times. Each key's matrix is split once into translation, rotation and scale by the polar
//! decomposition `M = T · R · S` (Shoemake & Duff, "Matrix animation and polar decomposition",
//! 1992; pbrt-v4's `AnimatedTransform`): `R` is the orthogonal factor nearest to the upper 3×3
//! block, found by the iteration `R ← (R + R⁻ᵀ)/2`, and `S = Rᵀ·M` the (symmetric) stretch. At a
//! time between two keys the translations and stretches are interpolated linearly and the
//! rotations by slerp along the shortest arc; before the first key and after the last the
//! transform is held. A mirroring key (det < 0) keeps the reflection in `S` (`R` stays a proper
//! rotation).
//!
//! Two neighbouring keys whose rotations differ by half a turn have no shortest arc, so which
//! way the object turns would be a guess: such keys are refused ([`AnimError::HalfTurn`]); the
//! user adds a key in between. The arithmetic is in `f64`; the result is an `f32`
//! [`Transform`] with its inverse.

use crate::geometry::{Aabb, Transform, Vec3};
use glam::{DMat3, DMat4, DQuat, DVec3, Mat4};

/// A matrix split into translation, rotation and stretch: `M = T · R · S`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decomposed {
    pub translation: DVec3,
    pub rotation: DQuat,
    pub stretch: DMat3,
}

impl Decomposed {
    /// The polar decomposition of the affine matrix `m`; `None` if its upper 3×3 block is
    /// singular or not finite, or `m` is not affine (last row ≠ (0, 0, 0, 1)).
    pub fn new(m: &Mat4) -> Option<Decomposed> {
        let m = m.as_dmat4();
        if !m.is_finite() || m.row(3) != glam::DVec4::new(0.0, 0.0, 0.0, 1.0) {
            return None;
        }
        let a = DMat3::from_mat4(m);
        // Singular as `Transform::try_new` judges it: relative to the axes' lengths, so that
        // keys at any scale decompose.
        let k = crate::geometry::independence(&m.as_mat4());
        if k.is_nan() || k < crate::geometry::MIN_INDEPENDENCE {
            return None;
        }
        // R_{k+1} = (R_k + R_k^{-T}) / 2 converges quadratically to the orthogonal polar factor.
        let mut r = a;
        for _ in 0..100 {
            let next = (r + r.inverse().transpose()) * 0.5;
            let diff = (next - r)
                .to_cols_array()
                .iter()
                .map(|v| v.abs())
                .fold(0.0, f64::max);
            r = next;
            if diff < 1e-15 {
                break;
            }
        }
        // A reflection stays in the stretch, so that the rotation is a proper one (a quaternion).
        if r.determinant() < 0.0 {
            r = -r;
        }
        let stretch = r.transpose() * a;
        Some(Decomposed {
            translation: m.w_axis.truncate(),
            rotation: DQuat::from_mat3(&r).normalize(),
            stretch,
        })
    }

    /// `T · R · S` as a matrix.
    pub fn matrix(&self) -> DMat4 {
        let rs = DMat3::from_quat(self.rotation) * self.stretch;
        DMat4::from_cols(
            rs.x_axis.extend(0.0),
            rs.y_axis.extend(0.0),
            rs.z_axis.extend(0.0),
            self.translation.extend(1.0),
        )
    }

    /// The interpolation at `u` ∈ [0, 1] from `self` (u = 0) to `o` (u = 1).
    pub fn lerp(&self, o: &Decomposed, u: f64) -> Decomposed {
        // Shortest arc: q and −q are the same rotation.
        let q1 = if self.rotation.dot(o.rotation) < 0.0 {
            -o.rotation
        } else {
            o.rotation
        };
        Decomposed {
            translation: self.translation.lerp(o.translation, u),
            rotation: self.rotation.slerp(q1, u).normalize(),
            stretch: self.stretch * (1.0 - u) + o.stretch * u,
        }
    }
}

/// Why keys cannot be animated. `key` is the index of the offending key.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum AnimError {
    #[error("needs at least two keys, got {0}")]
    TooFewKeys(usize),
    #[error("keys[{key}].time: must be finite, got {time}")]
    NonFiniteTime { key: usize, time: f32 },
    #[error(
        "keys[{key}].time: times must increase strictly, got {time} after {previous} (keys[{}])",
        key - 1
    )]
    NotIncreasing {
        key: usize,
        time: f32,
        previous: f32,
    },
    #[error("keys[{key}].to_world: singular or not finite (a scale of zero?)")]
    Singular { key: usize },
    #[error(
        "keys[{key}].to_world: rotates by {degrees:.1}° from keys[{}]; a half turn or more between two keys is ambiguous, add a key in between",
        key - 1
    )]
    HalfTurn { key: usize, degrees: f64 },
    #[error(
        "keys[{key}].to_world: mirrors where keys[{}] does not (or the reverse); the scale would pass through zero between them",
        key - 1
    )]
    MirrorFlip { key: usize },
}

impl AnimError {
    /// The JSON path of the offending value relative to the `to_world` object
    /// (`keys`, `keys[2].time`, `keys[2].to_world`).
    pub fn location(&self) -> String {
        match self {
            AnimError::TooFewKeys(_) => "keys".into(),
            AnimError::NonFiniteTime { key, .. } | AnimError::NotIncreasing { key, .. } => {
                format!("keys[{key}].time")
            }
            AnimError::Singular { key }
            | AnimError::HalfTurn { key, .. }
            | AnimError::MirrorFlip { key } => format!("keys[{key}].to_world"),
        }
    }

    /// The reason alone, without [`AnimError::location`].
    pub fn reason(&self) -> String {
        let full = self.to_string();
        let prefix = format!("{}: ", self.location());
        match full.strip_prefix(&prefix) {
            Some(r) => r.to_string(),
            None => full,
        }
    }
}

/// Relative rotations closer than this to a half turn are refused (about 0.06°): the direction
/// of the shortest arc there is decided by rounding.
const HALF_TURN_MARGIN: f64 = 1e-3;

/// A transform keyframed over time (see the module doc).
#[derive(Clone, Debug, PartialEq)]
pub struct AnimatedTransform {
    times: Vec<f64>,
    keys: Vec<Decomposed>,
}

impl AnimatedTransform {
    /// Keys `(time, matrix)`: at least two, times finite and strictly increasing, matrices
    /// invertible, neighbouring rotations less than a half turn apart.
    pub fn new(keys: &[(f32, Mat4)]) -> Result<AnimatedTransform, AnimError> {
        if keys.len() < 2 {
            return Err(AnimError::TooFewKeys(keys.len()));
        }
        let mut times = Vec::with_capacity(keys.len());
        let mut dec: Vec<Decomposed> = Vec::with_capacity(keys.len());
        for (k, (time, m)) in keys.iter().enumerate() {
            if !time.is_finite() {
                return Err(AnimError::NonFiniteTime {
                    key: k,
                    time: *time,
                });
            }
            if k > 0 && *time <= keys[k - 1].0 {
                return Err(AnimError::NotIncreasing {
                    key: k,
                    time: *time,
                    previous: keys[k - 1].0,
                });
            }
            let d = Decomposed::new(m).ok_or(AnimError::Singular { key: k })?;
            if let Some(prev) = dec.last() {
                // The stretches are lerped: of opposite handedness, they pass through a
                // singular matrix between the keys.
                if (prev.stretch.determinant() < 0.0) != (d.stretch.determinant() < 0.0) {
                    return Err(AnimError::MirrorFlip { key: k });
                }
                // The angle between the two rotations: 2·acos(|q₀·q₁|).
                let c = prev.rotation.dot(d.rotation).abs().min(1.0);
                let angle = 2.0 * c.acos();
                if angle >= std::f64::consts::PI - HALF_TURN_MARGIN {
                    return Err(AnimError::HalfTurn {
                        key: k,
                        degrees: angle.to_degrees(),
                    });
                }
            }
            times.push(*time as f64);
            dec.push(d);
        }
        Ok(AnimatedTransform { times, keys: dec })
    }

    /// Time of the first and last key.
    pub fn time_range(&self) -> (f32, f32) {
        (
            self.times[0] as f32,
            self.times[self.times.len() - 1] as f32,
        )
    }

    /// The decomposed transform at `time` (held outside the key range).
    pub fn decomposed_at(&self, time: f32) -> Decomposed {
        let t = time as f64;
        let n = self.times.len();
        // A NaN time (never produced by the camera) is held at the first key too.
        if t.is_nan() || t <= self.times[0] {
            return self.keys[0];
        }
        if t >= self.times[n - 1] {
            return self.keys[n - 1];
        }
        // The segment [times[i], times[i+1]) containing t.
        let i = self.times.partition_point(|&k| k <= t) - 1;
        let u = (t - self.times[i]) / (self.times[i + 1] - self.times[i]);
        self.keys[i].lerp(&self.keys[i + 1], u)
    }

    /// The transform at `time`, with its inverse. `None` only if the interpolated matrix is
    /// too close to singular for `f32` (neighbouring keys have the same handedness, so their
    /// lerped stretch is never exactly singular).
    pub fn at(&self, time: f32) -> Option<Transform> {
        Transform::new(self.decomposed_at(time).matrix().as_mat4())
    }

    /// [`AnimatedTransform::at`], falling back to the nearest key where the interpolation is
    /// too close to singular for `f32`.
    pub fn at_or_nearest(&self, time: f32) -> Transform {
        self.at(time).unwrap_or_else(|| {
            let t = time as f64;
            let k = self
                .times
                .partition_point(|&k| k < t)
                .min(self.keys.len() - 1);
            let k = if k > 0 && (t - self.times[k - 1]) < (self.times[k] - t) {
                k - 1
            } else {
                k
            };
            Transform::new(self.key_matrix(k)).unwrap_or_default()
        })
    }

    /// The matrix of key `k` (as given, up to the rounding of the decomposition).
    pub fn key_matrix(&self, k: usize) -> Mat4 {
        self.keys[k].matrix().as_mat4()
    }

    pub fn key_count(&self) -> usize {
        self.keys.len()
    }

    /// The keys' times.
    pub fn key_times(&self) -> impl Iterator<Item = f32> + '_ {
        self.times.iter().map(|&t| t as f32)
    }

    /// A box containing `b` transformed at every time (pbrt-v4's `AnimatedTransform::
    /// MotionBounds`, by a bound instead of its root finding). Over a sub-interval
    /// `[u₀, u₁]` of a segment, a point `x` of the object moves to
    /// `p(u) = T(u) + R(u)·S(u)·x`. Write `R(u) = R(u₀)·ΔR(u)` with `ΔR` a rotation by at
    /// most `δ = θ·(u₁ − u₀)` (slerp turns at the constant rate θ, the angle between the
    /// keys). Then `p(u) = L(u) + R(u₀)(ΔR(u) − I)·S(u)·x`, where `L(u) = T(u) + R(u₀)S(u)x`
    /// is linear in `u` (so it lies between `L(u₀)` and `L(u₁)`) and the remainder has length
    /// at most `2 sin(δ/2)·|S(u)x| ≤ δ·max(|S(u₀)x|, |S(u₁)x|)` (a norm of a lerp is convex).
    /// Every point of the object is a convex combination of the box's corners, and so is its
    /// image under each (affine) transform: the corners' boxes bound the object.
    pub fn motion_bounds(&self, b: &Aabb) -> Aabb {
        if b.is_empty() {
            return *b;
        }
        let corners: Vec<DVec3> = (0..8)
            .map(|i| {
                DVec3::new(
                    if i & 1 == 0 { b.min.x } else { b.max.x } as f64,
                    if i & 2 == 0 { b.min.y } else { b.max.y } as f64,
                    if i & 4 == 0 { b.min.z } else { b.max.z } as f64,
                )
            })
            .collect();
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        let mut grow = |p: DVec3, pad: f64| {
            lo = lo.min(p - DVec3::splat(pad));
            hi = hi.max(p + DVec3::splat(pad));
        };
        for pair in self.keys.windows(2) {
            let (a, c) = (&pair[0], &pair[1]);
            let cos = a.rotation.dot(c.rotation).abs().min(1.0);
            let theta = 2.0 * cos.acos();
            // Sub-intervals so that each turns by at most ~2°: the pad is then ≤ 3.5 % of the
            // object's distance from its origin.
            let n = ((theta / 2f64.to_radians()).ceil() as usize).max(1);
            for j in 0..n {
                let (u0, u1) = (j as f64 / n as f64, (j + 1) as f64 / n as f64);
                let (k0, k1) = (a.lerp(c, u0), a.lerp(c, u1));
                let r0 = DMat3::from_quat(k0.rotation);
                let delta = theta / n as f64;
                for &x in &corners {
                    let (s0, s1) = (k0.stretch * x, k1.stretch * x);
                    let pad = delta * s0.length().max(s1.length());
                    grow(k0.translation + r0 * s0, pad);
                    grow(k1.translation + r0 * s1, pad);
                }
            }
        }
        // Rounding of the f64 → f32 conversion: widen by a few ulps of the extent.
        let lo32 = lo.as_vec3();
        let hi32 = hi.as_vec3();
        let eps =
            (lo32.abs().max(hi32.abs()).max_element() * 4.0 * f32::EPSILON).max(f32::MIN_POSITIVE);
        Aabb::new(lo32 - Vec3::splat(eps), hi32 + Vec3::splat(eps))
    }
}

/// A transform that may move: one matrix (the static, zero-cost case) or keys.
#[derive(Clone, Debug, PartialEq)]
pub enum Motion {
    Static(Transform),
    Animated(AnimatedTransform),
}

impl Default for Motion {
    fn default() -> Self {
        Motion::Static(Transform::IDENTITY)
    }
}

impl Motion {
    pub fn is_animated(&self) -> bool {
        matches!(self, Motion::Animated(_))
    }

    /// The transform at `time`. An interpolation too close to singular for `f32` (see
    /// [`AnimatedTransform::at`]) falls back to the nearest key's.
    pub fn at(&self, time: f32) -> Transform {
        match self {
            Motion::Static(t) => *t,
            Motion::Animated(a) => a.at_or_nearest(time),
        }
    }

    /// A box containing `b` transformed at every time.
    pub fn bounds(&self, b: &Aabb) -> Aabb {
        match self {
            Motion::Static(t) => t.bounds(b),
            Motion::Animated(a) => a.motion_bounds(b),
        }
    }
}

#[cfg(test)]
mod tests;
