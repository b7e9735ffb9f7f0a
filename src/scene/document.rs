//! The scene file as one JSON document, checked before it is read as a scene.
//!
//! serde reads a scene object by object, and what it does not see it cannot refuse: trailing
//! content after the scene object, a key stated twice in an object that is read through a JSON
//! map (shapes, BSDFs, spectra, transform keys: serde_json's map keeps the last), or a number
//! that becomes ±∞ or 0 when it is rounded to the 32-bit floats neumann computes in. One pass
//! over the whole text refuses all three wherever they are, naming the JSON path in the form the
//! typed reader uses (`shapes[2].bsdf.alpha`):
//!
//! * the text is exactly one JSON value, with nothing after it but whitespace;
//! * no object, at any depth, states a key twice (keys compared after unescaping);
//! * every number is representable as a finite `f32`: |x| ≤ 3.4028235e38, and a non-zero
//!   number does not round to 0 (|x| ≥ 1e-45). No field of a scene is wider than `f32` (the
//!   integers are `u32`, `u64` and `i64`, which the typed reader checks itself).
//!
//! A UTF-8 byte-order mark at the start is skipped ([`strip_bom`]).

use serde::de::{self, DeserializeSeed, MapAccess, SeqAccess, Visitor};
use std::cell::RefCell;
use std::collections::HashSet;
use std::fmt;

/// What is wrong with the document: the JSON path ("" for the whole file) and the reason.
#[derive(Debug, Clone, PartialEq)]
pub struct DocumentError {
    pub path: String,
    pub msg: String,
}

/// The text without a leading UTF-8 byte-order mark (editors on Windows write one).
pub fn strip_bom(text: &str) -> &str {
    text.strip_prefix('\u{feff}').unwrap_or(text)
}

/// Check that `text` is one JSON document with unique keys and `f32`-representable numbers.
pub fn check(text: &str) -> Result<(), DocumentError> {
    let found = RefCell::new(None);
    let mut de = serde_json::Deserializer::from_str(text);
    let result = Node {
        path: String::new(),
        found: &found,
    }
    .deserialize(&mut de)
    .and_then(|()| de.end());
    match result {
        Ok(()) => Ok(()),
        Err(e) => Err(found.into_inner().unwrap_or_else(|| DocumentError {
            path: String::new(),
            msg: syntax_message(&e),
        })),
    }
}

/// serde_json's message for a syntax error, with what it means for trailing content.
fn syntax_message(e: &serde_json::Error) -> String {
    let m = e.to_string();
    if m.starts_with("trailing characters") {
        format!("invalid JSON: content after the scene object ({m}); a scene file is one object")
    } else {
        format!("invalid JSON: {m}")
    }
}

/// One JSON value at `path`; the first problem found is stored in `found`.
struct Node<'a> {
    path: String,
    found: &'a RefCell<Option<DocumentError>>,
}

impl Node<'_> {
    fn fail<E: de::Error>(&self, path: String, msg: String) -> E {
        self.found
            .borrow_mut()
            .get_or_insert(DocumentError { path, msg });
        E::custom("refused")
    }

    fn number<E: de::Error>(&self, x: f64) -> Result<(), E> {
        let x_ = show(x);
        if x.abs() > f32::MAX as f64 {
            return Err(self.fail(
                self.path.clone(),
                format!(
                    "must be finite: {x_} is beyond the range of 32-bit floats (±3.4e38) and would read as {}",
                    if x > 0.0 { "inf" } else { "-inf" }
                ),
            ));
        }
        if x != 0.0 && (x as f32) == 0.0 {
            return Err(self.fail(
                self.path.clone(),
                format!(
                    "{x_} is too small for a 32-bit float (below 1.4e-45) and would read as 0; write 0 or a larger number"
                ),
            ));
        }
        Ok(())
    }
}

/// `x` as the file most likely wrote it: 7 significant digits, trailing zeros dropped (`1e-50`,
/// `-4.5e38`), since the parsed f64 may be an ulp off the literal.
fn show(x: f64) -> String {
    let s = format!("{x:.6e}");
    let (mantissa, exp) = s.split_once('e').expect("exponent");
    let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
    format!("{mantissa}e{exp}")
}

impl<'de> DeserializeSeed<'de> for Node<'_> {
    type Value = ();
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_any(self)
    }
}

impl Node<'_> {
    /// serde_json refuses a number beyond f64 (`1e400`) as a syntax error; name its path.
    fn out_of_range<E: de::Error>(&self, path: String, e: E) -> E {
        let m = e.to_string();
        if self.found.borrow().is_none() && m.starts_with("number out of range") {
            return self.fail(
                path,
                format!("must be finite: the number is beyond the range of floats ({m})"),
            );
        }
        e
    }
}

impl<'de> Visitor<'de> for Node<'_> {
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_bool<E>(self, _: bool) -> Result<(), E> {
        Ok(())
    }
    fn visit_i64<E>(self, _: i64) -> Result<(), E> {
        Ok(())
    }
    fn visit_u64<E>(self, _: u64) -> Result<(), E> {
        Ok(())
    }
    fn visit_f64<E: de::Error>(self, x: f64) -> Result<(), E> {
        self.number(x)
    }
    fn visit_str<E>(self, _: &str) -> Result<(), E> {
        Ok(())
    }
    fn visit_unit<E>(self) -> Result<(), E> {
        Ok(())
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut a: A) -> Result<(), A::Error> {
        let mut i = 0usize;
        loop {
            let path = format!("{}[{i}]", self.path);
            let node = Node {
                path: path.clone(),
                found: self.found,
            };
            match a.next_element_seed(node) {
                Ok(Some(())) => i += 1,
                Ok(None) => return Ok(()),
                Err(e) => return Err(self.out_of_range(path, e)),
            }
        }
    }

    fn visit_map<A: MapAccess<'de>>(self, mut a: A) -> Result<(), A::Error> {
        let mut seen = HashSet::new();
        while let Some(key) = a.next_key::<String>()? {
            let path = if self.path.is_empty() {
                key.clone()
            } else {
                format!("{}.{key}", self.path)
            };
            if !seen.insert(key.clone()) {
                return Err(self.fail(
                    path,
                    format!("duplicate key `{key}`: an object may state each key once"),
                ));
            }
            let node = Node {
                path: path.clone(),
                found: self.found,
            };
            a.next_value_seed(node)
                .map_err(|e| self.out_of_range(path, e))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> (String, String) {
        let e = check(text).unwrap_err();
        (e.path, e.msg)
    }

    #[test]
    fn one_document() {
        assert!(check("{\"a\": [1, 2, {\"b\": null}]}  \n").is_ok());
        let (p, m) = err("{\"a\": 1} {\"b\": 2}");
        assert_eq!(p, "");
        assert!(m.contains("content after the scene object"), "{m}");
        assert!(m.contains("line 1 column 10"), "{m}");
        assert!(err("{\"a\": 1}]").1.contains("content after"));
        assert!(err("{\"a\": ").1.starts_with("invalid JSON: EOF"));
    }

    #[test]
    fn duplicate_keys_at_any_depth() {
        assert_eq!(err("{\"a\": 1, \"a\": 2}").0, "a");
        let (p, m) =
            err("{\"shapes\": [{}, {\"bsdf\": {\"type\": \"x\", \"alpha\": 1, \"alpha\": 2}}]}");
        assert_eq!(p, "shapes[1].bsdf.alpha");
        assert_eq!(
            m,
            "duplicate key `alpha`: an object may state each key once"
        );
        // Keys are compared after unescaping.
        assert_eq!(err("{\"k\": {\"type\": 1, \"typ\\u0065\": 2}}").0, "k.type");
        // The same key in sibling objects is fine.
        assert!(check("[{\"a\": 1}, {\"a\": 2}]").is_ok());
    }

    #[test]
    fn numbers_must_fit_f32() {
        let (p, m) = err("{\"s\": [{\"radius\": 1e39}]}");
        assert_eq!(p, "s[0].radius");
        assert!(m.starts_with("must be finite: 1e39"), "{m}");
        assert!(err("[-3.5e38]").1.contains("-inf"));
        assert!(err("{\"x\": 1e-50}").1.starts_with("1e-50 is too small"));
        assert_eq!(show(-4.5e38), "-4.5e38");
        let (p, m) = err("{\"a\": [1, {\"b\": 1e400}]}");
        assert_eq!(p, "a[1].b");
        assert!(m.starts_with("must be finite: the number is beyond"), "{m}");
        assert_eq!(err("[0, -1e999]").0, "[1]");
        assert!(check("[3.4e38, -3.4e38, 1e-45, 0, -0, 0.0, 1e-38, 18446744073709551615]").is_ok());
    }

    #[test]
    fn bom() {
        assert_eq!(strip_bom("\u{feff}{}"), "{}");
        assert_eq!(strip_bom("{}"), "{}");
    }
}
