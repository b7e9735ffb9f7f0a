//! How a render reports its progress: the library calls a [`Progress`] observer, the
//! application decides how to show it (the `neumann` binary draws a bar on stderr).

/// What a render is measured in for progress: tiles of one pass (fixed spp), or tenths of a
/// second of a time budget (progressive passes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProgressUnit {
    Tiles,
    Deciseconds,
}

/// An observer of a render's progress. Called from the worker threads, so `Sync`.
pub trait Progress: Sync {
    /// The render starts; it will count up to `total` units.
    fn start(&self, _total: u64, _unit: ProgressUnit) {}
    /// A tile finished; `rays_per_second` is the rate of the render so far.
    fn tile_done(&self, _rays_per_second: f64) {}
    /// The position, in the units of `start`, when it is not counted in tiles.
    fn set_position(&self, _pos: u64) {}
    fn finish(&self) {}
}

/// Reports nothing.
pub struct Silent;

impl Progress for Silent {}
