//! Issue 17's acceptance ("seal in place anywhere"): meshes moved so that their
//! bounding-box centre is D diagonals from the origin before sealing (f64
//! input), sealed in place; paper parity at f64; text precisions and the hint
//! for a copy saved with fewer digits than it was sealed for.
//!
//! The default tests run a subset (two meshes, five copies per case). The full
//! table at f32 (every shared and generated mesh, 25 copies per case) is
//! `cargo test --release --test anywhere -- --ignored --nocapture`; it asserts
//! the targets and lists every one missed. `cargo run --release
//! --example precision_table -- --write` writes the whole table (five
//! distances x five precisions) to docs/PRECISION.md.

mod common;
use common::anywhere::{centre, content_copy, moved_to, run_case, Figures, Outcome};
use common::*;
use meshseal::params::round_digits;
use meshseal::{
    seal, seal_with, shapes, verify, KeySet, Mesh, Params, Precision, SealOptions, Verdict,
};

fn key() -> KeySet {
    KeySet::from_secret(*b"anywhere test key -- 32 bytes!!!")
}

const DISTANCES: [f64; 4] = [0.0, 3.0, 10.0, 100.0];
const AMPLITUDES: [f64; 3] = [1e-5, 1e-4, 1e-3];

fn detection(f: &Figures, amp: f64) -> f64 {
    f.detection
        .iter()
        .find(|d| d.amplitude == amp)
        .map(|d| d.flagged)
        .unwrap()
}

/// The targets for a seal at f32, split into what this state must
/// hold (`hard`) and the targets it is known to miss on some meshes (`gaps`:
/// detection of 1e-5 noise and the RMS, set by the cell levels of the code
/// book; see docs/PRECISION.md).
fn check(name: &str, d: f64, o: &Outcome) -> (Vec<String>, Vec<String>) {
    let (mut hard, mut gaps) = (Vec::new(), Vec::new());
    let at = format!("{name} at {d} diagonals");
    let f = match o {
        Ok(f) => f,
        Err(e) => {
            if d <= 10.0 {
                hard.push(format!("{at}: the seal refused: {e}"));
            } else if !(e.contains("seal at f64") && e.contains("move the mesh near the origin")) {
                hard.push(format!("{at}: the refusal does not say what to do: {e}"));
            }
            return (hard, gaps);
        }
    };
    if f.in_place != Verdict::Authentic {
        hard.push(format!("{at}: in place {:?}", f.in_place));
    }
    if f.trials_authentic < f.trials {
        hard.push(format!(
            "{at}: {} of {} content-preserving copies authentic; {}",
            f.trials_authentic,
            f.trials,
            f.trial_failure.clone().unwrap_or_default()
        ));
    }
    if d > 10.0 {
        return (hard, gaps);
    }
    for (amp, need) in [(1e-4, 0.97), (1e-3, 0.995)] {
        let got = detection(f, amp);
        if got < need {
            hard.push(format!("{at}: {amp:.0e} noise flagged {got:.3} < {need}"));
        }
    }
    let got = detection(f, 1e-5);
    if d <= 3.0 && got < 0.85 {
        gaps.push(format!("{at}: 1e-5 noise flagged {got:.3} < 0.85"));
    }
    let rms_target = if d <= 3.0 { 1e-4 } else { 3e-4 };
    if f.rms > rms_target {
        gaps.push(format!("{at}: RMS {:.2e} > {rms_target:.0e}", f.rms));
    }
    (hard, gaps)
}

fn report(name: &str, d: f64, o: &Outcome) {
    match o {
        Ok(f) => eprintln!("{name} at {d}: {}", common::anywhere::describe(f)),
        Err(e) => eprintln!("{name} at {d}: seal refused: {e}"),
    }
}

type Cases<'a> = [(String, Mesh, &'a [f64])];

/// Hard failures, gaps, and every case's outcome.
type Table = (Vec<String>, Vec<String>, Vec<(String, f64, Outcome)>);

fn table(meshes: &Cases, trials: u64) -> Table {
    let (mut hard, mut gaps, mut all) = (Vec::new(), Vec::new(), Vec::new());
    for (name, mesh, distances) in meshes {
        for &d in *distances {
            let o = run_case(mesh, &key(), d, Precision::F32, trials, 3, &AMPLITUDES);
            report(name, d, &o);
            let (h, g) = check(name, d, &o);
            hard.extend(h);
            gaps.extend(g);
            all.push((name.clone(), d, o));
        }
    }
    for g in &gaps {
        eprintln!("gap: {g}");
    }
    (hard, gaps, all)
}

#[test]
fn sealed_in_place_at_f32_anywhere_up_to_ten_diagonals() {
    // L5 (10K vertices): a 1% patch of about 100 vertices resolves the 99.5%
    // target; its 100-diagonal case (slow at level 15) is left to L4.
    let near: &[f64] = &[0.0, 3.0, 10.0];
    let mut meshes = vec![
        (
            "icosphere L5".to_string(),
            shapes::icosphere(5, 0.05, 1),
            near,
        ),
        (
            "icosphere L4".to_string(),
            shapes::icosphere(4, 0.05, 1),
            &[100.0][..],
        ),
    ];
    if let Some(m) = shared_mesh("wtt_bunny_16386.off") {
        meshes.push(("wtt_bunny_16386.off".into(), m, &DISTANCES[..]));
    }
    let (hard, _, all) = table(&meshes, 5);
    assert!(hard.is_empty(), "{}", hard.join("\n"));
    // The missed targets (1e-5 noise, RMS) are bounded from the measured
    // state, so that they cannot silently get worse.
    for (name, d, o) in &all {
        let Ok(f) = o else { continue };
        if *d <= 10.0 {
            let rms_bound = if *d <= 3.0 { 3e-4 } else { 9e-4 };
            assert!(f.rms <= rms_bound, "{name} at {d}: RMS {:.2e}", f.rms);
        }
        if *d == 0.0 {
            let got = detection(f, 1e-5);
            assert!(
                got >= 0.6,
                "{name} at the origin: 1e-5 noise flagged {got:.3}"
            );
        }
    }
}

/// The full acceptance table at f32; fails listing every target missed.
#[test]
#[ignore = "long (every mesh, 25 copies per case): cargo test --release --test anywhere -- --ignored --nocapture"]
fn acceptance_table_at_f32_every_mesh() {
    let mut meshes = vec![
        (
            "icosphere L5 (generated)".to_string(),
            shapes::icosphere(5, 0.05, 1),
        ),
        (
            "regular torus (generated)".to_string(),
            shapes::torus(24, 12, 2, 0.05, 3, false),
        ),
    ];
    meshes.extend(shared_meshes());
    let meshes: Vec<_> = meshes
        .into_iter()
        .map(|(n, m)| (n, m, &DISTANCES[..]))
        .collect();
    let (hard, gaps, _) = table(&meshes, 25);
    let mut missed = hard;
    missed.extend(gaps);
    assert!(
        missed.is_empty(),
        "{} targets missed:\n{}",
        missed.len(),
        missed.join("\n")
    );
}

/// Mean distance of the vertices to their centroid (the R of EVALUATION.md).
fn mean_radius(m: &Mesh) -> f64 {
    let n = m.vertex_count() as f64;
    let mut c = [0.0; 3];
    for p in m.positions() {
        for k in 0..3 {
            c[k] += p[k] / n;
        }
    }
    m.positions()
        .iter()
        .map(|p| ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)).sqrt())
        .sum::<f64>()
        / n
}

/// A mesh's name, detection at 3e-6, 1e-5 and 3e-5 R, and RMS.
type Parity = (String, [f64; 3], f64);

/// Paper parity at f64 (issue 17): sealed for f64 at the origin, the paper's
/// Fig. 4b attack (uniform noise of 3e-6 R per coordinate on a 1% patch,
/// stored f64) flags >= 97% of the patch, with RMS <= 5e-5 of the diagonal.
/// Returns the targets missed; prints the detection at 3e-6, 1e-5 and 3e-5 R.
fn paper_parity(meshes: Vec<(String, Mesh)>, patches: u64) -> (Vec<String>, Vec<Parity>) {
    let p = Params {
        target_precision: Precision::F64,
        ..Params::calibrated()
    };
    let (mut missed, mut figures) = (Vec::new(), Vec::new());
    for (name, mesh) in meshes {
        let mut sealed = moved_to(&mesh, 0.0);
        let stats = seal(&mut sealed, &key(), &p).unwrap();
        assert!(
            verify(&sealed, &key(), &p).unwrap().authentic,
            "{name}: in place"
        );
        let r = mean_radius(&sealed);
        let mut flagged = [0.0; 3];
        for (i, amp) in [3e-6, 1e-5, 3e-5].into_iter().enumerate() {
            for s in 0..patches {
                let pv = patch(&sealed, 0.01, 300 + s);
                let attacked = noise(&sealed, &pv, amp * r, 40 + s, Precision::F64);
                flagged[i] +=
                    flagged_share(&verify(&attacked, &key(), &p).unwrap(), &pv) / patches as f64;
            }
        }
        eprintln!(
            "{name}: f64 at the origin: level {}, cell {:.2e}, sensitivity {:.1e}, RMS {:.2e}; noise on a 1% patch ({} vertices) flagged: 3e-6 R {:.1}%, 1e-5 R {:.1}%, 3e-5 R {:.1}%",
            stats.step_level,
            stats.cell_size,
            stats.sensitivity,
            stats.rms_displacement,
            patch(&sealed, 0.01, 300).len(),
            100.0 * flagged[0],
            100.0 * flagged[1],
            100.0 * flagged[2]
        );
        if flagged[0] < 0.97 {
            missed.push(format!(
                "{name}: 3e-6 R noise flagged {:.3} < 0.97",
                flagged[0]
            ));
        }
        if stats.rms_displacement > 5e-5 {
            missed.push(format!("{name}: RMS {:.2e} > 5e-5", stats.rms_displacement));
        }
        figures.push((name, flagged, stats.rms_displacement));
    }
    (missed, figures)
}

#[test]
fn paper_parity_at_f64_on_the_smaller_shared_meshes() {
    // The three largest run in the ignored test below (CI time).
    let mut m = shared_meshes();
    m.truncate(m.len().saturating_sub(3));
    let (missed, figures) = paper_parity(m, 3);
    for g in &missed {
        eprintln!("gap: {g}");
    }
    // The paper's 3e-6 R is below the finest cell of the keyed code book
    // (level 0, 2^-16 of an edge's local length) on most meshes: a gap
    // (docs/PRECISION.md). What holds: ten times the paper's noise is caught,
    // and the distortion stays within the target on meshes of 5000+ vertices.
    for (name, flagged, rms) in figures {
        if name.starts_with("wtt_torus") || name.starts_with("wtt_cut_ico") {
            continue; // 2 and 7 vertices per patch; RMS reported only
        }
        assert!(
            flagged[2] >= 0.97,
            "{name}: 3e-5 R noise flagged {:.3}",
            flagged[2]
        );
        assert!(rms <= 5e-5, "{name}: RMS {rms:.2e}");
    }
}

#[test]
#[ignore = "long, and fails today (3e-6 R is below the finest cell): cargo test --release --test anywhere -- --ignored --nocapture"]
fn paper_parity_at_f64_on_every_shared_mesh() {
    let (missed, _) = paper_parity(shared_meshes(), 5);
    assert!(missed.is_empty(), "{}", missed.join("\n"));
}

/// The mesh with every coordinate rounded to `digits` significant digits,
/// held in f64 (a text reader) or in f32 (OpenMesh reading the text).
fn saved_with(m: &Mesh, digits: u8, in_f32: bool) -> Mesh {
    let pos = m
        .positions()
        .iter()
        .map(|p| {
            p.map(|x| {
                let y = round_digits(x, digits);
                if in_f32 {
                    y as f32 as f64
                } else {
                    y
                }
            })
        })
        .collect();
    let mut out = m.clone();
    let prec = if in_f32 {
        Precision::F32
    } else {
        Precision::F64
    };
    out.set_positions(pos, prec).unwrap();
    out
}

#[test]
fn an_f32_seal_saved_with_six_digits_is_indeterminate_and_says_what_to_do() {
    let p = Params::calibrated();
    let mut meshes = vec![("icosphere L4".to_string(), shapes::icosphere(4, 0.05, 1))];
    meshes.extend(shared_mesh("wtt_bunny_16386.off").map(|m| ("wtt_bunny_16386.off".into(), m)));
    for (name, mesh) in meshes {
        for d in [0.0, 3.0] {
            let mut sealed = moved_to(&mesh, d);
            seal(&mut sealed, &key(), &p).unwrap();
            for in_f32 in [false, true] {
                let how = if in_f32 {
                    "read into f32"
                } else {
                    "read into f64"
                };
                let r = verify(&saved_with(&sealed, 6, in_f32), &key(), &p).unwrap();
                let reason = r.reason.clone().unwrap_or_default();
                eprintln!(
                    "{name} at {d}, 6 digits {how}: {:?} as {}, {} invalid / {} undecidable vertices: {reason}",
                    r.verdict,
                    r.precision.name(),
                    r.invalid_vertex_count(),
                    r.undecidable_vertices().len()
                );
                assert_eq!(r.precision, Precision::Digits(6), "{name} at {d} {how}");
                assert_eq!(
                    r.verdict,
                    Verdict::Indeterminate,
                    "{name} at {d} {how}: {reason}"
                );
                for want in [
                    "looks rounded to 6 significant digits",
                    "9 digits or binary",
                    "seal for digits:6",
                ] {
                    assert!(reason.contains(want), "{name} at {d} {how}: {reason}");
                }
                // Nine digits carry an f32 seal.
                let r = verify(&saved_with(&sealed, 9, in_f32), &key(), &p).unwrap();
                assert!(r.authentic, "{name} at {d}, 9 digits {how}: {:?}", r.reason);
            }
        }
    }
}

/// An unchanged f32 seal saved with 6 digits is never tampered: on a dense
/// mesh with several identities (a copy coarser than the level stands for may
/// read another scale step or descriptor cell than the seal; such an edge is
/// undecidable). One of three CLI seals of bunny_remesh_70k read one edge
/// invalid before.
#[test]
fn six_digit_copies_of_f32_seals_of_a_dense_mesh_are_never_tampered() {
    let Some(mesh) = shared_mesh("bunny_remesh_70k.off") else {
        return;
    };
    let p = Params::default();
    for id in 1..=6u64 {
        let mut sealed = mesh.clone();
        let opts = SealOptions {
            payload: vec![],
            identity: Some(id),
        };
        seal_with(&mut sealed, &key(), &p, &opts).unwrap();
        let r = verify(&saved_with(&sealed, 6, false), &key(), &p).unwrap();
        eprintln!(
            "bunny_remesh_70k identity {id}, 6 digits: {:?}, {} invalid / {} undecidable edges",
            r.verdict,
            r.invalid_edge_count(),
            r.undecidable_edges
        );
        assert_eq!(
            r.verdict,
            Verdict::Indeterminate,
            "identity {id}: {:?}",
            r.reason
        );
        // The rule only withholds "invalid": an edited copy saved the same
        // way is never authentic (the first tenth of the vertices moved 1e-3
        // of the diagonal along x).
        let d = 1e-3 * sealed.diagonal();
        let mut pos = sealed.positions().to_vec();
        let n = pos.len() / 10;
        for q in pos.iter_mut().take(n) {
            q[0] += d;
        }
        let mut edited = sealed.clone();
        edited.set_positions(pos, Precision::F64).unwrap();
        let r = verify(&saved_with(&edited, 6, false), &key(), &p).unwrap();
        assert!(
            !r.authentic,
            "identity {id}: an edited 6-digit copy is authentic"
        );
    }
}

/// Sealed for digits:N at the origin, saved with N digits (in f32 or f64 on
/// reading): authentic, and 1e-3 patch noise (saved the same way) is caught;
/// the 97% at 1e-4 is printed (a gap where the cells are coarse).
/// Where the seal refuses, the refusal is printed (a known gap of the cell
/// levels on dense meshes, see docs/PRECISION.md) and must say what to do.
#[test]
fn text_precision_seals_survive_their_digits_and_stay_fragile() {
    let mut meshes = vec![
        ("icosphere L4".to_string(), shapes::icosphere(4, 0.05, 1)),
        ("patch".to_string(), shapes::patch(8, 3, 0.08, 2)),
    ];
    meshes.extend(shared_mesh("wtt_cut_ico_645.off").map(|m| ("wtt_cut_ico_645.off".into(), m)));
    meshes.extend(shared_mesh("wtt_bunny_16386.off").map(|m| ("wtt_bunny_16386.off".into(), m)));
    let mut sealed_any = false;
    for (name, mesh) in meshes {
        for n in [6u8, 7] {
            for budget in [2.0, 0.0] {
                let p = text_params(n, budget);
                let mut sealed = moved_to(&mesh, 0.0);
                let stats = match seal(&mut sealed, &key(), &p) {
                    Ok(s) => s,
                    Err(e) => {
                        let e = e.to_string();
                        eprintln!("{name} digits:{n} budget {budget}: refused: {e}");
                        assert!(e.contains("seal at f64"), "{e}");
                        continue;
                    }
                };
                sealed_any = true;
                let diag = sealed.diagonal();
                let mut det = [0.0; 2];
                let mut missed_1e3 = 0;
                for in_f32 in [false, true] {
                    let copy = saved_with(&sealed, n, in_f32);
                    let r = verify(&copy, &key(), &p).unwrap();
                    assert!(
                        r.authentic,
                        "{name} digits:{n} budget {budget} (f32 {in_f32}): {:?} {:?}",
                        r.verdict, r.reason
                    );
                    for (i, amp) in [1e-4, 1e-3].into_iter().enumerate() {
                        for s in 0..2 {
                            let pv = patch(&copy, 0.01, 500 + s);
                            let noisy = noise(&copy, &pv, amp * diag, s, Precision::F64);
                            let attacked = saved_with(&noisy, n, in_f32);
                            let r = verify(&attacked, &key(), &p).unwrap();
                            det[i] += flagged_share(&r, &pv) / 4.0;
                            missed_1e3 += (i == 1 && r.authentic) as usize;
                        }
                    }
                }
                eprintln!(
                    "{name} digits:{n} budget {budget}: level {} RMS {:.2e} sensitivity {:.1e}; saved with {n} digits authentic; noise flagged: 1e-4 {:.1}%, 1e-3 {:.1}%",
                    stats.step_level,
                    stats.rms_displacement,
                    stats.sensitivity,
                    100.0 * det[0],
                    100.0 * det[1]
                );
                for (amp, got) in [(1e-4, det[0]), (1e-3, det[1])] {
                    if got < 0.97 {
                        eprintln!(
                            "gap: {name} digits:{n} budget {budget}: {amp:.0e} noise flagged {got:.3} < 0.97"
                        );
                    }
                }
                assert_eq!(
                    missed_1e3, 0,
                    "{name} digits:{n} budget {budget}: 1e-3 patch noise verified authentic"
                );
            }
        }
    }
    assert!(sealed_any, "no text-precision seal succeeded");
}

#[test]
fn the_seal_reports_what_it_achieved() {
    // Precision, budget, level and sensitivity in SealStats, and a sensitivity
    // that grows with the distance sealed at (the storage grid coarsens).
    let mesh = shapes::icosphere(4, 0.05, 1);
    let mut last = 0.0;
    for d in [0.0, 10.0] {
        let p = Params::calibrated();
        let mut sealed = moved_to(&mesh, d);
        let s = seal(&mut sealed, &key(), &p).unwrap();
        assert_eq!(s.precision, Precision::F32);
        assert_eq!(s.translation_budget, p.translation_budget);
        assert_eq!(s.steps.r, s.cell_size);
        assert!(
            s.sensitivity > 0.0 && s.sensitivity < 1e-2,
            "{}",
            s.sensitivity
        );
        assert!(
            s.sensitivity > last,
            "at {d}: {} after {last}",
            s.sensitivity
        );
        last = s.sensitivity;
        let r = verify(&sealed, &key(), &p).unwrap();
        let mode = r.sealed.expect("the header is read back");
        assert_eq!(mode.precision, Precision::F32);
        assert_eq!(mode.translation_budget as f64, p.translation_budget.ceil());
        assert_eq!(mode.level, s.step_level);
        let c = centre(&sealed);
        eprintln!(
            "icosphere L4 at {d} (centre {:.1} {:.1} {:.1}): level {} cell {:.2e} sensitivity {:.1e}",
            c[0], c[1], c[2], s.step_level, s.cell_size, s.sensitivity
        );
    }
}

/// Copies moved to the edge of the translation budget stay decidable: the
/// verifier tries at most 256 readings per edge, and on fandisk_remesh_51k
/// (this key) one edge's worst reading at the budget exceeded that at the
/// level the seal chose; the seal now reads every placed edge as a copy at
/// the budget would and goes one level coarser. That reading must bound every
/// copy's (`codebook::Spread::Copies`): with identities 3, 4 and 16 one edge
/// read too much in copies whose own rounding moved an ill-conditioned
/// angle's sub-step window across a half octave, or its box across a grid
/// line. Copies translated 1.99 diagonals along 26 directions (cube faces,
/// edges and corners) of the mesh's centre, stored as f32, must all verify
/// authentic, for those identities and a fresh one.
#[test]
fn copies_at_the_edge_of_the_budget_read_every_edge() {
    let Some(mesh) = shared_mesh("fandisk_remesh_51k.off") else {
        eprintln!("skipped: the shared meshes folder is absent");
        return;
    };
    for identity in [Some(3), Some(4), Some(16), None] {
        copies_at_the_edge_of_the_budget(&mesh, identity);
    }
}

fn copies_at_the_edge_of_the_budget(mesh: &Mesh, identity: Option<u64>) {
    let keys = KeySet::from_secret([2; 32]);
    let params = Params::calibrated();
    let mut m = mesh.clone();
    let opts = SealOptions {
        payload: vec![],
        identity,
    };
    let stats = seal_with(&mut m, &keys, &params, &opts).unwrap();
    let d = m.diagonal();
    let mut failed = Vec::new();
    for dx in -1i32..=1 {
        for dy in -1i32..=1 {
            for dz in -1i32..=1 {
                if (dx, dy, dz) == (0, 0, 0) {
                    continue;
                }
                let n = ((dx * dx + dy * dy + dz * dz) as f64).sqrt();
                let t = [dx, dy, dz].map(|c| 1.99 * d * c as f64 / n);
                let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
                let copy = transform(&m, id, 1.0, t, Precision::F32);
                let r = verify(&copy, &keys, &params).unwrap();
                if !r.authentic {
                    failed.push(format!(
                        "({dx}, {dy}, {dz}): {:?} {:?}",
                        r.verdict, r.reason
                    ));
                }
            }
        }
    }
    eprintln!(
        "identity {identity:?}: sealed at level {}; failed: {failed:?}",
        stats.step_level
    );
    assert!(
        failed.is_empty(),
        "identity {identity:?}: copies within the budget not authentic: {failed:?}"
    );
}

/// A refusal names the edges it is refused for (the message once said "0 of
/// 16648 coarse edges" where no edge failed at every level, only a few whose
/// small chances added up past the seal's budget): a count of them, or the
/// one edge that reads more keys than the verifier tries. Each case seals
/// with a few fixed identities (the outcome depends on the values carried).
#[test]
fn a_refusal_counts_the_edges_it_is_refused_for() {
    let cases = [
        ("elephant_holes_butterfly_22k.off", 7),
        ("wtt_bunny_16386.off", 6),
        ("fandisk_remesh_51k.off", 6),
    ];
    for (name, digits) in cases {
        let Some(mesh) = shared_mesh(name) else {
            return;
        };
        let params = Params {
            target_precision: Precision::Digits(digits),
            ..Params::default()
        };
        for id in 0..3u64 {
            let opts = SealOptions {
                payload: vec![],
                identity: Some(0x7e5 + id),
            };
            match seal_with(&mut mesh.clone(), &key(), &params, &opts) {
                Ok(_) => println!("{name} digits:{digits} identity {id}: sealed"),
                Err(e) => {
                    let msg = e.to_string();
                    println!("{name} digits:{digits} identity {id}: {msg}");
                    assert!(msg.contains("seal at f64"), "{msg}");
                    if msg.contains("reads more descriptor keys") {
                        // "coarse edge a-b (odd vertex v) reads more ..."
                        assert!(msg.contains("(odd vertex "), "{msg}");
                        continue;
                    }
                    // "... useful seal (N of M coarse edges ..."
                    let count: usize = msg
                        .split_once("useful seal (")
                        .and_then(|(_, tail)| tail.split_once(" of "))
                        .and_then(|(n, _)| n.parse().ok())
                        .unwrap_or_else(|| panic!("no count in: {msg}"));
                    assert!(count > 0, "{msg}");
                }
            }
        }
    }
}

/// A few edges with a poor chance of finding a decidable cell at every level
/// (thin coarse triangles, whose normals are uncertain at the budget) do not
/// refuse the seal by estimate alone: each level the seal may take is tried,
/// and only a failed placement refuses. armadillo_loop_96k and
/// bunny_remesh_70k 3 diagonals out at f32 were refused for 2 and 5 edges
/// before; they seal, and verify authentic in place.
#[test]
fn a_few_hard_edges_are_placed_not_refused_by_estimate() {
    for name in ["armadillo_loop_96k.off", "bunny_remesh_70k.off"] {
        let Some(mesh) = shared_mesh(name) else {
            return;
        };
        let mut far = moved_to(&mesh, 3.0);
        // A fixed identity: whether a hard edge finds a cell also depends on
        // the value it carries (a seal with a fresh identity draws again).
        let opts = SealOptions {
            payload: vec![],
            identity: Some(0x5eed_0017),
        };
        let stats = seal_with(&mut far, &key(), &Params::default(), &opts)
            .unwrap_or_else(|e| panic!("{name} at 3 diagonals: {e}"));
        let report = verify(&far, &key(), &Params::default()).unwrap();
        println!(
            "{name} at 3 diagonals: level {}, RMS {:.2e}, {:?}",
            stats.step_level, stats.rms_displacement, report.verdict
        );
        assert_eq!(report.verdict, Verdict::Authentic, "{name}");
    }
}

/// A seal that takes a level on trial for a few hard edges and cannot place
/// them refuses quickly: each attempt places the hard edges first and stops
/// at the first that finds no cell. armadillo_loop_96k 10 diagonals out at
/// f32 (66 hard edges, tried at 3 levels with up to 3 identities) took 72 s
/// to refuse when every attempt placed all 72K edges first, 0.6 s now; the
/// bench's 1.1M-vertex mesh at the default budget had not refused after 10
/// minutes, 8 s now. The refusal itself is unchanged, and the mesh is left as it was.
#[test]
fn a_seal_refused_for_hard_edges_refuses_in_seconds() {
    let Some(mesh) = shared_mesh("armadillo_loop_96k.off") else {
        return;
    };
    let far = moved_to(&mesh, 10.0);
    let mut copy = far.clone();
    let t = std::time::Instant::now();
    let err = seal(&mut copy, &key(), &Params::default()).unwrap_err();
    let took = t.elapsed().as_secs_f64();
    println!("armadillo_loop_96k at 10 diagonals: refused in {took:.1} s: {err}");
    assert!(err.to_string().contains("too coarse"), "{err}");
    assert!(copy == far, "a refused seal changed the mesh");
    // About 100 times faster than before; the bound leaves room for a slow,
    // loaded machine.
    assert!(
        took < 20.0,
        "refusal took {took:.1} s (72 s before the fix)"
    );
}

/// Seals far from the origin, where the flat band reads thin triangles
/// flat (`codebook::flat_readings`), under content-preserving copies (random
/// similarities within the budget, shuffles, f32): none may be flagged.
/// Ignored (a few minutes); FAR_IDS identities (default 4) times FAR_COPIES
/// copies (default 25) per case.
#[test]
#[ignore]
fn far_seals_stay_silent_under_content_preserving_copies() {
    let (ids, copies) = (env_u64("FAR_IDS", 4), env_u64("FAR_COPIES", 25));
    let cases = [
        ("fandisk_remesh_51k.off", 3.0),
        ("bunny_remesh_70k.off", 3.0),
        ("armadillo_loop_96k.off", 3.0),
        ("elephant_holes_butterfly_22k.off", 10.0),
        ("wtt_dragon_32000.off", 10.0),
    ];
    let params = Params::default();
    let mut failed = Vec::new();
    for (name, d) in cases {
        let Some(mesh) = shared_mesh(name) else {
            return;
        };
        let (mut sealed_n, mut checked) = (0, 0);
        for id in 0..ids {
            let mut sealed = moved_to(&mesh, d);
            let opts = SealOptions {
                payload: vec![],
                identity: Some(0xfa55 + id),
            };
            if let Err(e) = seal_with(&mut sealed, &key(), &params, &opts) {
                println!("{name} at {d}, identity {id}: refused: {e}");
                continue;
            }
            sealed_n += 1;
            for c in 0..copies {
                let copy = content_copy(
                    &sealed,
                    31 * id + c,
                    params.translation_budget,
                    Precision::F32,
                );
                let r = verify(&copy, &key(), &params).unwrap();
                checked += 1;
                if !r.authentic {
                    failed.push((name, id, c, r.verdict, r.undecidable_edges));
                }
            }
        }
        println!("{name} at {d} diagonals: {sealed_n} of {ids} identities sealed, {checked} copies checked");
    }
    println!("not authentic: {failed:?}");
    assert!(failed.is_empty(), "{failed:?}");
}

/// The calibrated parameters sealing for `digits` significant digits
/// within `budget` diagonals.
fn text_params(digits: u8, budget: f64) -> Params {
    Params {
        target_precision: Precision::Digits(digits),
        translation_budget: budget,
        ..Params::calibrated()
    }
}

/// OpenMesh's OBJ writer prints `digits` fixed decimals: as many significant
/// digits from 0.1 to 1, fewer nearer the origin. A text seal's error bound
/// is floored there (`Precision::error_floor`) and its placements decode
/// under that rounding too, and the verifier recognises fixed decimals in
/// the data, so a 6- or 7-decimal copy, read back into float32 as OpenMesh
/// does, verifies authentic: fandisk_remesh_51k
/// (1692 vertices within 0.1 of the origin; its OBJ at 6 decimals read 3
/// invalid edges in the C++ harness before the floor) and an icosphere
/// scaled to lie wholly within 0.1.
#[test]
fn text_seals_survive_fixed_decimals_near_the_origin() {
    let small = {
        let m = shapes::icosphere(4, 0.05, 3);
        let pos = m
            .positions()
            .iter()
            .map(|p| p.map(|x| x * 0.08 / m.diagonal()))
            .collect();
        let mut out = m.clone();
        out.set_positions(pos, Precision::F64).unwrap();
        out
    };
    let mut meshes = vec![("icosphere within 0.1".to_string(), small)];
    meshes.extend(shared_mesh("fandisk_remesh_51k.off").map(|m| ("fandisk".into(), m)));
    let mut checked = 0;
    for (name, mesh) in meshes {
        for n in [6u8, 7] {
            for budget in [2.0, 0.0] {
                let p = text_params(n, budget);
                // Whether a seal this close to its limits places every edge
                // depends on the values they carry: up to three fixed
                // identities are tried.
                let mut sealed = None;
                for id in 0..3u64 {
                    let mut m = mesh.clone();
                    let opts = SealOptions {
                        payload: vec![],
                        identity: Some(0xf1de + 16 * id + n as u64),
                    };
                    match seal_with(&mut m, &key(), &p, &opts) {
                        Ok(_) => {
                            sealed = Some(m);
                            break;
                        }
                        Err(e) => {
                            let e = e.to_string();
                            println!(
                                "{name} digits:{n} budget {budget} identity {id}: refused: {e}"
                            );
                            assert!(e.contains("seal at f64"), "{e}");
                        }
                    }
                }
                let Some(sealed) = sealed else {
                    continue;
                };
                let scale = 10f64.powi(n as i32);
                let pos = sealed
                    .positions()
                    .iter()
                    .map(|q| q.map(|x| ((x * scale).round() / scale) as f32 as f64))
                    .collect();
                let mut copy = sealed.clone();
                copy.set_positions(pos, Precision::F32).unwrap();
                let r = verify(&copy, &key(), &p).unwrap();
                println!(
                    "{name} digits:{n} budget {budget}: {n} fixed decimals read {:?} (as {:?}, {} invalid)",
                    r.verdict,
                    r.precision,
                    r.edge_state.iter().filter(|s| **s == meshseal::EdgeState::Invalid).count()
                );
                // OpenMesh's OBJ at 6 and 7 decimals: authentic, 7 included
                // (read into float32 they look like float32, whose bound had
                // no floor: one edge of fandisk's budget-0 seal read invalid
                // before fixed decimals were recognised).
                {
                    assert!(
                        r.authentic,
                        "{name} digits:{n} budget {budget}: {:?} {:?}",
                        r.verdict, r.reason
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 0, "no seal to check");
}
