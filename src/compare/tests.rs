use super::*;
use crate::film::{ExrOptions, FilmOptions, Filter};
use crate::sampling::Rng;
use crate::spectrum::{SampledSpectrum, SampledWavelengths};
use glam::{UVec2, Vec2};

fn normal(rng: &mut Rng) -> f64 {
    let u1 = 1.0 - rng.next_1d() as f64; // (0, 1]
    let u2 = rng.next_1d() as f64;
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

fn truth(x: usize, y: usize, c: usize) -> f64 {
    (0.5 + 0.3 * (x as f64 * 0.2).sin() * (y as f64 * 0.15).cos()) * [1.0, 0.8, 0.6][c]
}

/// A synthetic estimate: per pixel and channel the mean of `spp` samples
/// `truth · scale · (1 + rel_sigma · N(0,1))` and the unbiased variance of that mean.
fn synthetic(seed: u64, w: usize, h: usize, spp: usize, rel_sigma: f64, scale: f64) -> Estimate {
    let mut rng = Rng::from_u64(seed);
    let mut channels: Vec<EstimateChannel> = ["R", "G", "B"]
        .iter()
        .map(|n| EstimateChannel {
            name: n.to_string(),
            mean: vec![0.0; w * h],
            variance: Some(vec![0.0; w * h]),
        })
        .collect();
    for y in 0..h {
        for x in 0..w {
            for (c, ch) in channels.iter_mut().enumerate() {
                let t = truth(x, y, c) * scale;
                let s: Vec<f64> = (0..spp)
                    .map(|_| t * (1.0 + rel_sigma * normal(&mut rng)))
                    .collect();
                let m = s.iter().sum::<f64>() / spp as f64;
                let v = s.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (spp as f64 - 1.0);
                ch.mean[y * w + x] = m as f32;
                ch.variance.as_mut().unwrap()[y * w + x] = (v / spp as f64) as f32;
            }
        }
    }
    Estimate {
        width: w,
        height: h,
        channels,
    }
}

fn small(mean: [f32; 4], var: Option<[f32; 4]>) -> Estimate {
    Estimate {
        width: 2,
        height: 2,
        channels: vec![EstimateChannel {
            name: "R".into(),
            mean: mean.to_vec(),
            variance: var.map(|v| v.to_vec()),
        }],
    }
}

fn opts_r() -> CompareOptions {
    CompareOptions {
        channels: vec!["R".into()],
        block_size: 1,
        ..Default::default()
    }
}

#[test]
fn independent_estimates_of_the_same_image_pass() {
    let mut ratios = Vec::new();
    for seed in 0..10u64 {
        let a = synthetic(2 * seed + 1, 64, 64, 16, 0.2, 1.0);
        let b = synthetic(2 * seed + 2, 64, 64, 16, 0.2, 1.0);
        let rep = compare(&a, &b, &CompareOptions::default()).unwrap();
        assert!(rep.pass, "seed {seed}:\n{rep}");
        for c in &rep.channels {
            assert_eq!(c.blocks_tested, 64);
            assert!(c.chi2_p > 1e-3 && c.max_z_p > 1e-3, "seed {seed}:\n{rep}");
            ratios.push(c.chi2 / c.blocks_tested as f64);
        }
    }
    // χ²/dof averages to 1 when the variances are right (σ of the average ≈ 0.03).
    let avg = ratios.iter().sum::<f64>() / ratios.len() as f64;
    assert!((avg - 1.0).abs() < 0.12, "mean χ²/dof = {avg}");
}

#[test]
fn a_one_percent_scale_error_fails() {
    let a = synthetic(11, 64, 64, 16, 0.02, 1.01);
    let b = synthetic(12, 64, 64, 16, 0.02, 1.0);
    let rep = compare(&a, &b, &CompareOptions::default()).unwrap();
    assert!(!rep.pass);
    for c in &rep.channels {
        assert!(c.chi2_p < 1e-6 && c.max_z_p < 1e-6, "{rep}");
        assert!((c.mean_rel_diff - 0.01).abs() < 1e-3);
        assert!(!c.pass && c.reasons.iter().any(|r| r.contains("χ²")));
    }
    assert!(rep.to_string().ends_with("verdict: FAIL"));

    // The block test has power below the mean tolerance too: 0.3 % with little noise.
    let a = synthetic(13, 64, 64, 16, 0.005, 1.003);
    let b = synthetic(14, 64, 64, 16, 0.005, 1.0);
    let rep = compare(&a, &b, &CompareOptions::default()).unwrap();
    for c in &rep.channels {
        assert!(c.mean_rel_diff.abs() < 0.005);
        assert!(c.chi2_p < 1e-6, "{rep}");
        assert!(!c.pass);
    }
}

#[test]
fn mean_relative_difference_and_rel_mse() {
    let var = Some([1.0; 4]);
    let rep = compare(
        &small([1.0, 2.0, 3.0, 4.5], var),
        &small([1.0, 2.0, 3.0, 4.0], var),
        &opts_r(),
    )
    .unwrap();
    let c = &rep.channels[0];
    assert!((c.mean_rel_diff - 0.05).abs() < 1e-12);
    assert!((c.mean_rel_diff_se - (8.0f64).sqrt() / 10.0).abs() < 1e-12);
    assert!((c.rel_mse - 0.25 / (16.0 + 0.01) / 4.0).abs() < 1e-9);
    assert!((c.mean_ours - 2.625).abs() < 1e-12 && (c.mean_ref - 2.5).abs() < 1e-12);
    assert!(!c.pass && c.reasons.iter().any(|r| r.contains("mean rel. diff")));

    // Σ ref = 0: equal sums are no difference, unequal ones an infinite one.
    let z = Some([0.0; 4]);
    let rep = compare(&small([0.0; 4], z), &small([0.0; 4], z), &opts_r()).unwrap();
    assert_eq!(rep.channels[0].mean_rel_diff, 0.0);
    assert!(rep.pass);
    let rep = compare(
        &small([0.0, 0.0, 0.0, 1e-3], z),
        &small([0.0; 4], z),
        &opts_r(),
    )
    .unwrap();
    assert_eq!(rep.channels[0].mean_rel_diff, f64::INFINITY);
    assert!(!rep.pass);
}

#[test]
fn zero_and_unknown_variance_blocks() {
    let z = Some([0.0; 4]);
    // Identical, noiseless: every block skipped, nothing to reject.
    let rep = compare(
        &small([1.0, 2.0, 3.0, 4.0], z),
        &small([1.0, 2.0, 3.0, 4.0], z),
        &opts_r(),
    )
    .unwrap();
    let c = &rep.channels[0];
    assert_eq!((c.blocks_tested, c.blocks_equal), (0, 4));
    assert_eq!((c.chi2_p, c.max_z_p), (1.0, 1.0));
    assert!(rep.pass);
    // One differing noiseless pixel: z = ∞, certain failure (even if the mean is close).
    let rep = compare(
        &small([1.0, 2.0, 3.0, 4.0001], z),
        &small([1.0, 2.0, 3.0, 4.0], z),
        &opts_r(),
    )
    .unwrap();
    let c = &rep.channels[0];
    assert_eq!((c.blocks_tested, c.blocks_equal), (1, 3));
    assert_eq!(c.max_abs_z, f64::INFINITY);
    assert_eq!((c.chi2_p, c.max_z_p), (0.0, 0.0));
    assert_eq!(c.max_z_block, (1, 1));
    assert!(!rep.pass);
    // Unknown variance (NaN: a single-sample pixel) is skipped and counted.
    let rep = compare(
        &small([1.0, 2.0, 3.0, 4.0], Some([0.1, 0.1, f32::NAN, 0.1])),
        &small([1.0, 2.1, 3.0, 4.0], Some([0.1; 4])),
        &opts_r(),
    )
    .unwrap();
    assert_eq!(
        (
            rep.channels[0].blocks_tested,
            rep.channels[0].blocks_unknown
        ),
        (3, 1)
    );
    assert!(
        rep.to_string()
            .contains("1 blocks with unknown variance skipped")
    );
    // Non-finite pixel values fail.
    let rep = compare(
        &small([1.0, f32::NAN, 3.0, 4.0], Some([0.1; 4])),
        &small([1.0, 2.0, 3.0, 4.0], Some([0.1; 4])),
        &opts_r(),
    )
    .unwrap();
    assert_eq!(rep.channels[0].nonfinite_ours, 1);
    assert!(!rep.pass);
}

#[test]
fn missing_variances() {
    // A converged reference without variance: ours' variance alone is used.
    let rep = compare(
        &small([1.0, 2.0, 3.0, 4.0], Some([0.1; 4])),
        &small([1.0, 2.1, 3.0, 4.0], None),
        &opts_r(),
    )
    .unwrap();
    assert!(!rep.channels[0].ref_has_variance);
    assert!(rep.to_string().contains("no variance for the reference"));
    // Neither side: no test is possible.
    let e = compare(&small([1.0; 4], None), &small([1.0; 4], None), &opts_r()).unwrap_err();
    assert!(e.to_string().contains("no variance"));
    // Size mismatch.
    let big = synthetic(1, 4, 4, 4, 0.1, 1.0);
    assert!(matches!(
        compare(&big, &small([1.0; 4], None), &opts_r()),
        Err(CompareError::SizeMismatch { .. })
    ));
}

/// A fake scene rendered through the film: radiance with a spectral shape, a spatial pattern and
/// an exponentially distributed (heavy-ish tailed) random factor per sample, like path tracing.
fn render_film(seed: u64, scale: f32, spp: u32) -> Film {
    let (w, h) = (32u32, 24u32);
    let mut film = Film::new(FilmOptions {
        width: w,
        height: h,
        filter: Filter::Box,
        spectral_bands: 0,
    });
    let mut tiles = Vec::new();
    for r in film.tile_rects(16) {
        let mut t = film.tile(r.x0, r.y0, r.x1, r.y1);
        for y in r.y0..r.y1 {
            for x in r.x0..r.x1 {
                let a =
                    scale * (0.3 + 0.7 * ((x as f32 * 0.3).sin() * (y as f32 * 0.2).cos()).abs());
                for s in 0..spp {
                    let mut rng = Rng::for_pixel_sample(seed, (y * w + x) as u64, s as u64);
                    let off = rng.next_2d();
                    let wl = SampledWavelengths::sample_visible(rng.next_1d());
                    let e = -(1.0 - rng.next_1d()).ln();
                    let l = SampledSpectrum::from_fn(|k| {
                        a * e * (1.0 + 0.5 * (wl.lambda[k] / 40.0).sin())
                    });
                    t.add_sample(
                        UVec2::new(x, y),
                        Vec2::new(x as f32, y as f32) + off,
                        &wl,
                        l,
                    );
                }
            }
        }
        tiles.push(t);
    }
    film.merge_tiles(tiles);
    film
}

#[test]
fn films_of_the_same_scene_pass_and_a_scaled_one_fails() {
    let a = Estimate::from_film(&render_film(1, 1.0, 64));
    let opts = CompareOptions::default();
    for seed in 2..6 {
        let b = Estimate::from_film(&render_film(seed, 1.0, 64));
        let rep = compare(&a, &b, &opts).unwrap();
        // The mean tolerance (0.5 %) is below this render's noise (±0.4 % per channel), so judge
        // the statistical tests here.
        for c in &rep.channels {
            assert!(c.chi2_p > 1e-3 && c.max_z_p > 1e-3, "seed {seed}:\n{rep}");
        }
    }
    // Per-block noise is ≈ 3 % here, so a 15 % error gives z ≈ 4.5 in every block.
    let b = Estimate::from_film(&render_film(7, 1.15, 64));
    let rep = compare(&b, &a, &opts).unwrap();
    assert!(
        !rep.pass && rep.channels.iter().all(|c| c.chi2_p < 1e-4),
        "{rep}"
    );
}

#[test]
fn compare_files_reads_variance_channels_or_files() {
    let dir = std::env::temp_dir().join(format!("neumann-compare-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let ours = render_film(1, 1.0, 32);
    let reference = render_film(2, 1.0, 32);
    let po = dir.join("ours.exr");
    ours.write_exr(
        &po,
        &ExrOptions {
            variance: true,
            ..Default::default()
        },
    )
    .unwrap();
    // The reference as Mitsuba's test suite keeps it: a mean file and a variance file, both R, G, B.
    let pr = dir.join("ref.exr");
    let pv = dir.join("ref_var.exr");
    reference.write_exr(&pr, &ExrOptions::default()).unwrap();
    let mut var = Image::new(32, 24);
    for (n, v) in ["R", "G", "B"].iter().zip(reference.variance_of_mean()) {
        var.push_channel(*n, v);
    }
    var.write_exr(&pv).unwrap();

    let opts = CompareOptions::default();
    let rep = compare_files(&po, None, &pr, Some(&pv), &opts).unwrap();
    let direct = compare(
        &Estimate::from_film(&ours),
        &Estimate::from_film(&reference),
        &opts,
    )
    .unwrap();
    assert_eq!(rep, direct);
    let text = rep.to_string();
    assert!(
        text.contains("\nR ") && text.contains("\nB ") && text.contains("verdict:"),
        "{text}"
    );

    // Missing things are named.
    let e = compare_files(&po, None, &pr, None, &opts).unwrap();
    assert!(!e.channels[0].ref_has_variance);
    let bad = CompareOptions {
        channels: vec!["A".into()],
        ..Default::default()
    };
    let e = compare_files(&po, None, &pr, Some(&pv), &bad).unwrap_err();
    assert!(
        e.to_string().contains("ours.exr") && e.to_string().contains("`A`"),
        "{e}"
    );
    let e = compare_files(&dir.join("nope.exr"), None, &pr, None, &opts).unwrap_err();
    assert!(e.to_string().contains("nope.exr"), "{e}");

    // The comparison picture: three panels, red where ours is brighter.
    let png_path = dir.join("cmp.png");
    let o = Estimate::from_film(&ours);
    let mut brighter = o.clone();
    for c in &mut brighter.channels {
        c.mean.iter_mut().for_each(|v| *v *= 1.5);
    }
    write_comparison_png(&png_path, &brighter, &o, &opts).unwrap();
    let dec = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(&png_path).unwrap(),
    ));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (3 * 32 + 8, 24));
    let stride = info.width as usize;
    let zpx = |buf: &[u8], x: usize, y: usize| {
        let i = (y * stride + 2 * (32 + 4) + x) * 3;
        [buf[i], buf[i + 1], buf[i + 2]]
    };
    assert_eq!(zpx(&buf, 5, 5), [180, 4, 38]);
    write_comparison_png(
        &png_path,
        &o,
        &o,
        &CompareOptions {
            zmap: ZMapMode::Pixels,
            ..Default::default()
        },
    )
    .unwrap();
    let mut reader = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(&png_path).unwrap(),
    ))
    .read_info()
    .unwrap();
    reader.next_frame(&mut buf).unwrap();
    assert_eq!(zpx(&buf, 5, 5), [255, 255, 255]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Replicates of an image whose pixels are correlated within a replicate, as a QMC sampler's:
/// each replicate is `truth · scale · (1 + σ_px·N + σ_blk·N_block)`, the second term shared by
/// the 4×4 pixels of a tile (an error that per-pixel variances know nothing of).
fn correlated_replicates(
    seed: u64,
    r: usize,
    (w, h): (usize, usize),
    (sigma_px, sigma_blk): (f64, f64),
    scale: f64,
) -> Vec<Estimate> {
    let mut rng = Rng::from_u64(seed);
    (0..r)
        .map(|_| {
            let tiles: Vec<f64> = (0..w.div_ceil(4) * h.div_ceil(4))
                .map(|_| normal(&mut rng))
                .collect();
            let channels = ["R", "G", "B"]
                .iter()
                .enumerate()
                .map(|(c, n)| EstimateChannel {
                    name: n.to_string(),
                    mean: (0..w * h)
                        .map(|i| {
                            let (x, y) = (i % w, i / w);
                            let tile = tiles[(y / 4) * w.div_ceil(4) + x / 4];
                            let e = sigma_px * normal(&mut rng) + sigma_blk * tile;
                            (truth(x, y, c) * scale * (1.0 + e)) as f32
                        })
                        .collect(),
                    variance: None,
                })
                .collect();
            Estimate {
                width: w,
                height: h,
                channels,
            }
        })
        .collect()
}

/// An exact reference: the truth, with zero variance.
fn exact(w: usize, h: usize) -> Estimate {
    Estimate {
        width: w,
        height: h,
        channels: ["R", "G", "B"]
            .iter()
            .enumerate()
            .map(|(c, n)| EstimateChannel {
                name: n.to_string(),
                mean: (0..w * h).map(|i| truth(i % w, i / w, c) as f32).collect(),
                variance: Some(vec![0.0; w * h]),
            })
            .collect(),
    }
}

#[test]
fn replicates_with_correlated_pixels_pass_where_per_pixel_variances_fail() {
    let (w, h) = (64, 64);
    let reference = exact(w, h);
    let mut ratios = Vec::new();
    for seed in 0..6 {
        let reps = correlated_replicates(100 + seed, 8, (w, h), (0.01, 0.02), 1.0);
        let (mean, rep) =
            compare_replicates(&reps, &reference, &CompareOptions::default()).unwrap();
        assert!(rep.pass, "seed {seed}:\n{rep}");
        ratios.extend(rep.channels.iter().map(|c| c.chi2 / c.blocks_tested as f64));
        // The same mean with its per-pixel variances ignores the shared error: it fails.
        let naive = compare(&mean, &reference, &CompareOptions::default()).unwrap();
        assert!(
            !naive.pass,
            "seed {seed}: per-pixel variances should miss the correlation"
        );
    }
    // With the t-to-z mapping, χ²/dof averages to 1 even from R = 8 (without it, to 7/5).
    let avg = ratios.iter().sum::<f64>() / ratios.len() as f64;
    assert!((avg - 1.0).abs() < 0.1, "mean χ²/dof = {avg}");
}

#[test]
fn replicates_one_percent_too_bright_fail() {
    let (w, h) = (64, 64);
    let reps = correlated_replicates(7, 8, (w, h), (0.005, 0.002), 1.01);
    let (_, rep) = compare_replicates(&reps, &exact(w, h), &CompareOptions::default()).unwrap();
    assert!(!rep.pass, "{rep}");
    for c in &rep.channels {
        assert!(c.chi2_p < 1e-6, "{rep}");
        assert!((c.mean_rel_diff - 0.01).abs() < 1e-3);
    }
    // One replicate has no spread.
    assert!(compare_replicates(&reps[..1], &exact(w, h), &CompareOptions::default()).is_err());
}

#[test]
fn replicate_block_tests_are_calibrated_with_few_replicates() {
    // At α = 0.05 the χ² test of R = 4 replicates (3 degrees of freedom per block variance)
    // rejects about 5 % of true images; treating t as normal would reject most of them.
    let (w, h) = (32, 32);
    let opts = CompareOptions {
        alpha: 0.05,
        max_mean_rel_diff: 1.0,
        ..Default::default()
    };
    let reference = exact(w, h);
    let trials = 200;
    let mut rejected = 0;
    for seed in 0..trials {
        let reps = correlated_replicates(1000 + seed, 4, (w, h), (0.02, 0.01), 1.0);
        let (_, rep) = compare_replicates(&reps, &reference, &opts).unwrap();
        rejected += rep.channels.iter().filter(|c| c.chi2_p <= 0.05).count();
    }
    // 600 tests (correlated across channels only through nothing: independent noise): the
    // binomial(600, 0.05) count is 30 ± 5.3.
    assert!(
        (12..=50).contains(&rejected),
        "{rejected} of {} rejected",
        3 * trials
    );
}
