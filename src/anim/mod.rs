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

use crate::geometry::Transform;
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
        let det = a.determinant();
        if !(det.is_finite() && det.abs() > 1e-30) {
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
    /// singular (a stretch passing through zero between keys of opposite handedness).
    pub fn at(&self, time: f32) -> Option<Transform> {
        Transform::new(self.decomposed_at(time).matrix().as_mat4())
    }
}

#[cfg(test)]
mod tests;
