//! `integrator`: what the path tracer computes (read by `render::RenderSettings`).

use crate::object_only;
use crate::tagged_enum;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Serialize)]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum IntegratorDesc {
    Path(PathDesc),
}
tagged_enum!(IntegratorDesc, "integrator", { "path" => Path });

impl Default for IntegratorDesc {
    fn default() -> Self {
        IntegratorDesc::Path(PathDesc::default())
    }
}

/// Which estimators the path tracer combines (for stability studies); `mis` is the default.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StrategyDesc {
    #[default]
    Mis,
    Bsdf,
    Nee,
}

/// How next-event estimation picks a light (`crate::light::LightSamplerKind`): `bvh` by
/// importance at the shading point, `bvh_adaptive` (default) the same with the infinite lights'
/// share weighed at each point, `power` in proportion to power, `uniform` alike.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LightSamplerDesc {
    Bvh,
    #[default]
    #[serde(rename = "bvh_adaptive")]
    BvhAdaptive,
    Power,
    Uniform,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields, default)]
pub struct PathDesc {
    /// Maximum number of path segments; −1 = unlimited (Mitsuba's meaning).
    pub max_depth: i32,
    /// Depth from which Russian roulette starts.
    pub rr_depth: i32,
    pub hide_emitters: bool,
    pub strategy: StrategyDesc,
    pub light_sampler: LightSamplerDesc,
}
object_only!(PathDesc);

impl Default for PathDesc {
    fn default() -> Self {
        Self {
            max_depth: -1,
            rr_depth: 5,
            hide_emitters: false,
            strategy: StrategyDesc::Mis,
            light_sampler: LightSamplerDesc::BvhAdaptive,
        }
    }
}
