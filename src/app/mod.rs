//! What the `neumann` command adds to the library: command-line arguments, printed reports and
//! the files written by `compare --png` and `validate`. The statistics and the list of validated
//! scenes are library code (`neumann::compare`), shared with the integration tests.

pub mod animate;
pub mod checkpoint;
pub mod compare;
pub mod frames;
pub mod limits;
pub mod merge;
pub mod outputs;
pub mod pieces;
pub mod sequence;
pub mod validate;

/// `--sampler` of `render` and `validate`: the scene's `sensor.sampler.type` values.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum SamplerArg {
    Independent,
    Zsobol,
    Paddedsobol,
}

impl From<SamplerArg> for neumann::render::SamplerType {
    fn from(s: SamplerArg) -> Self {
        match s {
            SamplerArg::Independent => Self::Independent,
            SamplerArg::Zsobol => Self::ZSobol,
            SamplerArg::Paddedsobol => Self::PaddedSobol,
        }
    }
}
