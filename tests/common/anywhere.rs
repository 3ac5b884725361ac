//! Issue 17's harness ("seal in place anywhere"): move a mesh so that its
//! bounding-box centre is D diagonals from the origin (f64 input), seal it in
//! place at a target precision, and measure what the seal achieved there:
//! the in-place verdict, content-preserving copies, patch-noise detection and
//! distortion. Shared by `tests/anywhere.rs` and `examples/precision_table.rs`.
#![allow(dead_code)]

use super::*;
use meshseal::{seal_with, verify, KeySet, Mesh, Params, Precision, SealOptions, Verdict};
use std::time::Instant;

/// The direction the centre is moved along (a unit vector off every axis and
/// diagonal, so that no coordinate stays near zero).
pub const DIRECTION: [f64; 3] = [0.6, -0.48, 0.64];

/// Centre of the axis-aligned bounding box.
pub fn centre(mesh: &Mesh) -> [f64; 3] {
    let (lo, hi) = mesh.bbox();
    [
        0.5 * (lo[0] + hi[0]),
        0.5 * (lo[1] + hi[1]),
        0.5 * (lo[2] + hi[2]),
    ]
}

/// The mesh translated so that its bounding-box centre is `d` diagonals from
/// the origin along [`DIRECTION`], stored as f64.
pub fn moved_to(mesh: &Mesh, d: f64) -> Mesh {
    let c = centre(mesh);
    let diag = mesh.diagonal();
    let pos = mesh
        .positions()
        .iter()
        .map(|p| {
            let mut q = [0.0; 3];
            for k in 0..3 {
                q[k] = p[k] - c[k] + d * diag * DIRECTION[k];
            }
            q
        })
        .collect();
    let mut m = mesh.clone();
    m.set_positions(pos, Precision::F64).unwrap();
    m
}

/// A content-preserving copy: vertex and face shuffle, a random rotation about
/// the bounding-box centre, a scale log-uniform in [0.01, 100] about the
/// origin (the whole placement scales with the mesh) and a translation of up to
/// `budget` diagonals of the scaled mesh in a random direction, stored at `prec`.
/// Every vertex stays within s |p_sealed| + budget diagonals of the origin.
pub fn content_copy(sealed: &Mesh, seed: u64, budget: f64, prec: Precision) -> Mesh {
    let (shuffled, _) = shuffle(sealed, seed);
    let mut r = rng(1000 + seed);
    let rot = random_rotation(&mut r);
    let s = (0.01f64.ln() + unit(&mut r) * (100.0f64.ln() - 0.01f64.ln())).exp();
    let dist = budget * s * sealed.diagonal() * unit(&mut r);
    let dir = [unit(&mut r) - 0.5, unit(&mut r) - 0.5, unit(&mut r) - 0.5];
    let n = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
    let t = [dir[0] / n * dist, dir[1] / n * dist, dir[2] / n * dist];
    let c = centre(sealed);
    let pos = shuffled
        .positions()
        .iter()
        .map(|p| {
            let d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
            let mut q = [0.0; 3];
            for i in 0..3 {
                let rotated = c[i] + rot[i][0] * d[0] + rot[i][1] * d[1] + rot[i][2] * d[2];
                q[i] = prec.round(s * rotated + t[i]);
            }
            q
        })
        .collect();
    let mut m = shuffled;
    m.set_positions(pos, prec).unwrap();
    m
}

/// Detection of 1% patch noise at one amplitude.
#[derive(Clone, Debug)]
pub struct Detection {
    /// Noise amplitude over the bounding-box diagonal.
    pub amplitude: f64,
    /// Mean share of the patch's vertices not valid (invalid or undecidable).
    pub flagged: f64,
    /// Mean share of the patch's vertices decided invalid.
    pub invalid: f64,
    /// Attacked copies that verified authentic.
    pub missed: usize,
    pub runs: usize,
}

/// What one (mesh, distance, precision) case measured.
#[derive(Clone, Debug)]
pub struct Figures {
    pub level: u32,
    pub cell_size: f64,
    pub sensitivity: f64,
    pub rms: f64,
    pub max: f64,
    pub in_place: Verdict,
    pub trials: usize,
    pub trials_authentic: usize,
    /// The first content-preserving copy that was not authentic, and why.
    pub trial_failure: Option<String>,
    pub detection: Vec<Detection>,
    pub seal_secs: f64,
    pub secs: f64,
}

/// The outcome of one case: the figures, or the seal's refusal.
pub type Outcome = Result<Figures, String>;

/// Noised vertices per amplitude and case, at least (see [`run_case`]).
pub const MIN_NOISED: u64 = 300;

/// Move `mesh` to `distance` diagonals, seal it in place for `prec`, verify it
/// in place, verify `trials` content-preserving copies and `patches` noisy
/// copies per amplitude, or more where a mesh's patches are too small for
/// [`MIN_NOISED`] noised vertices (1% patch, uniform noise of `amplitude`
/// diagonals per coordinate, stored at `prec`). Fixed seeds.
pub fn run_case(
    mesh: &Mesh,
    keys: &KeySet,
    distance: f64,
    prec: Precision,
    trials: u64,
    patches: u64,
    amplitudes: &[f64],
) -> Outcome {
    let started = Instant::now();
    let p = Params {
        target_precision: prec,
        ..Params::calibrated()
    };
    let mut sealed = moved_to(mesh, distance);
    // A fixed identity: the seal (and every figure) is reproducible.
    let options = SealOptions {
        identity: Some(0x17),
        ..SealOptions::default()
    };
    let stats = seal_with(&mut sealed, keys, &p, &options).map_err(|e| e.to_string())?;
    let seal_secs = started.elapsed().as_secs_f64();
    let in_place = verify(&sealed, keys, &p).unwrap().verdict;
    let mut trials_authentic = 0;
    let mut trial_failure = None;
    for t in 0..trials {
        let copy = content_copy(&sealed, t, p.translation_budget, prec);
        let r = verify(&copy, keys, &p).unwrap();
        if r.authentic {
            trials_authentic += 1;
        } else if trial_failure.is_none() {
            trial_failure = Some(format!(
                "copy {t}: {:?}, {} invalid and {} undecidable vertices{}",
                r.verdict,
                r.invalid_vertex_count(),
                r.undecidable_vertices().len(),
                r.reason.map(|s| format!(" ({s})")).unwrap_or_default()
            ));
        }
    }
    let diag = sealed.diagonal();
    // At least MIN_NOISED noised vertices per amplitude: on a small mesh a
    // 1% patch is a few vertices (7 of wtt_cut_ico_645's 645), and three of
    // them resolve a 97% target no better than one vertex in 21.
    let per_patch = ((sealed.vertex_count() as f64 * 0.01).ceil() as u64).max(1);
    let patches = patches.max(MIN_NOISED.div_ceil(per_patch));
    let detection = amplitudes
        .iter()
        .map(|&amp| {
            let (mut flagged, mut invalid, mut missed) = (0.0, 0.0, 0);
            for s in 0..patches {
                let pv = patch(&sealed, 0.01, 77 + s);
                let attacked = noise(&sealed, &pv, amp * diag, s, prec);
                let r = verify(&attacked, keys, &p).unwrap();
                flagged += flagged_share(&r, &pv) / patches as f64;
                invalid += pv
                    .iter()
                    .filter(|&&v| r.vertex_state[v as usize] == meshseal::EdgeState::Invalid)
                    .count() as f64
                    / pv.len() as f64
                    / patches as f64;
                missed += r.authentic as usize;
            }
            Detection {
                amplitude: amp,
                flagged,
                invalid,
                missed,
                runs: patches as usize,
            }
        })
        .collect();
    Ok(Figures {
        level: stats.step_level,
        cell_size: stats.cell_size,
        sensitivity: stats.sensitivity,
        rms: stats.rms_displacement,
        max: stats.max_displacement,
        in_place,
        trials: trials as usize,
        trials_authentic,
        trial_failure,
        detection,
        seal_secs,
        secs: started.elapsed().as_secs_f64(),
    })
}

/// One line of figures (for eprintln! and the markdown table).
pub fn describe(f: &Figures) -> String {
    let det: Vec<String> = f
        .detection
        .iter()
        .map(|d| {
            format!(
                "{:.0e}: {:.1}% ({:.1}% invalid, {} of {} missed)",
                d.amplitude,
                100.0 * d.flagged,
                100.0 * d.invalid,
                d.missed,
                d.runs
            )
        })
        .collect();
    format!(
        "level {} cell {:.2e} sensitivity {:.1e} rms {:.2e} max {:.2e} | in place {:?} | copies {}/{}{} | {} | {:.1} s",
        f.level,
        f.cell_size,
        f.sensitivity,
        f.rms,
        f.max,
        f.in_place,
        f.trials_authentic,
        f.trials,
        f.trial_failure
            .as_ref()
            .map(|s| format!(" (first failure: {s})"))
            .unwrap_or_default(),
        det.join(", "),
        f.secs
    )
}
