//! EXR reading and writing through the `exr` crate.
//!
//! **Writing**: every channel as float32, uncompressed by default or ZIP (16 scanlines) or PIZ
//! ([`ExrCompression`]) — each lossless and read by every OpenEXR implementation; header
//! attributes from [`Image::metadata`] (text, int, float, double); atomic replacement of the
//! target (see `atomic`).
//!
//! **Reading**: float32, float16 (Mitsuba's `film.write` default) or uint channels of the first
//! layer, any compression the crate supports (Mitsuba's `Bitmap.write` uses PIZ), converted to
//! `f32`.
//!
//! **Spectral channels** follow "An OpenEXR Layout for Spectral Images" (Fichet, Pacanowski &
//! Wilkie, JCGT 10(3), 2021) and its reference code (github.com/afichet/spectral-exr,
//! `EXRSpectralImage::getStokesChannelName`): an unpolarised emissive band is the channel
//! `S0.<value><unit>`, the value a decimal with a **comma** as separator (the reference writes
//! six decimals, `S0.365,000000nm`), the unit `m` or `Hz` with an SI prefix
//! (regex `^S([0-3])\.(\d*,?\d*([Ee][+-]?\d+)?)(Y|Z|E|P|T|G|M|k|h|da|d|c|m|u|n|p)?(m|Hz)$`).
//! Such a file must carry the string attributes `spectralLayoutVersion = "1.0"` and
//! `emissiveUnits = "W.m^-2.sr^-1"`, and should keep `R, G, B` for ordinary viewers; pbrt-v4's
//! spectral film writes the same two attributes. Our band values are band-averaged spectral
//! radiance (per nm), as pbrt-v4's are.

use super::atomic::write_atomic;
use super::{ExrCompression, FilmError, Image, MetaValue};
use exr::prelude::{
    AnyChannel, AnyChannels, AttributeValue, Encoding, FlatSamples, Layer, LayerAttributes,
    ReadChannels, ReadLayers, SmallVec, Text, WritableImage,
};
use std::path::Path;

/// Value of the `spectralLayoutVersion` attribute.
pub const SPECTRAL_LAYOUT_VERSION: &str = "1.0";
/// Value of the `emissiveUnits` attribute.
pub const EMISSIVE_UNITS: &str = "W.m^-2.sr^-1";

/// The channel name of an unpolarised emissive band centred at `nm`, e.g. `S0.365,000000nm`.
pub fn spectral_channel_name(nm: f32) -> String {
    format!("S0.{}nm", format!("{nm:.6}").replace('.', ","))
}

/// The wavelength in nm of an `S0.` spectral channel name, or `None` if `name` is not one.
/// Accepts every unit of the layout (`nm`, `um`, `m`, `THz`, …; Hz converted with c).
pub fn parse_spectral_channel_name(name: &str) -> Option<f32> {
    let rest = name.strip_prefix("S0.")?;
    let (rest, hertz) = match rest.strip_suffix("Hz") {
        Some(r) => (r, true),
        None => (rest.strip_suffix('m')?, false),
    };
    const PREFIXES: [(&str, f64); 16] = [
        ("da", 1e1),
        ("Y", 1e24),
        ("Z", 1e21),
        ("E", 1e18),
        ("P", 1e15),
        ("T", 1e12),
        ("G", 1e9),
        ("M", 1e6),
        ("k", 1e3),
        ("h", 1e2),
        ("d", 1e-1),
        ("c", 1e-2),
        ("m", 1e-3),
        ("u", 1e-6),
        ("n", 1e-9),
        ("p", 1e-12),
    ];
    let (number, scale) = PREFIXES
        .iter()
        .find_map(|(p, s)| rest.strip_suffix(p).map(|r| (r, *s)))
        .unwrap_or((rest, 1.0));
    // `\d*,?\d*` then an optional exponent; no '.' (the layout's separator is the comma).
    let mantissa_end = number.find(['e', 'E']).unwrap_or(number.len());
    let (mantissa, exponent) = number.split_at(mantissa_end);
    let well_formed = mantissa.chars().any(|c| c.is_ascii_digit())
        && mantissa.chars().all(|c| c.is_ascii_digit() || c == ',')
        && mantissa.matches(',').count() <= 1
        && (exponent.is_empty() || {
            let e = exponent[1..]
                .strip_prefix(['+', '-'])
                .unwrap_or(&exponent[1..]);
            !e.is_empty() && e.chars().all(|c| c.is_ascii_digit())
        });
    if !well_formed {
        return None;
    }
    let v: f64 = number.replace(',', ".").parse().ok()?;
    let si = v * scale;
    let nm = if hertz {
        299_792_458.0 / si * 1e9
    } else {
        si * 1e9
    };
    (nm.is_finite() && nm > 0.0).then_some(nm as f32)
}

/// Header attributes the exr crate manages itself; user metadata must not shadow them.
const RESERVED: [&str; 45] = [
    "tiles",
    "name",
    "type",
    "version",
    "chunkCount",
    "maxSamplesPerPixel",
    "channels",
    "compression",
    "dataWindow",
    "displayWindow",
    "lineOrder",
    "pixelAspectRatio",
    "screenWindowCenter",
    "screenWindowWidth",
    "whiteLuminance",
    "adoptedNeutral",
    "renderingTransform",
    "lookModTransform",
    "xDensity",
    "capDate",
    "utcOffset",
    "longitude",
    "latitude",
    "altitude",
    "focus",
    "expTime",
    "aperture",
    "isoSpeed",
    "envmap",
    "keyCode",
    "timeCode",
    "wrapmodes",
    "framesPerSecond",
    "multiView",
    "worldToCamera",
    "worldToNDC",
    "deepImageState",
    "originalDataWindow",
    "dwaCompressionLevel",
    "preview",
    "view",
    "chromaticities",
    "near",
    "far",
    "fieldOfViewHorizontal",
];

fn text(s: &str, what: &str) -> Result<Text, String> {
    if s.is_empty() {
        return Err(format!("empty {what}"));
    }
    Text::new_or_none(s).ok_or_else(|| format!("{what} `{s}` is not Latin-1 text"))
}

pub(crate) fn write_image(path: &Path, img: &Image) -> Result<(), FilmError> {
    let err = |e: String| FilmError::write(path, e);
    let (w, h) = (img.width, img.height);
    if w == 0 || h == 0 {
        return Err(err(format!("invalid image size {w}×{h}")));
    }
    if w > i32::MAX as usize / 2 || h > i32::MAX as usize / 2 {
        return Err(err(format!("image size {w}×{h} too large for EXR")));
    }
    if img.channels.is_empty() {
        return Err(err("no channels".into()));
    }
    let mut channels: SmallVec<[AnyChannel<FlatSamples>; 4]> = SmallVec::new();
    for (i, (name, data)) in img.channels.iter().enumerate() {
        if data.len() != w * h {
            return Err(err(format!(
                "channel `{name}` has {} values, expected {w}×{h}",
                data.len()
            )));
        }
        if img.channels[..i].iter().any(|(n, _)| n == name) {
            return Err(err(format!("duplicate channel `{name}`")));
        }
        channels.push(AnyChannel::new(
            text(name, "channel name").map_err(err)?,
            FlatSamples::F32(data.clone()),
        ));
    }

    let mut attrs = LayerAttributes {
        software_name: Some(Text::from(format!("neumann {}", super::VERSION).as_str())),
        ..Default::default()
    };
    for (key, value) in &img.metadata {
        if RESERVED.contains(&key.as_str()) {
            return Err(err(format!(
                "metadata key `{key}` is a reserved EXR attribute"
            )));
        }
        let k = text(key, "attribute name").map_err(err)?;
        let v = match value {
            MetaValue::Text(s) => {
                // Attribute values are byte strings to OpenEXR: stored as UTF-8 (what OpenEXR's
                // tools and OpenImageIO read them as), so any text, a path in Cyrillic or CJK
                // included, can be written.
                let t = Text::from_slice_unchecked(s.as_bytes());
                match key.as_str() {
                    "software" => {
                        attrs.software_name = Some(t);
                        continue;
                    }
                    "owner" => {
                        attrs.owner = Some(t);
                        continue;
                    }
                    "comments" => {
                        attrs.comments = Some(t);
                        continue;
                    }
                    _ => AttributeValue::Text(t),
                }
            }
            MetaValue::I32(v) => AttributeValue::I32(*v),
            MetaValue::F32(v) => AttributeValue::F32(*v),
            MetaValue::F64(v) => AttributeValue::F64(*v),
            MetaValue::Other(_) => {
                return Err(err(format!("attribute `{key}` has a read-only type")));
            }
        };
        if matches!(key.as_str(), "software" | "owner" | "comments") {
            return Err(err(format!("attribute `{key}` must be text")));
        }
        attrs.other.insert(k, v);
    }

    let layer = Layer::new(
        (w, h),
        attrs,
        match img.compression {
            ExrCompression::None => Encoding::UNCOMPRESSED,
            ExrCompression::Zip => Encoding::SMALL_LOSSLESS,
            ExrCompression::Piz => Encoding {
                compression: exr::prelude::Compression::PIZ,
                ..Encoding::SMALL_LOSSLESS
            },
        },
        AnyChannels::sort(channels),
    );
    let image = exr::prelude::Image::from_layer(layer);
    write_atomic(path, |out| {
        image.write().to_buffered(out).map_err(|e| e.to_string())
    })
}

/// An attribute's text: UTF-8 if its bytes are, else Latin-1 (older writers).
fn decode_text(t: &Text) -> String {
    match std::str::from_utf8(t.bytes()) {
        Ok(s) => s.to_string(),
        Err(_) => t.bytes().iter().map(|&b| b as char).collect(),
    }
}

/// Reads the first layer of an EXR file into an [`Image`].
pub fn read_exr(path: impl AsRef<Path>) -> Result<Image, FilmError> {
    let path = path.as_ref();
    let err = |e: String| FilmError::read(path, e);
    let exr_img = exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .from_file(path)
        .map_err(|e| err(e.to_string()))?;
    let layer = exr_img
        .layer_data
        .first()
        .ok_or_else(|| err("the file has no layers".into()))?;
    let mut img = Image::new(layer.size.width(), layer.size.height());
    // The file's compression where it is one this writer offers (written back the same way).
    img.compression = match layer.encoding.compression {
        exr::prelude::Compression::ZIP16 => ExrCompression::Zip,
        exr::prelude::Compression::PIZ => ExrCompression::Piz,
        _ => ExrCompression::None,
    };
    for ch in &layer.channel_data.list {
        if ch.sampling != exr::prelude::Vec2(1, 1) {
            return Err(err(format!("channel `{}` is subsampled", ch.name)));
        }
        img.channels.push((
            ch.name.to_string(),
            ch.sample_data.values_as_f32().collect(),
        ));
    }
    let la = &layer.attributes;
    for (key, value) in [
        ("software", &la.software_name),
        ("owner", &la.owner),
        ("comments", &la.comments),
        ("capDate", &la.capture_date),
    ] {
        if let Some(v) = value {
            img.metadata
                .push((key.into(), MetaValue::Text(decode_text(v))));
        }
    }
    let mut other: Vec<(String, MetaValue)> = exr_img
        .attributes
        .other
        .iter()
        .chain(la.other.iter())
        .map(|(k, v)| {
            let v = match v {
                AttributeValue::Text(t) => MetaValue::Text(decode_text(t)),
                AttributeValue::I32(i) => MetaValue::I32(*i),
                AttributeValue::F32(f) => MetaValue::F32(*f),
                AttributeValue::F64(f) => MetaValue::F64(*f),
                other => MetaValue::Other(format!("{other:?}")),
            };
            (k.to_string(), v)
        })
        .collect();
    // HashMap order is arbitrary; sort for reproducible output.
    other.sort_by(|a, b| a.0.cmp(&b.0));
    img.metadata.extend(other);
    Ok(img)
}
