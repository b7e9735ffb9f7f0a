//! The spectral path from a camera sample's wavelengths to a pixel, per call:
//! * `wavelengths/sample_visible`: eight wavelengths (hero + 7 stratified) from one number;
//! * `rgb2spec/fetch`: an RGB reflectance to sigmoid coefficients (the 64³ table's trilinear
//!   lookup), what a scene load does per RGB value and an RGB texture per lookup;
//! * `spectrum/{rgb_reflectance,rgb_illuminant,piecewise}/eval`: a scene spectrum at a path's
//!   eight wavelengths (the sigmoid; × D65 for emission; a 64-node table, copper's η);
//! * `film/{box,gaussian}/add_sample`: a sample's eight-wavelength radiance to linear sRGB
//!   (through the CIE matching functions) and into the pixel sums, with the box filter and
//!   with the Gaussian (σ = 0.5 px, splatted into its 5 × 5 footprint);
//! * `film/develop_xyz`: a 320 × 240 film developed to XYZ (per pixel).

mod common;

use common::BATCH;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use neumann::bsdf::ior;
use neumann::film::{Film, FilmOptions, Filter, OutputColor};
use neumann::geometry::{UVec2, Vec2};
use neumann::sampling::Rng;
use neumann::spectrum::{SampledSpectrum, SampledWavelengths, Spectrum, rgb2spec};
use std::hint::black_box;

fn spectra(c: &mut Criterion) {
    let mut rng = Rng::from_u64(5);
    let u: Vec<f32> = (0..BATCH).map(|_| rng.next_1d()).collect();
    let rgb: Vec<[f32; 3]> = (0..BATCH)
        .map(|_| [rng.next_1d(), rng.next_1d(), rng.next_1d()])
        .collect();
    let wl: Vec<SampledWavelengths> = u
        .iter()
        .map(|&u| SampledWavelengths::sample_visible(u))
        .collect();
    let table = rgb2spec::srgb();
    let mut g = c.benchmark_group("spectral");
    g.throughput(Throughput::Elements(BATCH as u64));
    g.bench_function("wavelengths/sample_visible", |b| {
        b.iter(|| {
            let mut acc = 0.0f32;
            for &u in &u {
                let w = SampledWavelengths::sample_visible(black_box(u));
                acc += w.lambda[3] + w.pdf[3];
            }
            acc
        })
    });
    g.bench_function("rgb2spec/fetch", |b| {
        b.iter(|| {
            let mut acc = 0.0f32;
            for &c in &rgb {
                acc += black_box(table).fetch(c)[2];
            }
            acc
        })
    });
    let (cu_eta, _) = ior::conductor_preset("Cu").expect("copper is a preset");
    for (name, s) in [
        (
            "rgb_reflectance",
            Spectrum::from_rgb_reflectance([0.7, 0.4, 0.2]),
        ),
        (
            "rgb_illuminant",
            Spectrum::from_rgb_illuminant([10.0, 8.0, 6.0]),
        ),
        ("piecewise", cu_eta),
    ] {
        g.bench_function(format!("spectrum/{name}/eval"), |b| {
            b.iter(|| {
                let mut acc = SampledSpectrum::ZERO;
                for w in &wl {
                    acc += black_box(&s).eval(w);
                }
                acc
            })
        });
    }
    g.finish();
}

fn film(c: &mut Criterion) {
    const W: u32 = 320;
    const H: u32 = 240;
    let mut rng = Rng::from_u64(6);
    // Samples inside a 32 × 32 tile, with their own wavelengths and a radiance each.
    let samples: Vec<(UVec2, Vec2, SampledWavelengths, SampledSpectrum)> = (0..BATCH)
        .map(|_| {
            let pos = Vec2::new(64.0 + 32.0 * rng.next_1d(), 64.0 + 32.0 * rng.next_1d());
            let wl = SampledWavelengths::sample_visible(rng.next_1d());
            let l = SampledSpectrum::new(rng.next_1d(), rng.next_1d(), rng.next_1d(), 1.0);
            (pos.as_uvec2(), pos, wl, l)
        })
        .collect();
    let mut g = c.benchmark_group("film");
    g.throughput(Throughput::Elements(BATCH as u64));
    for (name, filter) in [
        ("box", Filter::Box),
        ("gaussian", Filter::Gaussian { stddev: 0.5 }),
    ] {
        let film = Film::new(FilmOptions {
            width: W,
            height: H,
            filter,
            spectral_bands: 0,
        });
        let mut tile = film.tile(64, 64, 96, 96);
        g.bench_function(format!("{name}/add_sample"), |b| {
            b.iter(|| {
                for (px, pos, wl, l) in &samples {
                    tile.add_sample(*px, *pos, wl, black_box(*l));
                }
            })
        });
    }
    // A film with a sample in every pixel, developed to XYZ.
    let mut film = Film::new(FilmOptions {
        width: W,
        height: H,
        filter: Filter::Box,
        spectral_bands: 0,
    });
    let tiles = film
        .tile_rects(32)
        .into_iter()
        .map(|r| {
            let mut t = film.tile(r.x0, r.y0, r.x1, r.y1);
            for y in r.y0..r.y1 {
                for x in r.x0..r.x1 {
                    let wl = SampledWavelengths::sample_visible(rng.next_1d());
                    let pos = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                    t.add_sample(UVec2::new(x, y), pos, &wl, SampledSpectrum::splat(1.0));
                }
            }
            t
        })
        .collect();
    film.merge_tiles(tiles);
    g.throughput(Throughput::Elements((W * H) as u64));
    g.bench_function("develop_xyz", |b| {
        b.iter(|| black_box(&film).color(OutputColor::Xyz))
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = common::config();
    targets = spectra, film
}
criterion_main!(benches);
