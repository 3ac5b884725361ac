//! Parameters as one short line of text, e.g. for a file header, a database
//! column or a command line:
//!
//! ```text
//! symbols=32;step_theta_deg=60;step_r=0.004;...;tolerance_factor=4
//! ```
//!
//! [`Params::to_text`] writes every field, in declaration order, as `key=value`
//! pairs joined by `;`. Numbers use Rust's shortest round-trip formatting, so
//! `Params::from_text(&p.to_text()) == Ok(p)` exactly. [`Params::from_text`]
//! starts from [`Params::calibrated`] and applies the pairs it is given (white
//! space around keys and values and a trailing `;` are ignored); an unknown key,
//! a repeated key, a malformed value or a set that fails [`Params::validate`] is
//! an [`Error::InvalidParameter`] naming the key.

use crate::error::{Error, Result};
use crate::params::{Normalization, Params, Precision, Primitives, Scheme};
use std::str::FromStr;

type Get = fn(&Params) -> String;
type Set = fn(&mut Params, &str) -> std::result::Result<(), String>;

fn num<T: FromStr>(v: &str) -> std::result::Result<T, String> {
    v.parse()
        .map_err(|_| format!("{v:?} is not a number of the expected kind"))
}

fn pick<T: Copy>(v: &str, names: &[(&str, T)]) -> std::result::Result<T, String> {
    names
        .iter()
        .find(|(n, _)| *n == v)
        .map(|(_, t)| *t)
        .ok_or_else(|| {
            let known: Vec<&str> = names.iter().map(|(n, _)| *n).collect();
            format!("{v:?} is not one of {}", known.join(", "))
        })
}

fn name<T: PartialEq>(t: T, names: &[(&'static str, T)]) -> String {
    names
        .iter()
        .find(|(_, x)| *x == t)
        .map_or("?", |(n, _)| n)
        .to_string()
}

const NORMALIZATION: &[(&str, Normalization)] = &[
    ("edge_length", Normalization::EdgeLength),
    ("local_mean", Normalization::LocalMean),
];
const PRIMITIVES: &[(&str, Primitives)] = &[("2", Primitives::Two), ("3", Primitives::Three)];
const PRECISION: &[(&str, Precision)] = &[("f32", Precision::F32), ("f64", Precision::F64)];
const BOOL: &[(&str, bool)] = &[("true", true), ("false", false)];
const SCHEME: &[(&str, Scheme)] = &[("keyed", Scheme::Keyed), ("paper", Scheme::Paper)];

/// "f32", "f64" or "digits:N".
fn parse_precision(v: &str) -> std::result::Result<Precision, String> {
    if let Some(n) = v.strip_prefix("digits:") {
        return match n.parse::<u8>() {
            Ok(n) if (6..=17).contains(&n) => Ok(Precision::Digits(n)),
            _ => Err(format!("{v:?} is not digits:N with 6 <= N <= 17")),
        };
    }
    pick(v, PRECISION)
}

/// Every field of [`Params`], in declaration order: its key, how to write it
/// and how to read it. A test checks that the table covers every field.
const FIELDS: &[(&str, Get, Set)] = &[
    (
        "scheme",
        |p| name(p.scheme, SCHEME),
        |p, v| {
            p.scheme = pick(v, SCHEME)?;
            Ok(())
        },
    ),
    (
        "symbols",
        |p| p.symbols.to_string(),
        |p, v| {
            p.symbols = num(v)?;
            Ok(())
        },
    ),
    (
        "translation_budget",
        |p| p.translation_budget.to_string(),
        |p, v| {
            p.translation_budget = num(v)?;
            Ok(())
        },
    ),
    (
        "descriptor_step_deg",
        |p| p.descriptor_step_deg.to_string(),
        |p, v| {
            p.descriptor_step_deg = num(v)?;
            Ok(())
        },
    ),
    (
        "step_theta_deg",
        |p| p.step_theta_deg.to_string(),
        |p, v| {
            p.step_theta_deg = num(v)?;
            Ok(())
        },
    ),
    (
        "step_r",
        |p| p.step_r.to_string(),
        |p, v| {
            p.step_r = num(v)?;
            Ok(())
        },
    ),
    (
        "step_phi_deg",
        |p| p.step_phi_deg.to_string(),
        |p, v| {
            p.step_phi_deg = num(v)?;
            Ok(())
        },
    ),
    (
        "alpha_theta",
        |p| p.alpha_theta.to_string(),
        |p, v| {
            p.alpha_theta = num(v)?;
            Ok(())
        },
    ),
    (
        "alpha_r",
        |p| p.alpha_r.to_string(),
        |p, v| {
            p.alpha_r = num(v)?;
            Ok(())
        },
    ),
    (
        "alpha_phi",
        |p| p.alpha_phi.to_string(),
        |p, v| {
            p.alpha_phi = num(v)?;
            Ok(())
        },
    ),
    (
        "bins",
        |p| p.bins.to_string(),
        |p, v| {
            p.bins = num(v)?;
            Ok(())
        },
    ),
    (
        "gr_min",
        |p| p.gr_min.to_string(),
        |p, v| {
            p.gr_min = num(v)?;
            Ok(())
        },
    ),
    (
        "gr_max",
        |p| p.gr_max.to_string(),
        |p, v| {
            p.gr_max = num(v)?;
            Ok(())
        },
    ),
    (
        "normalization",
        |p| name(p.normalization, NORMALIZATION),
        |p, v| {
            p.normalization = pick(v, NORMALIZATION)?;
            Ok(())
        },
    ),
    (
        "r_floor",
        |p| p.r_floor.to_string(),
        |p, v| {
            p.r_floor = num(v)?;
            Ok(())
        },
    ),
    (
        "step_levels",
        |p| p.step_levels.to_string(),
        |p, v| {
            p.step_levels = num(v)?;
            Ok(())
        },
    ),
    (
        "primitives",
        |p| name(p.primitives, PRIMITIVES),
        |p, v| {
            p.primitives = pick(v, PRIMITIVES)?;
            Ok(())
        },
    ),
    (
        "target_precision",
        |p| p.target_precision.name(),
        |p, v| {
            p.target_precision = parse_precision(v)?;
            Ok(())
        },
    ),
    (
        "precision_aware",
        |p| name(p.precision_aware, BOOL),
        |p, v| {
            p.precision_aware = pick(v, BOOL)?;
            Ok(())
        },
    ),
    (
        "threads",
        |p| p.threads.to_string(),
        |p, v| {
            p.threads = num(v)?;
            Ok(())
        },
    ),
    (
        "tolerance_factor",
        |p| p.tolerance_factor.to_string(),
        |p, v| {
            p.tolerance_factor = num(v)?;
            Ok(())
        },
    ),
];

impl Params {
    /// Every field as `key=value` pairs joined by `;` (see the module docs);
    /// [`Params::from_text`] reads it back exactly.
    pub fn to_text(&self) -> String {
        FIELDS
            .iter()
            .map(|(key, get, _)| format!("{key}={}", get(self)))
            .collect::<Vec<_>>()
            .join(";")
    }

    /// Parameters from `key=value` pairs joined by `;`, over the calibrated
    /// defaults (absent keys keep their calibrated value; `""` is the calibrated
    /// set). Unknown or repeated keys, malformed values and out-of-range sets are
    /// [`Error::InvalidParameter`].
    pub fn from_text(text: &str) -> Result<Params> {
        let bad = |name: &'static str, reason: String| Error::InvalidParameter { name, reason };
        let mut p = Params::calibrated();
        let mut seen = [false; FIELDS.len()];
        for pair in text.split(';').map(str::trim).filter(|s| !s.is_empty()) {
            let (key, value) = pair
                .split_once('=')
                .ok_or_else(|| bad("text", format!("{pair:?} is not key=value")))?;
            let (key, value) = (key.trim(), value.trim());
            let i = FIELDS
                .iter()
                .position(|(k, _, _)| *k == key)
                .ok_or_else(|| bad("text", format!("unknown key {key:?}")))?;
            let (name, _, set) = FIELDS[i];
            if std::mem::replace(&mut seen[i], true) {
                return Err(bad(name, "given twice".into()));
            }
            set(&mut p, value).map_err(|reason| bad(name, reason))?;
        }
        p.validate()?;
        Ok(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_field_is_listed_once() {
        let keys: Vec<&str> = FIELDS.iter().map(|f| f.0).collect();
        // The Debug form lists every field of the struct: each must be a key.
        let debug = format!("{:?}", Params::calibrated());
        let fields: Vec<&str> = debug
            .trim_start_matches("Params {")
            .trim_end_matches('}')
            .split(", ")
            .map(|kv| kv.split(':').next().unwrap().trim())
            .collect();
        assert_eq!(keys, fields);
    }

    #[test]
    fn round_trip_is_exact() {
        let mut odd = Params::paper();
        odd.step_r = 0.1 + 0.2;
        odd.step_theta_deg = 45.123456789012345;
        odd.alpha_theta = 0.5000000000000001;
        odd.gr_min = 1e-300;
        odd.gr_max = 1.7976931348623157e6;
        odd.tolerance_factor = 3.0000000000000004;
        odd.threads = 0;
        odd.precision_aware = true;
        odd.primitives = Primitives::Three;
        for p in [Params::calibrated(), Params::paper(), odd] {
            let text = p.to_text();
            assert_eq!(Params::from_text(&text), Ok(p.clone()), "{text}");
            assert_eq!(text.split(';').count(), FIELDS.len());
        }
    }

    #[test]
    fn partial_text_keeps_the_calibrated_rest() {
        assert_eq!(Params::from_text(""), Ok(Params::calibrated()));
        let p = Params::from_text(" symbols = 16 ; primitives=2;").unwrap();
        let mut want = Params::calibrated();
        want.symbols = 16;
        want.primitives = Primitives::Two;
        assert_eq!(p, want);
    }

    #[test]
    fn errors_name_the_key() {
        let name = |t: &str| match Params::from_text(t) {
            Err(Error::InvalidParameter { name, .. }) => name,
            other => panic!("{t}: {other:?}"),
        };
        assert_eq!(name("colour=red"), "text");
        assert_eq!(name("symbols"), "text");
        assert_eq!(name("symbols=16;symbols=16"), "symbols");
        assert_eq!(name("symbols=-1"), "symbols");
        assert_eq!(name("symbols=1"), "symbols");
        assert_eq!(name("step_r=abc"), "step_r");
        assert_eq!(name("step_r=NaN"), "step_r");
        assert_eq!(name("normalization=paper"), "normalization");
        assert_eq!(name("precision_aware=1"), "precision_aware");
    }
}
