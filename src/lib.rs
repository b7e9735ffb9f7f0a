//! neumann: a physically based spectral path tracer, validated against Mitsuba 3.
//!
//! The light transport follows Kajiya's rendering equation `L = Le + T∘L`, estimated by Monte Carlo
//! over paths, wavelengths and time, and truncated without bias by Russian roulette.

pub mod accel;
pub mod anim;
pub mod bsdf;
pub mod camera;
pub mod compare;
pub mod film;
pub mod geometry;
pub mod integrator;
pub mod light;
pub mod render;
pub mod sampling;
pub mod scene;
pub mod shape;
pub mod spectrum;
pub mod texture;
pub mod validation;
