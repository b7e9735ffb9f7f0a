use glam::{DMat3, Mat3, Mat4, Vec3};

/// The smallest [`independence`] of a transform's axes: below it they are coplanar to within
/// f32 precision (a relative error of 2⁻²⁰ in the axes could make them exactly so).
pub const MIN_INDEPENDENCE: f64 = 1e-6;

/// How far from coplanar the axes of the linear part `A` of `m` are, whatever their lengths:
/// `|det A| / (|a₀|·|a₁|·|a₂|)` (Hadamard's ratio, in f64): 1 for orthogonal axes, 0 for
/// coplanar ones, unchanged by any scale of the axes. NaN when an axis is zero.
pub fn independence(m: &Mat4) -> f64 {
    let a = DMat3::from_mat4(m.as_dmat4());
    let lengths = a.x_axis.length() * a.y_axis.length() * a.z_axis.length();
    a.determinant().abs() / lengths
}

/// `v` normalised, or zero if it is zero or not finite; also when |v|² under- or overflows
/// f32 (a look-at, a normal or a triangle of micrometre or astronomical size), where glam's
/// `normalize_or_zero` alone gives zero. Bit for bit `normalize_or_zero` whenever that succeeds.
#[inline]
pub fn normalize_any(v: Vec3) -> Vec3 {
    let n = v.normalize_or_zero();
    if n != Vec3::ZERO || v == Vec3::ZERO || !v.is_finite() {
        return n;
    }
    (v / v.abs().max_element()).normalize_or_zero()
}

/// |v|, also when |v|² under- or overflows f32; bit for bit `v.length()` when it does not.
#[inline]
pub fn length_any(v: Vec3) -> f32 {
    let l2 = v.length_squared();
    if l2.is_finite() && (l2 >= f32::MIN_POSITIVE || v == Vec3::ZERO) {
        return l2.sqrt();
    }
    let m = v.abs().max_element();
    if !m.is_finite() || m == 0.0 {
        return if v.is_finite() { l2.sqrt() } else { f32::NAN };
    }
    m * (v / m).length()
}

/// Why a matrix is not a transform.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TransformError {
    /// An entry is ±∞ or NaN (a product of steps overflowed).
    NotFinite,
    /// An axis has length 0.
    ZeroAxis,
    /// The axes are (nearly) coplanar: their [`independence`].
    Singular(f64),
    /// The inverse overflows f32 (axes shorter than about 1e-38).
    InverseNotFinite,
}

impl std::fmt::Display for TransformError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TransformError::NotFinite => {
                f.write_str("the transform is not finite (its steps' product overflows 32-bit floats)")
            }
            TransformError::ZeroAxis => f.write_str(
                "the transform is singular: an axis has length 0 (a product of steps may have underflowed 32-bit floats)",
            ),
            TransformError::Singular(k) => write!(
                f,
                "the transform is singular: its axes are coplanar (|det| over the product of the axis lengths is {k:.1e}; at least {MIN_INDEPENDENCE:e} is needed, whatever the scale)"
            ),
            TransformError::InverseNotFinite => f.write_str(
                "the transform's inverse overflows 32-bit floats (an axis shorter than about 1e-38)",
            ),
        }
    }
}

/// An affine transform with its inverse, and the normal matrix (inverse transpose).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    pub m: Mat4,
    pub inv: Mat4,
}

impl Default for Transform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Transform {
    pub const IDENTITY: Self = Self {
        m: Mat4::IDENTITY,
        inv: Mat4::IDENTITY,
    };

    /// `None` if the matrix is not finite or singular ([`Transform::try_new`]).
    pub fn new(m: Mat4) -> Option<Self> {
        Self::try_new(m).ok()
    }

    /// The transform of the affine matrix `m`, with its inverse. Singularity is judged by the
    /// axes' [`independence`], which no scale changes, so a uniform (or per-axis) scale of any
    /// size is accepted (a Cornell box in micrometres is the Cornell box) while axes that are
    /// coplanar to within f32 precision are refused.
    pub fn try_new(m: Mat4) -> Result<Self, TransformError> {
        if !m.is_finite() {
            return Err(TransformError::NotFinite);
        }
        let k = independence(&m);
        if k.is_nan() {
            return Err(TransformError::ZeroAxis);
        }
        if k < MIN_INDEPENDENCE {
            return Err(TransformError::Singular(k));
        }
        // f32's inverse where its determinant is a normal number (every transform of ordinary
        // size, and bit for bit what it always was); f64's where it under- or overflows f32.
        let det = m.determinant();
        let inv = if det.is_finite() && det.abs() >= f32::MIN_POSITIVE {
            m.inverse()
        } else {
            m.as_dmat4().inverse().as_mat4()
        };
        if !inv.is_finite() {
            return Err(TransformError::InverseNotFinite);
        }
        Ok(Self { m, inv })
    }
    #[inline]
    pub fn point(&self, p: Vec3) -> Vec3 {
        self.m.transform_point3(p)
    }
    #[inline]
    pub fn vector(&self, v: Vec3) -> Vec3 {
        self.m.transform_vector3(v)
    }
    /// Transform a normal with the inverse transpose (not normalised).
    #[inline]
    pub fn normal(&self, n: Vec3) -> Vec3 {
        Mat3::from_mat4(self.inv).transpose() * n
    }
    /// `self · o` (apply `o` first).
    pub fn then_apply_after(&self, o: &Transform) -> Transform {
        Transform {
            m: self.m * o.m,
            inv: o.inv * self.inv,
        }
    }
    /// A box containing `b` transformed (the box of its eight transformed corners).
    pub fn bounds(&self, b: &crate::geometry::Aabb) -> crate::geometry::Aabb {
        if b.is_empty() {
            return *b;
        }
        (0..8).fold(crate::geometry::Aabb::EMPTY, |acc, i| {
            let c = Vec3::new(
                if i & 1 == 0 { b.min.x } else { b.max.x },
                if i & 2 == 0 { b.min.y } else { b.max.y },
                if i & 4 == 0 { b.min.z } else { b.max.z },
            );
            acc.grow(self.point(c))
        })
    }
    pub fn is_identity(&self) -> bool {
        self.m == Mat4::IDENTITY
    }
    /// Mitsuba's `look_at(origin, target, up)`: camera-local +x = left = normalize(up × d),
    /// +y = d × left, +z = d = normalize(target − origin) (docs/conventions.md §9.2). `None` when degenerate.
    pub fn look_at(origin: Vec3, target: Vec3, up: Vec3) -> Option<Transform> {
        let d = normalize_any(target - origin);
        let left = normalize_any(up).cross(d);
        if d == Vec3::ZERO || left.length() < 1e-6 {
            return None;
        }
        let left = left.normalize();
        let new_up = d.cross(left);
        let m = Mat4::from_cols(
            left.extend(0.0),
            new_up.extend(0.0),
            d.extend(0.0),
            origin.extend(1.0),
        );
        Transform::new(m)
    }
}
