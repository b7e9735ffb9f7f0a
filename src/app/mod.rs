//! What the `neumann` command adds to the library: command-line arguments, printed reports and
//! the files written by `compare --png` and `validate`. The statistics and the list of validated
//! scenes are library code (`neumann::compare`), shared with the integration tests.

pub mod animate;
pub mod compare;
pub mod frames;
pub mod sequence;
pub mod validate;
