//! The canonical description: defaults filled in, presets and references resolved, transforms
//! equal to the builder's, and nothing accepted that a build refuses.

use super::{Builder, build, canonical};
use crate::bsdf::ior;
use crate::camera;
use crate::scene::desc::*;
use crate::scene::{SceneError, parse_str};
use crate::spectrum::Spectrum;
use std::path::Path;

const FILE: &str = "c.json";

fn desc(json: &str) -> SceneDesc {
    parse_str(json, Path::new(FILE)).unwrap_or_else(|e| panic!("{e}"))
}

fn canon(json: &str) -> SceneDesc {
    canonical(&desc(json), Path::new(FILE), Path::new(".")).unwrap_or_else(|e| panic!("{e}"))
}

/// A scene with these shapes (and BSDF table), a default sensor and no emitters.
fn with_shapes(bsdfs: &str, shapes: &str) -> String {
    format!(
        r#"{{ "sensor": {{ "type": "perspective", "film": {{ "width": 8, "height": 6 }} }},
            "bsdfs": {{ {bsdfs} }}, "shapes": [{shapes}] }}"#
    )
}

fn shape_bsdf(d: &SceneDesc, i: usize) -> &BsdfDesc {
    match d.shapes[i]
        .common
        .bsdf
        .as_ref()
        .expect("a canonical shape has a bsdf")
    {
        BsdfRef::Inline(b) => b,
        BsdfRef::Id(id) => &d.bsdfs[id],
    }
}

fn rows(d: &ToWorldDesc) -> [[f32; 4]; 4] {
    match d {
        ToWorldDesc::Static(ops) => chain_rows(ops),
        other => panic!("not static: {other:?}"),
    }
}

fn chain_rows(ops: &[TransformOp]) -> [[f32; 4]; 4] {
    match ops {
        [TransformOp::Matrix(MatrixDesc::Rows(r))] => *r,
        other => panic!("not one row-major matrix: {other:?}"),
    }
}

fn table(s: &Spectrum) -> Vec<[f32; 2]> {
    match s {
        Spectrum::Piecewise(p) => p
            .lambda()
            .iter()
            .zip(p.values())
            .map(|(l, v)| [*l, *v])
            .collect(),
        other => panic!("not a table: {other:?}"),
    }
}

const IDENTITY: [[f32; 4]; 4] = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
    [0.0, 0.0, 0.0, 1.0],
];

#[test]
fn defaults_are_filled_in() {
    let c = canon(&with_shapes(
        "",
        r#"{ "type": "sphere" },
           { "type": "rectangle", "emitter": { "type": "area" } },
           { "type": "disk", "bsdf": { "type": "roughconductor" } },
           { "type": "cube", "bsdf": { "type": "dielectric" } }"#,
    ));
    let IntegratorDesc::Path(p) = &c.integrator;
    assert_eq!((p.max_depth, p.rr_depth, p.hide_emitters), (-1, 5, false));
    assert_eq!(p.strategy, StrategyDesc::Mis);
    let SensorDesc::Perspective(s) = &c.sensor else {
        panic!("{:?}", c.sensor)
    };
    // No fov: Mitsuba's 50 mm focal length, a diagonal field of view.
    assert_eq!(s.fov, Some(camera::focal_length_to_diagonal_fov(50.0)));
    assert_eq!(
        (s.fov_axis, s.focal_length.as_deref()),
        (FovAxis::Diagonal, None)
    );
    assert_eq!((s.near_clip, s.far_clip), (0.01, 1e4));
    assert_eq!((s.aperture_radius, s.focus_distance), (None, None));
    assert_eq!(rows(&s.to_world), IDENTITY);
    assert!(matches!(s.film.rfilter, FilterDesc::Box(_)));
    assert_eq!((s.sampler.sample_count, s.sampler.seed), (4, 0));

    let sphere = &c.shapes[0];
    assert!(
        matches!(&sphere.kind, ShapeKindDesc::Sphere(s) if s.center == [0.0; 3] && s.radius == 1.0)
    );
    assert_eq!(rows(&sphere.common.to_world), IDENTITY);
    assert!(!sphere.common.flip_normals && sphere.common.emitter.is_none());
    // The default BSDF: diffuse 0.5, or black under an emitter (Mitsuba's defaults).
    let reflectance = |i| match shape_bsdf(&c, i) {
        BsdfDesc::Diffuse(d) => d.reflectance.as_spectrum().cloned(),
        other => panic!("{other:?}"),
    };
    assert_eq!(reflectance(0), Some(SpectrumDesc::Value(0.5)));
    assert_eq!(reflectance(1), Some(SpectrumDesc::Value(0.0)));
    let e = c.shapes[1].common.emitter.as_ref().unwrap();
    assert_eq!(e.radiance, SpectrumDesc::Value(1.0));
    match shape_bsdf(&c, 2) {
        BsdfDesc::Roughconductor(b) => {
            assert_eq!(
                (b.alpha, b.alpha_u, b.alpha_v),
                (None, Some(0.1), Some(0.1))
            );
            assert_eq!(
                (b.distribution, b.sample_visible),
                (DistributionDesc::Beckmann, true)
            );
            // No material: the perfect mirror, η = 0, k = 1.
            assert_eq!(b.material, None);
            assert_eq!(b.eta, Some(SpectrumDesc::Value(0.0)));
            assert_eq!(b.k, Some(SpectrumDesc::Value(1.0)));
            assert_eq!(
                b.specular_reflectance.as_spectrum(),
                Some(&SpectrumDesc::Value(1.0))
            );
        }
        other => panic!("{other:?}"),
    }
    match shape_bsdf(&c, 3) {
        BsdfDesc::Dielectric(b) => {
            // Mitsuba's defaults, bk7 in air, as numbers.
            assert_eq!(b.int_ior, IorDesc::Value(1.5046));
            assert_eq!(b.ext_ior, IorDesc::Value(1.000277));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_thin_lens_focuses_at_the_far_clip_by_default() {
    let c = canon(
        r#"{ "sensor": { "type": "thinlens", "fov": 30, "fov_axis": "y", "aperture_radius": 0.1,
                         "far_clip": 50, "film": { "width": 8, "height": 6 } } }"#,
    );
    let SensorDesc::Thinlens(s) = &c.sensor else {
        panic!("{:?}", c.sensor)
    };
    assert_eq!((s.fov, s.fov_axis), (Some(30.0), FovAxis::Y));
    assert_eq!(
        (s.aperture_radius, s.focus_distance),
        (Some(0.1), Some(50.0))
    );
}

#[test]
fn presets_are_resolved() {
    let c = canon(&with_shapes(
        "",
        r#"{ "type": "sphere", "bsdf": { "type": "conductor", "material": "Au" } },
           { "type": "sphere", "bsdf": { "type": "roughdielectric", "alpha_u": 0.1, "alpha_v": 0.2,
                                         "int_ior": "Diamond", "ext_ior": "water" } },
           { "type": "sphere", "bsdf": { "type": "dielectric", "int_ior": { "type": "sellmeier", "material": "SF11" } } },
           { "type": "sphere", "bsdf": { "type": "conductor", "k": { "type": "spectrum", "value": 2 } } }"#,
    ));
    let (eta, k) = ior::conductor_preset("Au").unwrap();
    match shape_bsdf(&c, 0) {
        BsdfDesc::Conductor(b) => {
            assert_eq!(b.material, None);
            assert_eq!(b.eta, Some(SpectrumDesc::Tabulated(table(&eta))));
            assert_eq!(b.k, Some(SpectrumDesc::Tabulated(table(&k))));
        }
        other => panic!("{other:?}"),
    }
    match shape_bsdf(&c, 1) {
        BsdfDesc::Roughdielectric(b) => {
            assert_eq!(
                (b.alpha, b.alpha_u, b.alpha_v),
                (None, Some(0.1), Some(0.2))
            );
            assert_eq!(b.int_ior, IorDesc::Value(2.419));
            assert_eq!(b.ext_ior, IorDesc::Value(1.333));
        }
        other => panic!("{other:?}"),
    }
    let Some(ior::Ior::Sellmeier { b: sb, c: sc }) = ior::sellmeier_preset("SF11") else {
        panic!("SF11 is a Sellmeier glass")
    };
    match shape_bsdf(&c, 2) {
        BsdfDesc::Dielectric(b) => assert_eq!(
            b.int_ior,
            IorDesc::Sellmeier(SellmeierDesc {
                kind: SellmeierTag::Sellmeier,
                b: Some(sb),
                c: Some(sc),
                material: None
            })
        ),
        other => panic!("{other:?}"),
    }
    // A given spectrum stays as written; the missing one gets the builder's default.
    match shape_bsdf(&c, 3) {
        BsdfDesc::Conductor(b) => {
            assert_eq!(b.eta, Some(SpectrumDesc::Value(0.0)));
            assert_eq!(b.k, Some(SpectrumDesc::Uniform(2.0)));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn spectra_are_inlined_and_bsdfs_stay_shared() {
    let json = r#"{ "sensor": { "type": "perspective", "fov": 40 },
        "spectra": { "warm": { "type": "blackbody", "temperature": 3000 }, "grey": 0.3, "unused": 2 },
        "bsdfs": { "matte": { "type": "diffuse", "reflectance": "grey" },
                   "spare": { "type": "conductor", "material": "none" } },
        "shapes": [ { "type": "cube", "bsdf": "matte", "emitter": { "type": "area", "radiance": "warm" } } ],
        "emitters": [ { "type": "point", "intensity": "warm" } ] }"#;
    let c = canon(json);
    assert!(c.spectra.is_empty());
    let warm = SpectrumDesc::Blackbody {
        temperature: 3000.0,
        scale: 1.0,
    };
    assert!(matches!(&c.shapes[0].common.bsdf, Some(BsdfRef::Id(id)) if id == "matte"));
    assert!(
        matches!(&c.bsdfs["matte"], BsdfDesc::Diffuse(d) if d.reflectance.as_spectrum() == Some(&SpectrumDesc::Value(0.3)))
    );
    assert!(c.bsdfs.contains_key("spare"));
    assert_eq!(c.shapes[0].common.emitter.as_ref().unwrap().radiance, warm);
    assert!(matches!(&c.emitters[0], EmitterDesc::Point(p) if p.intensity == warm));
}

#[test]
fn a_checkerboard_is_built_and_written_in_full() {
    use crate::bsdf::{Bsdf, Diffuse};
    use crate::texture::Texture;
    use glam::Vec2;
    let json = r#"{ "sensor": { "type": "perspective", "fov": 40 },
        "spectra": { "grey": 0.3 },
        "bsdfs": { "floor": { "type": "diffuse", "reflectance": { "type": "checkerboard",
                       "color1": "grey", "to_uv": [{ "scale": [4, 2, 1] }, { "translate": [0.5, 0, 0] }] } },
                   "metal": { "type": "conductor", "specular_reflectance": { "type": "checkerboard" } } },
        "shapes": [ { "type": "rectangle", "bsdf": "floor" }, { "type": "cube", "bsdf": "metal" } ] }"#;
    let d = desc(json);
    let scene = build(&d, Path::new(FILE), Path::new(".")).unwrap();
    let Bsdf::Diffuse(Diffuse {
        reflectance: Texture::Checkerboard(floor),
    }) = &scene.bsdfs[scene.shape_bsdf[0] as usize]
    else {
        panic!("{:?}", scene.bsdfs)
    };
    // Mitsuba's default color0 and the named color1; to_uv = S·T applied to (u, v, 0).
    assert_eq!(
        (&floor.color0, &floor.color1),
        (&Spectrum::Constant(0.4), &Spectrum::Constant(0.3))
    );
    let p = floor.to_uv.transform_point2(Vec2::new(0.25, 0.5));
    assert!((p - Vec2::new(3.0, 1.0)).abs().max_element() < 1e-6, "{p}");
    let Bsdf::Conductor(metal) = &scene.bsdfs[scene.shape_bsdf[1] as usize] else {
        panic!("{:?}", scene.bsdfs)
    };
    assert!(
        matches!(&metal.specular_reflectance, Texture::Checkerboard(c)
        if c.color0 == Spectrum::Constant(0.4) && c.color1 == Spectrum::Constant(0.2)
            && c.to_uv == glam::Affine2::IDENTITY)
    );

    // The canonical form: every field, the named spectrum inlined, to_uv as one matrix.
    let c = canon(json);
    let BsdfDesc::Diffuse(DiffuseDesc {
        reflectance: TextureDesc::Checkerboard(cb),
    }) = &c.bsdfs["floor"]
    else {
        panic!("{:?}", c.bsdfs["floor"])
    };
    assert_eq!(
        (&cb.color0, &cb.color1),
        (&SpectrumDesc::Value(0.4), &SpectrumDesc::Value(0.3))
    );
    assert_eq!(
        chain_rows(&cb.to_uv),
        [
            [4.0, 0.0, 0.0, 2.0],
            [0.0, 2.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0]
        ]
    );
    let BsdfDesc::Conductor(m) = &c.bsdfs["metal"] else {
        panic!("{:?}", c.bsdfs["metal"])
    };
    let TextureDesc::Checkerboard(mc) = &m.specular_reflectance else {
        panic!("{:?}", m.specular_reflectance)
    };
    assert_eq!(chain_rows(&mc.to_uv), IDENTITY);
    // It reads back as the same scene.
    let text = serde_json::to_string(&c).unwrap();
    let again = build(&desc(&text), Path::new(FILE), Path::new(".")).unwrap();
    assert_eq!(again.bsdfs, scene.bsdfs);
    assert_eq!(text, serde_json::to_string(&canon(&text)).unwrap());
}

#[test]
fn matrices_are_the_builders_transforms() {
    let chain = r#"[{ "translate": [1, 2, 3] }, { "rotate": { "axis": [0, 3, 4], "angle": 33 } },
                    { "scale": [1, 2, 3] }, { "matrix": [1, 0, 0, 0.5, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1] },
                    { "look_at": { "origin": [1, 0, 0], "target": [0, 0, 1], "up": [0, 1, 0] } }, { "scale": 0.5 }]"#;
    let json = format!(
        r#"{{ "sensor": {{ "type": "perspective", "fov": 40,
               "to_world": [{{ "look_at": {{ "origin": [0, 1, 5], "target": [0.2, 0, 0], "up": [0, 1, 0] }} }},
                            {{ "rotate": {{ "axis": [0, 0, 1], "angle": 10 }} }}] }},
             "shapes": [ {{ "type": "cube", "to_world": {chain} }} ] }}"#
    );
    let d = desc(&json);
    let c = canon(&json);
    let b = Builder::new(&d, Path::new(FILE), Path::new("."));
    let ToWorldDesc::Static(ops) = &d.shapes[0].common.to_world else {
        panic!("static")
    };
    let t = b.transform(ops, "t").unwrap();
    assert_eq!(
        rows(&c.shapes[0].common.to_world),
        t.m.transpose().to_cols_array_2d()
    );
    let scene = build(&d, Path::new(FILE), Path::new(".")).unwrap();
    assert_eq!(
        rows(&c.sensor.params().to_world),
        scene
            .camera
            .to_world
            .at(0.0)
            .m
            .transpose()
            .to_cols_array_2d()
    );
}

#[test]
fn mesh_paths_are_absolute() {
    let dir = std::env::temp_dir().join(format!("neumann-canonical-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    std::fs::write(
        dir.join("meshes/t.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    let d = desc(&with_shapes(
        "",
        r#"{ "type": "obj", "filename": "meshes/t.obj" }"#,
    ));
    let c = canonical(&d, Path::new(FILE), &dir).unwrap();
    let want = std::fs::canonicalize(dir.join("meshes/t.obj")).unwrap();
    match &c.shapes[0].kind {
        ShapeKindDesc::Obj(f) => {
            assert_eq!(Path::new(&f.filename), want);
            assert!(!f.face_normals && f.flip_tex_coords);
        }
        other => panic!("{other:?}"),
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_canonical_description_is_its_own_canonical_form() {
    let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    for entry in std::fs::read_dir(&scenes).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "json") {
            continue;
        }
        let d = parse_str(&std::fs::read_to_string(&path).unwrap(), &path).unwrap();
        let once = serde_json::to_string(&canonical(&d, &path, &scenes).unwrap()).unwrap();
        let again = parse_str(&once, &path).unwrap();
        let twice = serde_json::to_string(&canonical(&again, &path, &scenes).unwrap()).unwrap();
        assert_eq!(once, twice, "{}", path.display());
    }
}

#[test]
fn what_a_build_refuses_is_refused() {
    for (shapes, path) in [
        (
            r#"{ "type": "sphere", "bsdf": { "type": "roughconductor", "alpha": -1 } }"#,
            "shapes[0].bsdf.alpha",
        ),
        (r#"{ "type": "sphere", "bsdf": "nope" }"#, "shapes[0].bsdf"),
        (
            r#"{ "type": "sphere", "to_world": [{ "scale": [1, 2, 1] }] }"#,
            "shapes[0].to_world",
        ),
        (
            r#"{ "type": "obj", "filename": "absent.obj" }"#,
            "shapes[0].filename",
        ),
    ] {
        let d = desc(&with_shapes("", shapes));
        let (file, base) = (Path::new(FILE), Path::new("."));
        let built: SceneError = build(&d, file, base).err().expect("build refuses");
        let err = canonical(&d, file, base).unwrap_err();
        assert_eq!(err, built);
        assert_eq!(err.path, path);
    }
}
