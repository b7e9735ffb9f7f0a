use super::color::rgb_bar;
use super::*;
use crate::sampling::Rng;
use crate::spectrum::SampledWavelengths;

fn film(w: u32, h: u32, filter: Filter, bands: u32) -> Film {
    Film::new(FilmOptions {
        width: w,
        height: h,
        filter,
        spectral_bands: bands,
    })
}

/// A fresh empty directory under the system temp dir.
pub(crate) fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("neumann-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn add(
    film: &mut Film,
    pixel: (u32, u32),
    pos: (f32, f32),
    wl: &SampledWavelengths,
    l: SampledSpectrum,
) {
    let mut t = film.tile(0, 0, film.width(), film.height());
    t.add_sample(UVec2::new(pixel.0, pixel.1), Vec2::new(pos.0, pos.1), wl, l);
    film.merge_tile(t);
}

/// The per-sample RGB the film computes, through a 1×1 film.
fn sample_rgb(wl: &SampledWavelengths, l: SampledSpectrum) -> Vec3 {
    let mut f = film(1, 1, Filter::Box, 0);
    add(&mut f, (0, 0), (0.5, 0.5), wl, l);
    f.pixel_rgb(0, 0)
}

#[test]
fn conversion_follows_the_formula_and_skips_terminated_lanes() {
    let mut wl = SampledWavelengths::sample_visible(0.37);
    let l = SampledSpectrum::cyclic([0.3, 1.2, 2.0, 0.7]);
    let mut expect = Vec3::ZERO;
    for k in 0..N_LAMBDA {
        expect += l[k] / wl.pdf[k] * rgb_bar(wl.lambda[k]);
    }
    expect *= CIE_Y_NORMALIZATION / N_LAMBDA as f32;
    let got = sample_rgb(&wl, l);
    assert!(
        (got - expect).abs().max_element() < 1e-6 * expect.abs().max_element(),
        "{got} {expect}"
    );

    // Terminated lanes contribute nothing, even when their radiance is garbage.
    wl.terminate_secondary();
    let l = SampledSpectrum::cyclic([0.3, f32::NAN, f32::INFINITY, 1e30]);
    let got = sample_rgb(&wl, l);
    let expect = CIE_Y_NORMALIZATION / N_LAMBDA as f32 * 0.3 / wl.pdf[0] * rgb_bar(wl.lambda[0]);
    assert!((got - expect).abs().max_element() < 1e-6 * expect.abs().max_element());
}

#[test]
fn nonfinite_samples_are_dropped_and_counted() {
    let mut f = film(2, 1, Filter::Box, 4);
    let wl = SampledWavelengths::sample_visible(0.2);
    add(
        &mut f,
        (0, 0),
        (0.5, 0.5),
        &wl,
        SampledSpectrum::cyclic([1.0, f32::NAN, 1.0, 1.0]),
    );
    add(
        &mut f,
        (0, 0),
        (0.5, 0.5),
        &wl,
        SampledSpectrum::cyclic([f32::INFINITY, 1.0, 1.0, 1.0]),
    );
    add(&mut f, (1, 0), (1.5, 0.5), &wl, SampledSpectrum::splat(1.0));
    assert_eq!(f.nonfinite_count(), 2);
    assert_eq!(f.sample_count(), 1);
    assert_eq!(f.weight_sum(0, 0), 0.0);
    assert_eq!(f.pixel_rgb(0, 0), Vec3::ZERO);
    assert!(f.pixel_rgb(1, 0).is_finite());
}

#[test]
fn box_filter_puts_a_sample_only_into_its_pixel() {
    let mut f = film(5, 5, Filter::Box, 0);
    let wl = SampledWavelengths::sample_visible(0.5);
    // The continuous position is ignored, as Mitsuba's box image block does: even one on the
    // pixel's edge (or, by mistake, outside it) lands in the integer pixel it was generated in.
    add(
        &mut f,
        (2, 3),
        (2.999, 3.0),
        &wl,
        SampledSpectrum::splat(1.0),
    );
    add(
        &mut f,
        (2, 3),
        (7.0, -1.0),
        &wl,
        SampledSpectrum::splat(1.0),
    );
    for y in 0..5 {
        for x in 0..5 {
            let expect = if (x, y) == (2, 3) { 2.0 } else { 0.0 };
            assert_eq!(f.weight_sum(x, y), expect, "({x}, {y})");
        }
    }
}

#[test]
fn gaussian_weights_are_relative_to_pixel_centres() {
    let g = Filter::MITSUBA_DEFAULT;
    let wl = SampledWavelengths::sample_visible(0.5);
    let one = SampledSpectrum::splat(1.0);
    // A sample exactly at the centre of pixel (5, 5).
    let mut f = film(11, 11, g, 0);
    add(&mut f, (5, 5), (5.5, 5.5), &wl, one);
    let w0 = f.weight_sum(5, 5);
    assert!((f.weight_sum(6, 5) / w0 - 0.135).abs() < 1e-3);
    assert!((f.weight_sum(5, 4) / w0 - 0.135).abs() < 1e-3);
    assert!((f.weight_sum(6, 6) / w0 - 0.135 * 0.135).abs() < 1e-3);
    assert!(f.weight_sum(7, 5) / w0 < 1e-6); // at the radius: ≈ 0
    assert_eq!(f.weight_sum(8, 5), 0.0);
    assert_eq!(f.weight_sum(2, 5), 0.0);
    // Half a pixel to the right: pixels 5 and 6 at distance 0.5 each.
    let mut h = film(11, 11, g, 0);
    add(&mut h, (5, 5), (6.0, 5.5), &wl, one);
    assert!((h.weight_sum(5, 5) / w0 - 0.606).abs() < 1e-3);
    assert_eq!(h.weight_sum(5, 5), h.weight_sum(6, 5));
    // Every reached pixel develops to the sample's own value.
    let v = f.pixel_rgb(5, 5);
    assert!((f.pixel_rgb(6, 6) - v).abs().max_element() < 1e-6);
}

#[test]
fn gaussian_tiles_reach_across_tile_borders() {
    let g = Filter::MITSUBA_DEFAULT;
    let wl = SampledWavelengths::sample_visible(0.5);
    let mut f = film(8, 8, g, 0);
    // A sample in tile [0,4)² at its right edge reaches pixels of the next tile.
    let mut t = f.tile(0, 0, 4, 4);
    t.add_sample(
        UVec2::new(3, 1),
        Vec2::new(3.9, 1.5),
        &wl,
        SampledSpectrum::splat(1.0),
    );
    f.merge_tile(t);
    let kern = |d: f32| g.eval_1d(d) as f64;
    for x in 0..8u32 {
        let expect = kern(x as f32 + 0.5 - 3.9) * kern(0.0);
        assert!((f.weight_sum(x, 1) - expect).abs() < 1e-7, "x={x}");
    }
    assert!(f.weight_sum(5, 1) > 0.0);
}

#[test]
fn variance_of_mean_is_the_unbiased_sample_variance_over_n() {
    let mut f = film(2, 1, Filter::Box, 0);
    let wl = SampledWavelengths::fixed([450.0, 550.0, 600.0, 650.0]);
    let values = [0.2f32, 1.7, 0.9, 3.1, 0.4];
    let mut rgbs = Vec::new();
    for &v in &values {
        let l = SampledSpectrum::cyclic([v, 0.5 * v, 1.0, v * v]);
        rgbs.push(sample_rgb(&wl, l).as_dvec3());
        add(&mut f, (0, 0), (0.5, 0.5), &wl, l);
    }
    add(&mut f, (1, 0), (1.5, 0.5), &wl, SampledSpectrum::splat(1.0));
    let n = values.len() as f64;
    let mean = rgbs.iter().sum::<glam::DVec3>() / n;
    let s2 = rgbs
        .iter()
        .map(|x| (*x - mean) * (*x - mean))
        .sum::<glam::DVec3>()
        / (n - 1.0);
    let var = f.variance_of_mean();
    for c in 0..3 {
        let expect = s2[c] / n;
        assert!(
            ((var[c][0] as f64) - expect).abs() <= 1e-5 * expect,
            "{c}: {} {expect}",
            var[c][0]
        );
    }
    // One sample: the variance is unknown.
    assert!(var[0][1].is_nan());

    // XYZ variance is M C Mᵀ: check Y against the per-sample luminance variance.
    let lum: Vec<f64> = rgbs.iter().map(|x| x.dot(LUMINANCE.as_dvec3())).collect();
    let lm = lum.iter().sum::<f64>() / n;
    let ly = lum.iter().map(|y| (y - lm) * (y - lm)).sum::<f64>() / (n - 1.0) / n;
    let vy = f.variance_of_mean_in(OutputColor::Xyz)[1][0] as f64;
    assert!((vy - ly).abs() <= 1e-5 * ly, "{vy} {ly}");
}

#[test]
fn xyz_output_is_the_matrix_times_rgb() {
    let mut f = film(1, 1, Filter::Box, 0);
    add(
        &mut f,
        (0, 0),
        (0.5, 0.5),
        &SampledWavelengths::sample_visible(0.7),
        SampledSpectrum::splat(2.0),
    );
    let rgb = f.pixel_rgb(0, 0);
    let [x, y, z] = f.color(OutputColor::Xyz);
    let e = SRGB_TO_XYZ * rgb;
    assert_eq!(Vec3::new(x[0], y[0], z[0]), e);
}

/// Renders `spp` random samples per pixel into `film` with the given tiling and thread count,
/// merging with `merge_tiles` after scrambling the tile order.
fn render_random(film: &mut Film, tile: u32, threads: usize, seed: u64, spp: u32) {
    use rayon::prelude::*;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let rects = film.tile_rects(tile);
    let f = &*film;
    let mut tiles: Vec<FilmTile> = pool.install(|| {
        rects
            .par_iter()
            .map(|r| {
                let mut t = f.tile(r.x0, r.y0, r.x1, r.y1);
                for y in r.y0..r.y1 {
                    for x in r.x0..r.x1 {
                        for s in 0..spp {
                            let mut rng = Rng::for_pixel_sample(
                                seed,
                                (y * f.options().width + x) as u64,
                                s as u64,
                            );
                            let off = rng.next_2d();
                            let wl = SampledWavelengths::sample_visible(rng.next_1d());
                            let a = 1.0 + (x as f32 * 0.3).sin();
                            let l = SampledSpectrum::from_fn(|k| {
                                a * (0.5 + rng.next_1d()) * (1.0 + k as f32 * 0.1)
                            });
                            t.add_sample(
                                UVec2::new(x, y),
                                Vec2::new(x as f32 + off.x, y as f32 + off.y),
                                &wl,
                                l,
                            );
                        }
                    }
                }
                t
            })
            .collect()
    });
    // The order in which tiles come back must not matter.
    tiles.reverse();
    let third = tiles.len() / 3;
    tiles.rotate_left(third);
    film.merge_tiles(tiles);
}

#[test]
fn tile_merging_is_deterministic_across_thread_counts() {
    for filter in [Filter::Box, Filter::MITSUBA_DEFAULT] {
        let mut a = film(37, 23, filter, 8);
        let mut b = film(37, 23, filter, 8);
        render_random(&mut a, 8, 1, 7, 3);
        render_random(&mut b, 8, 4, 7, 3);
        assert_eq!(a.sample_count(), 37 * 23 * 3);
        assert!(
            a.data
                .iter()
                .zip(&b.data)
                .all(|(x, y)| x.to_bits() == y.to_bits()),
            "{filter:?}"
        );
        let (ra, rb) = (a.rgb(), b.rgb());
        assert!(
            ra.iter()
                .zip(&rb)
                .all(|(x, y)| x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits()))
        );
    }
}

#[test]
fn crop_windows_assemble_the_full_film_exactly() {
    // Windows of a frame, rendered with the same samples as the full frame (tiles cut from its
    // grid, the filter's margin drawn too), hold the full film's sums bit for bit, count each
    // sample once, and merge into the full film.
    for filter in [Filter::Box, Filter::Gaussian { stddev: 1.5 }] {
        let options = FilmOptions {
            width: 37,
            height: 23,
            filter,
            spectral_bands: 3,
        };
        let mut full = Film::new(options);
        render_random(&mut full, 8, 2, 5, 2);
        let cuts = [
            (0, 13, 0, 9),
            (13, 37, 0, 9),
            (0, 37, 9, 10),
            (0, 20, 10, 23),
        ];
        let mut assembled = Film::new(options);
        for (x0, x1, y0, y1) in cuts.into_iter().chain([(20, 37, 10, 23)]) {
            let w = TileRect { x0, y0, x1, y1 };
            let mut part = Film::with_window(options, w);
            assert!(part.source_rect().contains_rect(&w));
            render_random(&mut part, 8, 3, 5, 2);
            assert_eq!(part.sample_count(), w.pixels() * 2, "{filter:?} {w:?}");
            for y in 0..w.height() {
                for x in 0..w.width() {
                    let (p, q) = (part.px(x, y), full.px(x + x0, y + y0));
                    assert!(
                        p.iter().zip(q).all(|(a, b)| a.to_bits() == b.to_bits()),
                        "{filter:?} window {w:?} pixel ({x}, {y})"
                    );
                }
            }
            assert!(assembled.can_merge(&part) && !part.can_merge(&assembled));
            assembled.merge_film(&part);
        }
        assert_eq!(assembled.sample_count(), full.sample_count());
        assert!(
            (assembled.data.iter().zip(&full.data)).all(|(a, b)| a.to_bits() == b.to_bits()),
            "{filter:?}"
        );
    }
}

#[test]
fn passes_add_up() {
    // Two passes merged into one film equal the two films merged.
    let mut both = film(9, 7, Filter::Box, 4);
    render_random(&mut both, 4, 2, 1, 2);
    render_random(&mut both, 4, 2, 2, 2);
    let mut p1 = film(9, 7, Filter::Box, 4);
    let mut p2 = film(9, 7, Filter::Box, 4);
    render_random(&mut p1, 4, 2, 1, 2);
    render_random(&mut p2, 4, 2, 2, 2);
    p1.merge_film(&p2);
    assert_eq!(p1.sample_count(), both.sample_count());
    // Box tiles do not overlap, so even the bits agree.
    assert!(
        p1.data
            .iter()
            .zip(&both.data)
            .all(|(x, y)| x.to_bits() == y.to_bits())
    );
    let v = p1.variance_of_mean();
    assert!(v[0].iter().all(|x| x.is_finite() && *x > 0.0));
}

#[test]
fn spectral_bands_estimate_the_band_average() {
    // A spectrum that is 2 below 500 nm and 1 above; 47 bands of 10 nm, stratified wavelengths.
    let bands = 47;
    let mut f = film(1, 1, Filter::Box, bands);
    let n = 20_000;
    let mut t = f.tile(0, 0, 1, 1);
    for i in 0..n {
        let mut wl = SampledWavelengths::sample_visible((i as f32 + 0.5) / n as f32);
        if i % 2 == 1 {
            wl.terminate_secondary(); // still unbiased with the hero lane alone
        }
        let l = SampledSpectrum::from_fn(|k| if wl.lambda[k] < 500.0 { 2.0 } else { 1.0 });
        t.add_sample(UVec2::ZERO, Vec2::splat(0.5), &wl, l);
    }
    f.merge_tile(t);
    let spec = f.spectral();
    assert_eq!(spec.len(), bands as usize);
    assert!((spec[0].0 - 365.0).abs() < 1e-4 && (spec[46].0 - 825.0).abs() < 1e-4);
    for (c, v) in &spec {
        let expect = if *c < 500.0 { 2.0 } else { 1.0 };
        // Half the samples carry a single lane: a few-% noise per 10 nm band.
        assert!((v[0] - expect).abs() < 0.05 * expect, "{c} nm: {}", v[0]);
    }
    let mean: f32 = spec.iter().map(|(_, v)| v[0]).sum::<f32>() / bands as f32;
    let exact = (14.0 * 2.0 + 33.0 * 1.0) / 47.0;
    assert!((mean - exact).abs() < 0.005, "{mean} {exact}");
}

#[test]
fn unit_spectrum_gives_mitsuba_equal_energy_white() {
    // docs/conventions.md §2.4: a unit spectrum gives sRGB = (1.20609, 0.94918, 0.91017),
    // XYZ = (1.00108, 1.00100, 1.00133). Stratified wavelengths make the estimate exact to ~1e-6.
    let mut f = film(1, 1, Filter::Box, 0);
    let n = 100_000;
    let mut t = f.tile(0, 0, 1, 1);
    for i in 0..n {
        let wl = SampledWavelengths::sample_visible((i as f32 + 0.5) / n as f32);
        t.add_sample(
            UVec2::ZERO,
            Vec2::splat(0.5),
            &wl,
            SampledSpectrum::splat(1.0),
        );
    }
    f.merge_tile(t);
    let rgb = f.pixel_rgb(0, 0);
    let [x, y, z] = f.color(OutputColor::Xyz);
    let xyz = Vec3::new(x[0], y[0], z[0]);
    assert!(
        (rgb - Vec3::new(1.20609, 0.94918, 0.91017))
            .abs()
            .max_element()
            < 2e-4,
        "rgb {rgb}"
    );
    assert!(
        (xyz - Vec3::new(1.00108, 1.00100, 1.00133))
            .abs()
            .max_element()
            < 2e-4,
        "xyz {xyz}"
    );
}

#[test]
fn spectral_channel_names_follow_fichet_2021() {
    assert_eq!(spectral_channel_name(365.0), "S0.365,000000nm");
    assert_eq!(spectral_channel_name(552.5), "S0.552,500000nm");
    assert_eq!(parse_spectral_channel_name("S0.365,000000nm"), Some(365.0));
    assert_eq!(parse_spectral_channel_name("S0.550nm"), Some(550.0));
    assert_eq!(parse_spectral_channel_name("S0.0,55um"), Some(550.0));
    assert!((parse_spectral_channel_name("S0.5,5e-7m").unwrap() - 550.0).abs() < 1e-3);
    assert!((parse_spectral_channel_name("S0.545,077THz").unwrap() - 550.0).abs() < 1e-2);
    for bad in [
        "S1.550nm",
        "R",
        "S0.550.0nm",
        "S0.nm",
        "S0.550",
        "S0.55,0,0nm",
        "var.R",
        "S0.1e+nm",
    ] {
        assert_eq!(parse_spectral_channel_name(bad), None, "{bad}");
    }
}

#[test]
fn exr_round_trip_keeps_channels_and_metadata() {
    let dir = temp_dir("exr-roundtrip");
    let mut f = film(13, 6, Filter::Box, 8);
    render_random(&mut f, 4, 2, 3, 4);
    let info = RenderInfo {
        spp: 4,
        seed: u64::MAX - 5,
        render_time_s: 1.25,
        scene_file: "scenes/cornell.json".into(),
        frame: None,
    };
    let mut metadata = info.metadata();
    metadata.push(("neumann.note".into(), MetaValue::F32(0.5)));
    let opts = ExrOptions {
        color: OutputColor::Rgb,
        spectral: true,
        variance: true,
        metadata,
        compression: ExrCompression::None,
    };
    let path = dir.join("out.exr");
    // Every compression is lossless: the same bits back, and the file says which it used.
    for c in [
        ExrCompression::Zip,
        ExrCompression::Piz,
        ExrCompression::None,
    ] {
        let opts = ExrOptions {
            compression: c,
            ..opts.clone()
        };
        f.write_exr(&path, &opts).unwrap();
        let img = read_exr(&path).unwrap();
        assert_eq!(img.compression, c);
        for (name, data) in &f.to_image(&opts).channels {
            let got = img.channel(name).unwrap();
            let same = got
                .iter()
                .zip(data)
                .all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(same && got.len() == data.len(), "{c:?} {name}");
        }
    }
    let img = read_exr(&path).unwrap();
    let expect = f.to_image(&opts);
    assert_eq!((img.width, img.height), (13, 6));
    assert_eq!(img.channels.len(), 3 + 3 + 8);
    for (name, data) in &expect.channels {
        let got = img.channel(name).unwrap_or_else(|| panic!("no {name}"));
        assert!(
            got.iter()
                .zip(data)
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "{name}"
        );
    }
    let [r, _, _] = img.rgb().unwrap();
    assert_eq!(r, f.rgb()[0].as_slice());
    assert_eq!(
        img.variance_rgb().unwrap()[2],
        f.variance_of_mean()[2].as_slice()
    );
    let spec = img.spectral();
    assert_eq!(spec.len(), 8);
    assert!(spec.windows(2).all(|w| w[0].0 < w[1].0));
    assert!((spec[0].0 - (360.0 + 470.0 / 16.0)).abs() < 1e-3);
    assert_eq!(spec[3].1, f.spectral()[3].1.as_slice());

    let meta = |k: &str| img.meta(k).unwrap_or_else(|| panic!("no {k}")).clone();
    assert_eq!(meta("neumann.spp"), MetaValue::I32(4));
    assert_eq!(
        meta("neumann.seed"),
        MetaValue::Text((u64::MAX - 5).to_string())
    );
    assert_eq!(meta("neumann.renderTime"), MetaValue::F64(1.25));
    assert_eq!(
        meta("neumann.sceneFile").as_str(),
        Some("scenes/cornell.json")
    );
    assert_eq!(meta("neumann.version").as_str(), Some(VERSION));
    assert_eq!(meta("neumann.note"), MetaValue::F32(0.5));
    assert_eq!(meta("spectralLayoutVersion").as_str(), Some("1.0"));
    assert_eq!(meta("emissiveUnits").as_str(), Some("W.m^-2.sr^-1"));
    assert!(meta("software").as_str().unwrap().starts_with("neumann"));

    // XYZ output without extras.
    let p2 = dir.join("xyz.exr");
    f.write_exr(
        &p2,
        &ExrOptions {
            color: OutputColor::Xyz,
            ..Default::default()
        },
    )
    .unwrap();
    let img = read_exr(&p2).unwrap();
    assert_eq!(img.channel_names(), vec!["X", "Y", "Z"]);
    assert!(img.meta("spectralLayoutVersion").is_none());
    assert_eq!(
        img.channel("Y").unwrap(),
        f.color(OutputColor::Xyz)[1].as_slice()
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn reads_half_float_piz_files_like_mitsubas() {
    use exr::prelude::*;
    let dir = temp_dir("exr-half");
    let path = dir.join("mitsuba.exr");
    let (w, h) = (5usize, 3usize);
    let vals: Vec<f32> = (0..w * h).map(|i| i as f32 * 0.25).collect();
    let ch = |n: &str, s: f32| {
        AnyChannel::new(
            n,
            FlatSamples::F16(vals.iter().map(|v| f16::from_f32(v * s)).collect()),
        )
    };
    let layer = Layer::new(
        (w, h),
        LayerAttributes::default(),
        Encoding {
            compression: Compression::PIZ,
            blocks: Blocks::ScanLines,
            line_order: LineOrder::Increasing,
        },
        AnyChannels::sort(SmallVec::from_vec(vec![
            ch("R", 1.0),
            ch("G", 2.0),
            ch("B", 0.5),
        ])),
    );
    exr::prelude::Image::from_layer(layer)
        .write()
        .to_file(&path)
        .unwrap();
    let img = read_exr(&path).unwrap();
    let [r, g, b] = img.rgb().unwrap();
    assert_eq!(r, vals.as_slice());
    assert_eq!(g[5], 2.5);
    assert_eq!(b[14], 1.75);
    std::fs::remove_dir_all(&dir).unwrap();
}

fn dir_entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn failed_writes_leave_the_existing_file_intact() {
    let dir = temp_dir("atomic");
    let path = dir.join("image.exr");
    std::fs::write(&path, b"previous render").unwrap();

    // Invalid dimensions.
    let e = Image::new(0, 4).write_exr(&path).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("image.exr") && !msg.contains('\n'), "{msg}");
    // Mismatched channel length.
    let mut bad = Image::new(2, 2);
    bad.push_channel("R", vec![0.0; 3]);
    assert!(bad.write_exr(&path).is_err());
    // A reserved attribute name.
    let mut bad = Image::new(1, 1);
    bad.push_channel("R", vec![0.0]);
    bad.set_meta("channels", MetaValue::I32(1));
    assert!(bad.write_exr(&path).is_err());
    // A failure in the middle of writing the data.
    let e = atomic::write_atomic(&path, |w| {
        use std::io::Write;
        w.write_all(b"half a file").map_err(|e| e.to_string())?;
        Err("disk full".into())
    })
    .unwrap_err();
    assert!(e.to_string().contains("disk full"));
    // PNG of a film written into a directory that does not exist.
    let f = film(2, 2, Filter::Box, 0);
    let e = f
        .write_png(dir.join("missing").join("x.png"), 1.0)
        .unwrap_err();
    assert!(e.to_string().contains("x.png"), "{e}");

    assert_eq!(std::fs::read(&path).unwrap(), b"previous render");
    assert_eq!(
        dir_entries(&dir),
        vec!["image.exr"],
        "no temporary file may remain"
    );

    // An unwritable directory (meaningless as root, who may write anyway).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let ro = dir.join("ro");
        std::fs::create_dir(&ro).unwrap();
        let target = ro.join("image.exr");
        std::fs::write(&target, b"old").unwrap();
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
        let probe = ro.join("probe");
        if std::fs::write(&probe, b"").is_err() {
            assert!(f.write_exr(&target, &ExrOptions::default()).is_err());
            assert_eq!(std::fs::read(&target).unwrap(), b"old");
            assert_eq!(dir_entries(&ro), vec!["image.exr"]);
        }
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
    }

    // And a successful write replaces the file.
    f.write_exr(&path, &ExrOptions::default()).unwrap();
    assert_eq!(read_exr(&path).unwrap().width, 2);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn png_preview_is_srgb_encoded_with_exposure() {
    let dir = temp_dir("png");
    let mut img = Image::new(3, 1);
    img.push_channel("R", vec![0.5, 0.25, 2.0]);
    img.push_channel("G", vec![0.0, 0.0031308, -1.0]);
    img.push_channel("B", vec![1.0, f32::NAN, 0.5]);
    let path = dir.join("p.png");
    img.write_png(&path, 2.0).unwrap();
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (3, 1));
    // 0.5·2 = 1 → 255; 0.25·2 = 0.5 → 188; 0.0062616 → 0.0724 → 18; clamped; NaN → 0.
    assert_eq!(&buf[..9], &[255, 0, 255, 188, 18, 0, 255, 0, 255]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn downscaling_averages_over_each_footprint() {
    // 4 → 2: pairs; 3 → 2: cells of 1.5 input pixels, the middle one shared half and half.
    let mut img = Image::new(4, 3);
    img.push_channel("R", (0..12).map(|i| i as f32).collect());
    img.set_meta("neumann.frame", MetaValue::I32(3));
    let d = img.downscaled(2, 2);
    assert_eq!((d.width, d.height), (2, 2));
    let r = d.channel("R").unwrap();
    // Row footprints [0, 1.5) and [1.5, 3): rows 0 + ½ row 1, ½ row 1 + row 2, over 1.5.
    let row = |y: f32, x0: f32| 4.0 * y + x0 + 0.5;
    let expect = [
        (row(0.0, 0.0) + 0.5 * row(1.0, 0.0)) / 1.5,
        (row(0.0, 2.0) + 0.5 * row(1.0, 2.0)) / 1.5,
        (0.5 * row(1.0, 0.0) + row(2.0, 0.0)) / 1.5,
        (0.5 * row(1.0, 2.0) + row(2.0, 2.0)) / 1.5,
    ];
    for (a, b) in r.iter().zip(expect) {
        assert!((a - b).abs() < 1e-5, "{r:?} vs {expect:?}");
    }
    assert_eq!(d.meta("neumann.frame"), Some(&MetaValue::I32(3)));
    // The same size is the identity; the mean of the whole image is kept at any size.
    assert_eq!(img.downscaled(4, 3).channel("R"), img.channel("R"));
    let one = img.downscaled(1, 1);
    assert!((one.channel("R").unwrap()[0] - 5.5).abs() < 1e-5);
}

#[test]
fn apng_frames_and_delay_round_trip() {
    assert_eq!(png_io::frame_delay(24.0), Ok((1, 24)));
    assert_eq!(png_io::frame_delay(23.976), Ok((417, 10_000)));
    assert!(png_io::frame_delay(0.0).is_err() && png_io::frame_delay(0.01).is_err());
    let dir = temp_dir("apng");
    let path = dir.join("a.png");
    let frames: Vec<Vec<u8>> = (0..3u8).map(|i| vec![i * 40; 2 * 2 * 3]).collect();
    png_io::write_apng(&path, 2, 2, &frames, 12.0).unwrap();
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
    let mut reader = dec.read_info().unwrap();
    let actl = reader.info().animation_control.unwrap();
    assert_eq!((actl.num_frames, actl.num_plays), (3, 0));
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    for f in &frames {
        reader.next_frame(&mut buf).unwrap();
        let fc = reader.info().frame_control.unwrap();
        assert_eq!((fc.delay_num, fc.delay_den), (1, 12));
        assert_eq!(&buf[..12], &f[..]);
    }
    // A frame of the wrong size writes nothing.
    let bad = [vec![0u8; 12], vec![0u8; 11]];
    let e = png_io::write_apng(&dir.join("b.png"), 2, 2, &bad, 12.0).unwrap_err();
    assert!(e.to_string().contains("frame 1"), "{e}");
    assert_eq!(dir_entries(&dir), vec!["a.png"]);
    std::fs::remove_dir_all(&dir).unwrap();
}
