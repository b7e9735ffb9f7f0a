//! `to_world`: a chain of transform steps.

use super::V3;
use serde::{Deserialize, Serialize};

/// One step of a `to_world` chain. The chain `[a, b, c]` is the matrix `A·B·C` (as Mitsuba's
/// `T().a().b().c()`): the last step is applied to the object first.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum TransformOp {
    Translate(V3),
    Rotate {
        axis: V3,
        angle: f32,
    },
    Scale(ScaleDesc),
    /// Row-major 4×4 matrix (16 numbers or 4 rows of 4).
    Matrix(MatrixDesc),
    LookAt {
        origin: V3,
        target: V3,
        up: V3,
    },
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(untagged, expecting = "a number or [x, y, z]")]
pub enum ScaleDesc {
    Uniform(f32),
    Axes(V3),
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(untagged, expecting = "16 numbers (row-major) or 4 rows of 4 numbers")]
pub enum MatrixDesc {
    Flat([f32; 16]),
    Rows([[f32; 4]; 4]),
}
