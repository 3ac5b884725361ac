//! Embedding. Odd vertices carry the seal; the keyed scheme also moves the
//! coarse vertices of twin edges apart first ([`twins`]); every position is
//! rounded to the target precision and decoded again exactly as
//! [`crate::verify`] would, so the seal verifies from the store it was made
//! for. On error the mesh is unchanged.

mod keyed;
mod paper;
mod repair;
mod sensitivity;
mod twins;

use crate::error::{Error, Result};
use crate::keys::KeySet;
use crate::mesh::Mesh;
use crate::params::{Params, Precision, Scheme};
use crate::progress::Tracker;
use crate::report::SealStats;
use crate::wavelet::v3;

#[cfg(test)]
pub(crate) use keyed::set_seal_version_3;
pub(crate) use paper::ladder_position;

/// Largest move, over the bounding-box diagonal, that rounding the input to the
/// target precision may cause before sealing refuses.
const MAX_STORAGE_ROUNDING: f64 = 1e-5;

/// What a seal carries besides the key's code book.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SealOptions {
    /// Embedded bytes (at most [`crate::identity::MAX_PAYLOAD`]; keyed scheme
    /// only). Verification returns them in [`crate::Report::payload`], or says
    /// they were damaged.
    pub payload: Vec<u8>,
    /// The seal's identity; `None` (the default) draws a fresh random one, as
    /// every real seal should. A fixed identity is for reproducible tests.
    pub identity: Option<u64>,
}

/// Seal `mesh` in place (no payload, a fresh identity).
pub fn seal(mesh: &mut Mesh, keys: &KeySet, params: &Params) -> Result<SealStats> {
    seal_with(mesh, keys, params, &SealOptions::default())
}

/// Seal `mesh` in place and embed `payload` (a fresh identity).
pub fn seal_with_payload(
    mesh: &mut Mesh,
    keys: &KeySet,
    params: &Params,
    payload: &[u8],
) -> Result<SealStats> {
    let options = SealOptions {
        payload: payload.to_vec(),
        identity: None,
    };
    seal_with(mesh, keys, params, &options)
}

/// Seal `mesh` in place with explicit options. On error the mesh is unchanged.
pub fn seal_with(
    mesh: &mut Mesh,
    keys: &KeySet,
    params: &Params,
    options: &SealOptions,
) -> Result<SealStats> {
    seal_tracked(mesh, keys, params, options, &mut Tracker::none())
}

/// [`seal_with`], reporting progress to `progress` (the fraction done, see
/// [`crate::progress`]): at most 100 calls on the calling thread, fractions
/// never decreasing, the last one exactly 1.0 on success. Returning `false`
/// cancels: the call returns [`Error::Cancelled`] and the mesh is unchanged,
/// bit for bit.
pub fn seal_with_progress(
    mesh: &mut Mesh,
    keys: &KeySet,
    params: &Params,
    options: &SealOptions,
    progress: &mut dyn FnMut(f32) -> bool,
) -> Result<SealStats> {
    seal_tracked(mesh, keys, params, options, &mut Tracker::new(progress))
}

fn seal_tracked(
    mesh: &mut Mesh,
    keys: &KeySet,
    params: &Params,
    options: &SealOptions,
    tracker: &mut Tracker,
) -> Result<SealStats> {
    params.validate()?;
    let payload = &options.payload[..];
    if payload.len() > crate::identity::MAX_PAYLOAD {
        return Err(Error::InvalidArgument(format!(
            "a payload is at most {} bytes, got {}",
            crate::identity::MAX_PAYLOAD,
            payload.len()
        )));
    }
    let out = match params.scheme {
        Scheme::Paper if !payload.is_empty() => Err(Error::InvalidArgument(
            "the paper scheme carries no payload (use the keyed scheme)".into(),
        )),
        Scheme::Paper => paper::seal(mesh, keys, params, tracker),
        Scheme::Keyed => keyed::seal(mesh, keys, params, payload, options.identity, tracker),
    }?;
    tracker.finish();
    Ok(out)
}

/// The input rounded to the target precision, refused when that rounding is
/// itself a visible change.
fn stored_input(mesh: &Mesh, target: Precision) -> Result<Vec<[f64; 3]>> {
    let input = mesh.positions();
    let pos: Vec<[f64; 3]> = input.iter().map(|p| round3(*p, target)).collect();
    let diag = mesh.diagonal();
    let rounding = input
        .iter()
        .zip(&pos)
        .map(|(p, q)| (v3(*p) - v3(*q)).length())
        .fold(0.0, f64::max);
    if rounding > MAX_STORAGE_ROUNDING * diag {
        return Err(Error::SealFailed(format!(
            "storing the mesh at {} moves a vertex by {:.1e} of the bounding-box diagonal: \
             the coordinates are too large for the mesh's size at this precision (seal at f64, \
             or move the mesh near the origin first)",
            target.name(),
            rounding / diag
        )));
    }
    Ok(pos)
}

/// Displacement statistics of a seal, over the input's bounding-box diagonal:
/// (max, rms, mean).
fn displacement(input: &[[f64; 3]], out: &[[f64; 3]], diagonal: f64) -> (f64, f64, f64) {
    let (mut max, mut sum, mut sum2) = (0.0f64, 0.0, 0.0);
    for (p, q) in input.iter().zip(out) {
        let d = (v3(*p) - v3(*q)).length();
        max = max.max(d);
        sum += d;
        sum2 += d * d;
    }
    let n = out.len() as f64;
    let scale = if diagonal > 0.0 { 1.0 / diagonal } else { 0.0 };
    (max * scale, (sum2 / n).sqrt() * scale, sum / n * scale)
}

#[inline]
pub(crate) fn round3(p: [f64; 3], prec: Precision) -> [f64; 3] {
    [prec.round(p[0]), prec.round(p[1]), prec.round(p[2])]
}

/// The next representable value after x toward +inf (dir 1) or -inf (dir -1).
fn grid_step(x: f64, dir: i32, prec: Precision) -> f64 {
    fn next64(x: f64, up: bool) -> f64 {
        if x == 0.0 {
            return if up {
                f64::from_bits(1)
            } else {
                -f64::from_bits(1)
            };
        }
        let bits = x.to_bits();
        f64::from_bits(if (x > 0.0) == up { bits + 1 } else { bits - 1 })
    }
    let up = dir > 0;
    match prec {
        Precision::F32 => {
            let y = x as f32;
            let next = if y == 0.0 {
                if up {
                    f32::from_bits(1)
                } else {
                    -f32::from_bits(1)
                }
            } else if (y > 0.0) == up {
                f32::from_bits(y.to_bits() + 1)
            } else {
                f32::from_bits(y.to_bits() - 1)
            };
            next as f64
        }
        Precision::F64 => next64(x, up),
        Precision::Digits(n) => {
            // One unit in the n-th significant digit.
            let y = crate::params::round_digits(x, n);
            let e = if y == 0.0 {
                -300
            } else {
                y.abs().log10().floor() as i32
            };
            let ulp = f64::powi(10.0, e + 1 - n as i32);
            crate::params::round_digits(if up { y + ulp } else { y - ulp }, n)
        }
    }
}

/// The 26 neighbours of a grid point at precision `prec`.
fn grid_neighbours(p: [f64; 3], prec: Precision) -> impl Iterator<Item = [f64; 3]> {
    (0..27).filter(|&i| i != 13).map(move |i| {
        let d = [i / 9 - 1, i / 3 % 3 - 1, i % 3 - 1];
        let mut q = p;
        for k in 0..3 {
            if d[k] != 0 {
                q[k] = grid_step(q[k], d[k], prec);
            }
        }
        q
    })
}
