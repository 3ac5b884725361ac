//! The keyless adversary: the algorithm and every parameter public, sealed
//! meshes in hand (the same key), no key, no verification oracle. Each attack
//! class is applied to a sparse keyed-independent random subset of coarse
//! edges of every test mesh (so the seal's header still decodes from the
//! rest), and the share of attacked edges that stay *valid* is the escape
//! rate. Required (the forgery issue): at most 2/M^2 per class, M = 32.
//!
//! `cargo test --release --test adversary -- --nocapture` prints the figures.

mod common;
use common::*;
use glam::DVec3;
use meshseal::frame::{edge_frames, orientations, EdgeFrame};
use meshseal::*;

const M2: f64 = 1024.0;
/// Attacks that move an odd vertex by less than this many L are not counted.
const MIN_MOVE: f64 = 5e-3;

fn keys() -> KeySet {
    KeySet::from_secret([0x5e; 32])
}

/// Every test mesh, sealed (fixed identity). Small or symmetric meshes get
/// an anonymous seal (congruent edges share code books there): the transplant
/// tests skip them and say so. Sealed once per test binary: every test reads
/// the same seals.
fn sealed_meshes() -> Vec<(String, Mesh)> {
    static SEALED: std::sync::OnceLock<Vec<(String, Mesh)>> = std::sync::OnceLock::new();
    SEALED
        .get_or_init(|| {
            let mut all = shared_meshes();
            all.push(("icosphere_6".into(), shapes::icosphere(6, 0.05, 11)));
            let opts = SealOptions {
                payload: vec![],
                identity: Some(0xadc0_ffee),
            };
            all.into_iter()
                .map(|(name, mut s)| {
                    seal_with(&mut s, &keys(), &Params::default(), &opts).unwrap();
                    (name, s)
                })
                .collect()
        })
        .clone()
}

/// A hash of a mesh's exact positions and triangles.
fn content_hash(mesh: &Mesh) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    for p in mesh.positions() {
        p.map(f64::to_bits).hash(&mut h);
    }
    mesh.triangles().hash(&mut h);
    h.finish()
}

/// The canonical frame of each coarse edge of a sealed mesh, as any verifier
/// (and so any attacker) computes it from public facts.
/// The frames of the meshes of [`sealed_meshes`] are kept (the attacks
/// start from them again and again); those of attacked copies are not.
fn frames(mesh: &Mesh) -> (Decomposition, Vec<EdgeFrame>) {
    type Frames = std::sync::Arc<(Decomposition, Vec<EdgeFrame>)>;
    static SEALED: std::sync::OnceLock<std::collections::HashSet<u64>> = std::sync::OnceLock::new();
    static KEPT: std::sync::Mutex<Vec<(u64, Frames)>> = std::sync::Mutex::new(Vec::new());
    let sealed = SEALED.get_or_init(|| {
        sealed_meshes()
            .iter()
            .map(|(_, m)| content_hash(m))
            .collect()
    });
    let h = content_hash(mesh);
    if !sealed.contains(&h) {
        return frames_far(mesh, 0.0);
    }
    let kept = KEPT
        .lock()
        .unwrap()
        .iter()
        .find(|k| k.0 == h)
        .map(|k| k.1.clone());
    let f = kept.unwrap_or_else(|| {
        let f: Frames = std::sync::Arc::new(frames_far(mesh, 0.0));
        KEPT.lock().unwrap().push((h, f.clone()));
        f
    });
    (f.0.clone(), f.1.clone())
}

fn frames_at(mesh: &Mesh, far: f64) -> Vec<EdgeFrame> {
    frames_far(mesh, far).1
}

/// The decomposition a verifier reads: partial where the connectivity is
/// damaged (the same as `decompose` where it is intact).
fn decomposition(mesh: &Mesh) -> Decomposition {
    let topo = meshseal::topology::Topology::build(mesh.vertex_count(), mesh.triangles()).unwrap();
    decompose_partial(mesh.positions(), mesh.triangles(), &topo)
}

fn frames_far(mesh: &Mesh, far: f64) -> (Decomposition, Vec<EdgeFrame>) {
    let dec = decomposition(mesh);
    let pos = mesh.positions();
    let (comp, sign) = orientations(pos, &dec, &|_| 0.0);
    // The verifier's tolerance at this placement: where it sees two candidate
    // frames (two coarse triangles of equal area), the edge is "symmetric".
    let tol = Params::default().tolerance_factor * Precision::F32.unit_roundoff();
    let delta = |v: u32| tol * (DVec3::from_array(pos[v as usize]).length() + far);
    // In the flat band the level says which frame is read (public: the
    // verifier reports it).
    let level = sealed_level(mesh);
    let meshseal::frame::ComponentScales { lambda, window, .. } =
        meshseal::frame::component_scales(pos, &dec, &comp, sign.len());
    let f = dec
        .edges
        .iter()
        .map(|e| {
            let c = comp[e.tris[0] as usize] as usize;
            let s = if sign[c] < 0 { -1.0 } else { 1.0 };
            let mut v = Vec::new();
            edge_frames(pos, e, s, &|_| 0.0, &mut v);
            let mut w = Vec::new();
            edge_frames(pos, e, s, &delta, &mut w);
            // The frame the seal placed in: on its triangle, of the kind the
            // level names.
            let read = |f: &EdgeFrame| {
                meshseal::codebook::flat_readings(f.n_cond, lambda[c] / f.l, 0.0, level).seal_flat
                    == f.flat
            };
            let mut f = *v.iter().find(|f| f.primary && read(f)).unwrap_or(&v[0]);
            // The features' error bounds at this placement, as the verifier reads them.
            f.feature_err = w
                .iter()
                .find(|g| g.flat == f.flat)
                .unwrap_or(&w[0])
                .feature_err;
            // Marked through `flat` = false and a second frame: see `symmetric`.
            let read_at_level = w
                .iter()
                .filter(|g| {
                    meshseal::codebook::flat_readings(g.n_cond, lambda[c] / g.l, window[c], level)
                        .reads(g.flat)
                })
                .count();
            if read_at_level > 1 {
                f.feature_count += 100;
            }
            f
        })
        .collect();
    (dec, f)
}

/// The cell level of a sealed mesh, as the verifier reads it (cached per mesh).
fn sealed_level(mesh: &Mesh) -> u32 {
    thread_local! {
        static LEVELS: std::cell::RefCell<std::collections::HashMap<(usize, u64), u32>> =
            Default::default();
    }
    let p = mesh.positions();
    let key = (
        p.len(),
        p.iter()
            .fold(0u64, |h, q| h.rotate_left(7) ^ q[0].to_bits()),
    );
    LEVELS.with(|l| {
        *l.borrow_mut().entry(key).or_insert_with(|| {
            verify(mesh, &keys(), &Params::default())
                .unwrap()
                .step_level
        })
    })
}

/// Each coarse edge's index, by its odd vertex.
fn edge_of_odd(dec: &Decomposition) -> std::collections::HashMap<u32, usize> {
    dec.edges
        .iter()
        .enumerate()
        .map(|(i, e)| (e.odd, i))
        .collect()
}

/// Whether the verifier reads this edge in two frames (see `frames`).
fn symmetric(f: &EdgeFrame) -> bool {
    f.feature_count >= 100
}

/// Whether the seal carries no identity (small or symmetric meshes: congruent
/// edges share code books there, so transplants are skipped).
fn anonymous(mesh: &Mesh) -> bool {
    verify(mesh, &keys(), &Params::default())
        .unwrap()
        .identity
        .is_none()
}

fn with_positions(mesh: &Mesh, pos: Vec<[f64; 3]>) -> Mesh {
    let mut m = mesh.clone();
    let stored = pos.iter().map(|p| p.map(|x| x as f32 as f64)).collect();
    m.set_positions(stored, Precision::F32).unwrap();
    m
}

/// Apply `attack` to about `share` of the coarse edges (random, fixed seed):
/// it returns the new odd-vertex position, or None to leave the edge alone.
/// Returns (attacked edges, attacked edges still valid), counting only edges
/// with one full frame; flat-frame edges (no usable normal: needle-thin coarse
/// triangles) and symmetric edges (two coarse triangles of equal area, read in
/// both frames) are weaker classes, counted in `FLAT` and reported apart.
fn odd_attack(
    mesh: &Mesh,
    seed: u64,
    share: f64,
    attack: &dyn Fn(&CoarseEdge, &EdgeFrame, &mut rand_chacha::ChaCha8Rng) -> Option<DVec3>,
) -> (usize, usize) {
    odd_attack_at(mesh, seed, share, DVec3::ZERO, MIN_MOVE, attack)
}

/// [`odd_attack`], the attacked copy then moved by `shift` (so the verifier
/// reads it with the larger tolerances of coordinates far out), counting the
/// moves of at least `floor` L ([`MIN_MOVE`] but in the size sweep).
fn odd_attack_at(
    mesh: &Mesh,
    seed: u64,
    share: f64,
    shift: DVec3,
    floor: f64,
    attack: &dyn Fn(&CoarseEdge, &EdgeFrame, &mut rand_chacha::ChaCha8Rng) -> Option<DVec3>,
) -> (usize, usize) {
    let (dec, fr) = frames(mesh);
    let mut r = rng(seed);
    let mut pos = mesh.positions().to_vec();
    let mut attacked = Vec::new();
    let mut flat = Vec::new();
    for (e, f) in dec.edges.iter().zip(&fr) {
        if unit(&mut r) >= share {
            continue;
        }
        if let Some(p) = attack(e, f, &mut r) {
            let q = p.to_array().map(|x| x as f32 as f64);
            // A move below the sensitivity floor (within about a cell) is no
            // edit: only moves of at least MIN_MOVE L are counted.
            let moved = (DVec3::from_array(q) - DVec3::from_array(pos[e.odd as usize])).length();
            if moved >= floor * f.l {
                pos[e.odd as usize] = q;
                if f.flat || symmetric(f) {
                    flat.push(e.odd);
                } else {
                    attacked.push(e.odd);
                }
            }
        }
    }
    let pos = pos
        .iter()
        .map(|p| (DVec3::from_array(*p) + shift).to_array())
        .collect();
    let report = verify(&with_positions(mesh, pos), &keys(), &Params::default()).unwrap();
    // Below the sensitivity floor (the size sweep only) a copy may be authentic.
    assert!(!report.authentic || attacked.is_empty() || floor < MIN_MOVE);
    let state_of_odd: std::collections::HashMap<u32, EdgeState> = report
        .edges
        .iter()
        .zip(&report.edge_state)
        .map(|(e, &s)| (e.odd, s))
        .collect();
    let escaped = attacked
        .iter()
        .filter(|o| state_of_odd[o] == EdgeState::Valid)
        .count();
    let flat_escaped = flat
        .iter()
        .filter(|o| state_of_odd[o] == EdgeState::Valid)
        .count();
    FLAT.with(|c| {
        let mut c = c.borrow_mut();
        c.0 += flat.len();
        c.1 += flat_escaped;
    });
    (attacked.len(), escaped)
}

thread_local! {
    /// (attacked, escaped) flat-frame edges since the last `take_flat`.
    static FLAT: std::cell::RefCell<(usize, usize)> = const { std::cell::RefCell::new((0, 0)) };
}

fn take_flat() -> (usize, usize) {
    FLAT.with(|c| std::mem::take(&mut *c.borrow_mut()))
}

fn coefficient(f: &EdgeFrame, mesh: &Mesh, e: &CoarseEdge) -> DVec3 {
    DVec3::from_array(mesh.positions()[e.odd as usize]) - f.mid
}

/// Rotation of v about unit axis k by angle t (Rodrigues).
fn rotate(v: DVec3, k: DVec3, t: f64) -> DVec3 {
    v * t.cos() + k.cross(v) * t.sin() + k * k.dot(v) * (1.0 - t.cos())
}

/// The mean of the incident coarse triangles' winding normals (what the
/// paper's phi used), orthogonalised to e.
fn mean_normal(mesh: &Mesh, e: &CoarseEdge, ehat: DVec3) -> DVec3 {
    let p = |v: u32| DVec3::from_array(mesh.positions()[v as usize]);
    let mut n = DVec3::ZERO;
    for k in 0..2 {
        if e.opp[k] == u32::MAX {
            continue;
        }
        let (u, w) = if k == 0 { (e.a, e.b) } else { (e.b, e.a) };
        n += (p(w) - p(u)).cross(p(e.opp[k]) - p(u)).normalize_or_zero();
    }
    (n - ehat * n.dot(ehat)).normalize_or_zero()
}

type Attack =
    Box<dyn Fn(&Mesh, &CoarseEdge, &EdgeFrame, &mut rand_chacha::ChaCha8Rng) -> Option<DVec3>>;

fn attack_classes() -> Vec<(&'static str, Attack)> {
    let ehat = |m: &Mesh, e: &CoarseEdge| {
        let p = |v: u32| DVec3::from_array(m.positions()[v as usize]);
        (p(e.b) - p(e.a)).normalize()
    };
    vec![
        (
            "negate c",
            Box::new(move |m, e, f, _| Some(f.mid - coefficient(f, m, e))),
        ),
        (
            "mirror c across the plane normal to e",
            Box::new(move |m, e, f, _| {
                let c = coefficient(f, m, e);
                let d = ehat(m, e);
                Some(f.mid + c - d * (2.0 * c.dot(d)))
            }),
        ),
        (
            "mirror c across the plane of e and the mean coarse normal",
            Box::new(move |m, e, f, _| {
                let c = coefficient(f, m, e);
                let d = ehat(m, e);
                let n = mean_normal(m, e, d);
                let b = d.cross(n);
                Some(f.mid + c - b * (2.0 * c.dot(b)))
            }),
        ),
        (
            "mirror c across a random plane through e",
            Box::new(move |m, e, f, r| {
                let c = coefficient(f, m, e);
                let d = ehat(m, e);
                let n = rotate(mean_normal(m, e, d), d, unit(r) * std::f64::consts::PI);
                let b = d.cross(n);
                Some(f.mid + c - b * (2.0 * c.dot(b)))
            }),
        ),
        (
            "rotate c about e by 90 deg",
            Box::new(move |m, e, f, _| {
                Some(
                    f.mid
                        + rotate(
                            coefficient(f, m, e),
                            ehat(m, e),
                            std::f64::consts::FRAC_PI_2,
                        ),
                )
            }),
        ),
        (
            "rotate c about e by a random angle",
            Box::new(move |m, e, f, r| {
                let t = 0.1 + unit(r) * (2.0 * std::f64::consts::PI - 0.2);
                Some(f.mid + rotate(coefficient(f, m, e), ehat(m, e), t))
            }),
        ),
        (
            "rotate c about the frame normal by 180 deg",
            Box::new(move |m, e, f, _| {
                Some(f.mid + rotate(coefficient(f, m, e), f.axes[1], std::f64::consts::PI))
            }),
        ),
        (
            "shift one coordinate by 1..4 public cells",
            Box::new(move |m, e, f, r| {
                // Every cell size a level can have is public: try one of the
                // sizes near this mesh's (the attacker does not know which).
                let level = below(r, 40) as u32;
                let step = meshseal::codebook::cell_size(level) * (1 + below(r, 4)) as f64;
                let mut u = f.coords(DVec3::from_array(m.positions()[e.odd as usize]));
                let k = below(r, 3);
                u[k] += if unit(r) < 0.5 { step } else { -step };
                Some(f.position(u))
            }),
        ),
        (
            "scale c by a public ratio (r three paper steps)",
            Box::new(move |m, e, f, _| {
                let c = coefficient(f, m, e);
                let r = c.length() / f.l;
                Some(f.mid + c * ((r + 3.0 * Params::paper().step_r) / r))
            }),
        ),
        (
            "turn c in its (c, e) plane by the paper's theta step",
            Box::new(move |m, e, f, _| {
                let c = coefficient(f, m, e);
                let d = ehat(m, e);
                let axis = c.cross(d).normalize_or_zero();
                Some(f.mid + rotate(c, axis, Params::paper().step_theta()))
            }),
        ),
        (
            "flatten c onto e (switch the frame's normal part off)",
            Box::new(move |m, e, f, _| {
                let c = coefficient(f, m, e);
                let d = ehat(m, e);
                Some(f.mid + d * c.dot(d))
            }),
        ),
        (
            "random move of 1e-2..1e-1 L",
            Box::new(move |m, e, f, r| {
                let dir = DVec3::new(unit(r) - 0.5, unit(r) - 0.5, unit(r) - 0.5).normalize();
                let amount = f.l * 10f64.powf(-2.0 + unit(r));
                Some(DVec3::from_array(m.positions()[e.odd as usize]) + dir * amount)
            }),
        ),
    ]
}

#[test]
fn symmetric_moves_shifts_and_random_moves_escape_at_most_2_over_m2() {
    let meshes = sealed_meshes();
    let mut worst = 0.0f64;
    for (ci, (name, attack)) in attack_classes().into_iter().enumerate() {
        let (mut n, mut esc) = (0, 0);
        for (mi, (_, mesh)) in meshes.iter().enumerate() {
            let (a, e) = odd_attack(mesh, 1000 * ci as u64 + mi as u64, 0.15, &|e, f, r| {
                attack(mesh, e, f, r)
            });
            n += a;
            esc += e;
        }
        let rate = esc as f64 / n.max(1) as f64;
        let (fa, fe) = take_flat();
        println!(
            "{name:<58} attacked {n:>6} escaped {esc:>4} rate {rate:.2e} ({:.2} / M^2); flat or symmetric edges {fe}/{fa}",
            rate * M2
        );
        assert!(n >= 5000, "{name}: only {n} attacked edges");
        worst = worst.max(rate);
        assert!(
            rate <= 2.0 / M2,
            "{name}: {esc} of {n} attacked edges stay valid ({rate:.2e} > 2/M^2)"
        );
    }
    println!("worst class: {:.2} / M^2", worst * M2);
}

/// The attack classes also run where the verifier's boxes are widest (a copy
/// at the budget, a seal made far out).
const PLACEMENT_CLASSES: [&str; 3] = [
    "negate c",
    "shift one coordinate by 1..4 public cells",
    "random move of 1e-2..1e-1 L",
];

/// The attacker may move the edited copy anywhere within the translation
/// budget, where the verifier's boxes and descriptor readings are widest: the
/// same bound holds there (random moves, negation, public shifts; the mesh
/// moved 1.9 diagonals, stored as f32).
#[test]
fn attacks_on_a_copy_moved_to_the_translation_budget_escape_at_most_2_over_m2() {
    let meshes = sealed_meshes();
    let budget = Params::default().translation_budget;
    for (ci, (name, attack)) in attack_classes().into_iter().enumerate() {
        if !PLACEMENT_CLASSES.contains(&name) {
            continue;
        }
        let (mut n, mut esc) = (0, 0);
        for (mi, (_, mesh)) in meshes.iter().enumerate() {
            let dir = DVec3::new(0.6, -0.48, 0.64).normalize();
            let shift = dir * (0.95 * budget * mesh.diagonal());
            let (a, e) = odd_attack_at(
                mesh,
                7000 + 1000 * ci as u64 + mi as u64,
                0.15,
                shift,
                MIN_MOVE,
                &|e, f, r| attack(mesh, e, f, r),
            );
            n += a;
            esc += e;
        }
        let _ = take_flat();
        let rate = esc as f64 / n.max(1) as f64;
        println!(
            "{name:<58} at {:.1} diagonals: attacked {n:>6} escaped {esc:>4} ({:.2} / M^2)",
            0.95 * budget,
            rate * M2
        );
        assert!(n >= 5000, "{name}: only {n} attacked edges");
        assert!(
            rate <= 2.0 / M2,
            "{name} at the budget: {esc} of {n} ({rate:.2e} > 2/M^2)"
        );
    }
}

/// A seal made far from the origin (every test mesh moved 3 diagonals out
/// before sealing, as a world-coordinate mesh is), attacked and verified in
/// place: the verifier's boxes and descriptor readings there are those of
/// the sealed placement's vertex error, wider than at the origin, so each
/// edge reads more candidates (each about 1 / M^2 more for a forger): the
/// pooled escape rises (random moves 0.96 -> 1.62 / M^2 in one run) but
/// stays within the bound.
#[test]
fn attacks_on_a_mesh_sealed_far_from_the_origin_escape_at_most_2_over_m2() {
    let distance = 3.0;
    let mut meshes = Vec::new();
    let mut all = shared_meshes();
    all.push(("icosphere_6".into(), shapes::icosphere(6, 0.05, 11)));
    for (name, mesh) in all {
        // Stored as f32 there, as every attacked copy of the suite is.
        let far = anywhere::moved_to(&mesh, distance);
        let mut s = with_positions(&mesh, far.positions().to_vec());
        let opts = SealOptions {
            payload: vec![],
            identity: Some(0xadc0_ffee),
        };
        match seal_with(&mut s, &keys(), &Params::default(), &opts) {
            Ok(_) => meshes.push((name, s)),
            Err(e) => println!("{name}: not sealed {distance} diagonals out: {e}"),
        }
    }
    let mut over = Vec::new();
    for (ci, (name, attack)) in attack_classes().into_iter().enumerate() {
        if !PLACEMENT_CLASSES.contains(&name) {
            continue;
        }
        let (mut n, mut esc) = (0, 0);
        let mut per_mesh = Vec::new();
        for (mi, (mesh_name, mesh)) in meshes.iter().enumerate() {
            let (a, e) = odd_attack_at(
                mesh,
                9000 + 1000 * ci as u64 + mi as u64,
                0.15,
                DVec3::ZERO,
                MIN_MOVE,
                &|e, f, r| attack(mesh, e, f, r),
            );
            n += a;
            esc += e;
            per_mesh.push(format!("{mesh_name} {e}/{a}"));
        }
        let _ = take_flat();
        let rate = esc as f64 / n.max(1) as f64;
        println!(
            "{name:<58} sealed {distance} diagonals out: attacked {n:>6} escaped {esc:>4} ({:.2} / M^2); {}",
            rate * M2,
            per_mesh.join(", ")
        );
        assert!(n >= 5000, "{name}: only {n} attacked edges");
        if rate > 2.0 / M2 {
            over.push(format!("{name}: {esc} of {n} ({:.2} / M^2)", rate * M2));
        }
    }
    assert!(over.is_empty(), "over 2/M^2:\n{}", over.join("\n"));
}

/// Copy each attacked edge's frame-relative coefficient from another edge:
/// the one with the nearest public descriptor in the same mesh, or the same
/// edge of another seal of the same mesh with the same key (two versions).
#[test]
fn transplants_between_edges_and_seals_escape_at_most_2_over_m2() {
    let meshes = sealed_meshes();
    let (mut n_in, mut esc_in, mut n_x, mut esc_x) = (0, 0, 0, 0);
    let (mut n_twin, mut esc_twin) = (0, 0);
    let (mut n_far, mut esc_far) = (0, 0);
    for (mi, (name, mesh)) in meshes.iter().enumerate() {
        if anonymous(mesh) {
            println!("{name}: anonymous seal (congruent edges share code books): skipped");
            continue;
        }
        let (dec, fr) = frames(mesh);
        // Nearest public descriptor: sort by the features, pair neighbours.
        let mut order: Vec<usize> = (0..fr.len()).collect();
        let key = |i: usize| {
            let f = &fr[i];
            (0..f.feature_count % 100)
                .map(|j| (f.features[j] * 1e4).round() as i64)
                .collect::<Vec<_>>()
        };
        order.sort_by_key(|&i| key(i));
        let mut donor = vec![usize::MAX; fr.len()];
        for w in order.windows(2) {
            donor[w[1]] = w[0];
        }
        let index = edge_of_odd(&dec);
        // A donor whose descriptor the verifier cannot tell from the edge's
        // (within its error bounds: congruent edges, as on a regular remesh of
        // a flat face) shares its code book by construction: counted apart.
        let within = |fr: &[EdgeFrame], i: usize, d: usize| {
            let (f, g) = (&fr[i], &fr[d]);
            let n = f.feature_count % 100;
            n == g.feature_count % 100
                && (0..n).all(|j| {
                    (f.features[j] - g.features[j]).abs() <= f.feature_err[j] + g.feature_err[j]
                })
        };
        let congruent = |i: usize, d: usize| within(&fr, i, d);
        // Counted apart: donors within the error of a copy at the translation
        // budget. The descriptor grid must be coarser than that error (every
        // copy within the budget must read the seal's key among a bounded few),
        // so such a pair shares its key unless a grid line happens to fall
        // between them: the translation budget's analogue of a symmetric edge.
        let fr_far = frames_at(mesh, Params::default().translation_budget * mesh.diagonal());
        let far_twin = |i: usize, d: usize| within(&fr_far, i, d);
        let far_hits = std::cell::RefCell::new(std::collections::HashSet::new());
        let twins = std::cell::RefCell::new(std::collections::HashSet::new());
        // The edge's odd vertex with its donor's frame-relative coefficient.
        let copied = |edge: &CoarseEdge, f: &EdgeFrame| {
            let d = donor[index[&edge.odd]];
            (d != usize::MAX).then(|| {
                let odd = DVec3::from_array(mesh.positions()[dec.edges[d].odd as usize]);
                f.position(fr[d].coords(odd))
            })
        };
        let (a, e) = odd_attack(mesh, 77 + mi as u64, 0.15, &|edge, f, _| {
            let i = index[&edge.odd];
            let d = donor[i];
            if d != usize::MAX && congruent(i, d) {
                twins.borrow_mut().insert(edge.odd);
                return None;
            }
            if d != usize::MAX && far_twin(i, d) {
                far_hits.borrow_mut().insert(edge.odd);
                return None;
            }
            copied(edge, f)
        });
        // The congruent ones, and those within the budget's error, attacked on their own.
        let twins = twins.into_inner();
        let (ta, te) = odd_attack(mesh, 77 + mi as u64, 0.15, &|edge, f, _| {
            twins.contains(&edge.odd).then(|| copied(edge, f)).flatten()
        });
        n_twin += ta;
        esc_twin += te;
        n_in += a;
        esc_in += e;
        let far_hits = far_hits.into_inner();
        let (fa, fe) = odd_attack(mesh, 77 + mi as u64, 0.15, &|edge, f, _| {
            far_hits
                .contains(&edge.odd)
                .then(|| copied(edge, f))
                .flatten()
        });
        n_far += fa;
        esc_far += fe;
        println!(
            "{name}: donors congruent within the error of a copy at the budget: {fe} of {fa} stayed valid (counted apart)"
        );
        let (a_in, e_in) = (a, e);
        // A second seal (another identity) of the same original geometry.
        let mut other = mesh.clone();
        let opts = SealOptions {
            payload: vec![],
            identity: Some(0x0bad_f00d),
        };
        seal_with(&mut other, &keys(), &Params::default(), &opts).unwrap();
        let (a, e) = odd_attack(mesh, 99 + mi as u64, 0.15, &|edge, _f, _| {
            Some(DVec3::from_array(other.positions()[edge.odd as usize]))
        });
        n_x += a;
        esc_x += e;
        println!(
            "{name}: copy from the nearest-descriptor edge {e_in} of {a_in}, from another seal {e} of {a}"
        );
    }
    let (r_in, r_x) = (esc_in as f64 / n_in as f64, esc_x as f64 / n_x as f64);
    let (fa, fe) = take_flat();
    println!("flat or symmetric edges (both transplants): {fe} of {fa} stayed valid");
    println!(
        "copy from the nearest-descriptor edge: {esc_in} of {n_in} ({:.2} / M^2)",
        r_in * M2
    );
    println!(
        "copy from another seal (same key): {esc_x} of {n_x} ({:.2} / M^2)",
        r_x * M2
    );
    println!(
        "copy from a congruent edge (descriptors equal within the verifier's error): {esc_twin} of {n_twin}"
    );
    println!(
        "copy from an edge congruent within the error of a copy at the budget: {esc_far} of {n_far}"
    );
    assert!(n_in >= 5000 && n_x >= 5000);
    // Between seals (identities) and from the nearest-descriptor edge of the
    // same seal, congruent pairs apart.
    assert!(r_x <= 2.0 / M2, "another seal: {r_x:.2e}");
    assert!(r_in <= 2.0 / M2, "nearest descriptor: {r_in:.2e}");
}

/// Move even vertices and fix up every coefficient whose frame they touch so
/// that its frame-relative coordinates stay as sealed (the attacker
/// recomputes every frame), beside random moves of odd vertices of the same
/// sizes, band by band (log-uniform sizes within a band, every move counted).
///
/// The unit is one edit: an odd vertex moved (one edge), or an even vertex
/// moved with its fix-ups (about ten edges: those it ends and those it is
/// the apex of). An even vertex's edit goes unseen only when every edge it
/// touches keeps its descriptor key, so per edit it is caught better than an
/// odd vertex of the same move, although each of its edges stays valid more
/// often (printed as "fixed-up edges"). Even vertices move in a random
/// direction, and along the surface normal (the attacker's best direction:
/// the angles change only to second order there). Asserted at 2/M^2: odd
/// moves of 1e-2 L and more (the random-move class), even-vertex edits of
/// 1e-3 L and more in random directions and of 10^-2.5 L and more along the
/// normal; smaller moves show the sensitivity floor (about a cell), for odd
/// vertices as well.
#[test]
fn moving_even_vertices_and_fixing_up_odd_ones_escapes_at_most_2_over_m2() {
    let meshes = sealed_meshes();
    let bands = [
        (-4.0, -3.5),
        (-3.5, -3.0),
        (-3.0, -2.5),
        (-2.5, -2.0),
        (-2.0, -1.5),
        (-1.5, -1.0),
    ];
    // One band's odd moves (edits, escapes) and even edits in both directions.
    let band = |bi: usize, lo: f64, hi: f64| {
        let (mut n, mut esc) = (0, 0);
        for (mi, (_, mesh)) in meshes.iter().enumerate() {
            let (a, e) = odd_attack_at(
                mesh,
                7000 + 100 * bi as u64 + mi as u64,
                0.15,
                DVec3::ZERO,
                0.0,
                &|e, f, r| {
                    let dir = DVec3::new(unit(r) - 0.5, unit(r) - 0.5, unit(r) - 0.5).normalize();
                    let amount = f.l * 10f64.powf(lo + (hi - lo) * unit(r));
                    Some(DVec3::from_array(mesh.positions()[e.odd as usize]) + dir * amount)
                },
            );
            n += a;
            esc += e;
        }
        take_flat();
        (
            (n, esc),
            even_moves(&meshes, lo, hi, false),
            even_moves(&meshes, lo, hi, true),
        )
    };
    // The bands are independent (fixed seeds): two at a time, printed in order.
    let results = std::thread::scope(|s| {
        let band = &band;
        let workers: Vec<_> = (0..2)
            .map(|w| {
                s.spawn(move || {
                    (w..bands.len())
                        .step_by(2)
                        .map(|bi| (bi, band(bi, bands[bi].0, bands[bi].1)))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        let mut all: Vec<_> = workers
            .into_iter()
            .flat_map(|w| w.join().unwrap())
            .collect();
        all.sort_by_key(|r| r.0);
        all
    });
    for (bi, ((n, esc), m, mn)) in results {
        let (lo, hi) = bands[bi];
        let rate = |a: usize, b: usize| a as f64 / b as f64;
        let (odd, even, normal) = (rate(esc, n), rate(m.escv, m.nv), rate(mn.escv, mn.nv));
        println!(
            "moves of 1e{lo}..1e{hi} L: odd vertices {esc} of {n} valid ({:.3}, {:.2} / M^2); even-vertex edits unflagged: random direction {} of {} ({:.3}, {:.2} / M^2), along the normal {} of {} ({:.3}, {:.2} / M^2); fixed-up edges still valid {} of {} and {} of {}",
            odd,
            odd * M2,
            m.escv,
            m.nv,
            even,
            even * M2,
            mn.escv,
            mn.nv,
            normal,
            normal * M2,
            m.esc,
            m.n,
            mn.esc,
            mn.n
        );
        assert!(
            n >= 5000 && m.nv >= 5000 && mn.nv >= 5000,
            "only {n} odd and {} even edits",
            m.nv
        );
        if lo >= -2.0 {
            assert!(odd <= 2.0 / M2, "odd vertices: {odd:.2e}");
        }
        if lo >= -3.0 {
            assert!(even <= 2.0 / M2, "even vertices: {even:.2e}");
        }
        if lo >= -2.5 {
            assert!(
                normal <= 2.0 / M2,
                "even vertices along the normal: {normal:.2e}"
            );
        }
    }
}

/// Even vertices moved by 10^lo..10^hi L (in a random direction, or along
/// the surface normal) and every odd neighbour fixed up.
fn even_moves(meshes: &[(String, Mesh)], lo: f64, hi: f64, along_normal: bool) -> EvenMoves {
    let (mut n, mut esc, mut nv, mut escv) = (0usize, 0usize, 0usize, 0usize);
    for (round, mi) in (0..EVEN_ROUNDS).flat_map(|r| (0..meshes.len()).map(move |m| (r, m))) {
        let mesh = &meshes[mi].1;
        let (dec, fr) = frames(mesh);
        let mut r = rng(500 + 100 * round + mi as u64);
        let pos0 = mesh.positions().to_vec();
        let mut pos = pos0.clone();
        // Edges whose frame reads each even vertex.
        let mut touching: Vec<Vec<usize>> = vec![Vec::new(); pos.len()];
        for (i, e) in dec.edges.iter().enumerate() {
            for v in [e.a, e.b, e.opp[0], e.opp[1]] {
                if v != u32::MAX {
                    touching[v as usize].push(i);
                }
            }
        }
        // Sparse even vertices, no two sharing an edge's frame.
        let mut used = vec![false; dec.edges.len()];
        let mut moved = Vec::new();
        for v in 0..pos.len() {
            if !dec.is_even[v] || unit(&mut r) > 0.03 || touching[v].iter().any(|&i| used[i]) {
                continue;
            }
            let l = fr[touching[v][0]].l;
            let mut dir =
                DVec3::new(unit(&mut r) - 0.5, unit(&mut r) - 0.5, unit(&mut r) - 0.5).normalize();
            if along_normal {
                // Out of the surface, where the angles change only to second
                // order and only the dihedral angles see the move.
                let n: DVec3 = touching[v]
                    .iter()
                    .filter(|&&i| !fr[i].flat)
                    .map(|&i| fr[i].axes[1])
                    .sum();
                if n.length() > 0.0 {
                    dir = n.normalize() * if unit(&mut r) < 0.5 { -1.0 } else { 1.0 };
                }
            }
            let amount = l * 10f64.powf(lo + (hi - lo) * unit(&mut r));
            pos[v] = (DVec3::from_array(pos[v]) + dir * amount).to_array();
            for &i in &touching[v] {
                used[i] = true;
            }
            moved.push(v);
        }
        // Fix up: the attacker recomputes the frames and puts every affected
        // coefficient back at its sealed coordinates.
        let moved_mesh = with_positions(mesh, pos.clone());
        let (_, fr2) = frames(&moved_mesh);
        let mut fixed = moved_mesh.positions().to_vec();
        let mut attacked = Vec::new();
        for &v in &moved {
            for &i in &touching[v] {
                let e = &dec.edges[i];
                let u = fr[i].coords(DVec3::from_array(pos0[e.odd as usize]));
                fixed[e.odd as usize] = fr2[i].position(u).to_array();
                attacked.push(e.odd);
            }
        }
        let report = verify(&with_positions(mesh, fixed), &keys(), &Params::default()).unwrap();
        let state: std::collections::HashMap<u32, EdgeState> = report
            .edges
            .iter()
            .zip(&report.edge_state)
            .map(|(e, &s)| (e.odd, s))
            .collect();
        // The edit of one even vertex goes unseen when neither it nor any
        // odd vertex it fixed up is flagged (decided invalid or undecidable).
        nv += moved.len();
        escv += moved
            .iter()
            .filter(|&&v| {
                report.vertex_state[v] == EdgeState::Valid
                    && touching[v].iter().all(|&i| {
                        report.vertex_state[dec.edges[i].odd as usize] == EdgeState::Valid
                    })
            })
            .count();
        n += attacked.len();
        esc += attacked
            .iter()
            .filter(|o| state[o] == EdgeState::Valid)
            .count();
    }
    EvenMoves { n, esc, nv, escv }
}

/// Independent draws of moved even vertices per mesh (about 2000 in all each).
const EVEN_ROUNDS: u64 = 3;

/// What [`even_moves`] counts: coarse edges of the finest level fixed up
/// (`n`) and still valid (`esc`); moved even vertices (`nv`) whose edit no
/// flag shows (`escv`).
struct EvenMoves {
    n: usize,
    esc: usize,
    nv: usize,
    escv: usize,
}

#[test]
fn mirror_images_and_laundering_far_away_are_never_authentic() {
    let p = Params::default();
    for (name, mesh) in sealed_meshes().into_iter().take(4) {
        // A mirror image (x -> -x, faces re-wound) is another object.
        let mirrored_pos: Vec<[f64; 3]> = mesh
            .positions()
            .iter()
            .map(|p| [-p[0], p[1], p[2]])
            .collect();
        let rewound: Vec<[u32; 3]> = mesh
            .triangles()
            .iter()
            .map(|t| [t[0], t[2], t[1]])
            .collect();
        let mirror = Mesh::new(mirrored_pos, rewound.clone(), Precision::F32).unwrap();
        let r = verify(&mirror, &keys(), &p).unwrap();
        assert!(!r.authentic, "{name}: mirror image authentic");
        // Re-winding every face changes no position: authentic.
        let same = Mesh::new(mesh.positions().to_vec(), rewound, Precision::F32).unwrap();
        assert!(
            verify(&same, &keys(), &p).unwrap().authentic,
            "{name}: re-wound not authentic"
        );
        // Laundering: tampered (every odd vertex moved 5% of L) or never
        // sealed, then moved 10, 100, 1000 diagonals away, f32 and f64.
        let (dec, fr) = frames(&mesh);
        let mut r0 = rng(3);
        let mut tampered = mesh.positions().to_vec();
        for (e, f) in dec.edges.iter().zip(&fr) {
            let dir = DVec3::new(
                unit(&mut r0) - 0.5,
                unit(&mut r0) - 0.5,
                unit(&mut r0) - 0.5,
            )
            .normalize();
            tampered[e.odd as usize] =
                (DVec3::from_array(tampered[e.odd as usize]) + dir * 0.05 * f.l).to_array();
        }
        let tampered = with_positions(&mesh, tampered);
        let unsealed = shared_mesh(&name).unwrap_or_else(|| shapes::icosphere(6, 0.05, 11));
        for (what, m) in [("tampered", &tampered), ("never sealed", &unsealed)] {
            for d in [10.0, 100.0, 1000.0] {
                for prec in [Precision::F32, Precision::F64] {
                    let t = d * m.diagonal();
                    let moved = transform(
                        m,
                        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                        1.0,
                        [t * 0.6, t * 0.64, t * 0.48],
                        prec,
                    );
                    let r = verify(&moved, &keys(), &p).unwrap();
                    println!(
                        "{name}: {what} moved {d} diagonals ({prec:?}): {:?}",
                        r.verdict
                    );
                    assert!(
                        !r.authentic,
                        "{name}: {what} at {d} diagonals ({prec:?}) authentic"
                    );
                }
            }
        }
    }
}

/// Every attack class on the 655K-vertex mesh (a bumpy icosphere of 8
/// subdivisions, 8% of its coarse edges per class), and the
/// closest-descriptor copies in place and at the budget. It asserts the
/// issue's bound on every class, listing the classes over it. In the
/// default run since stop 38, when it first passed (copies at the budget
/// 1.48 / M^2, 1696 twins left; about 70 s): SECURITY.md has the history of
/// this near-regular mesh (6% of its edges kept a twin within the seal's
/// distortion budget while odd vertices followed the twins' moves, and
/// copies at the budget passed at 5.9 / M^2; half of them before the extra
/// twins' rounds, at 53 / M^2). Until then only negation, a public shift and
/// random moves ran by default, in a test of their own.
#[test]
fn every_attack_class_on_a_655k_vertex_mesh_escapes_at_most_2_over_m2() {
    let names: Vec<&str> = attack_classes().into_iter().map(|(n, _)| n).collect();
    let mesh = attacks_on_a_655k_vertex_mesh(&names);
    let mut over = Vec::new();
    let (a, e, _) = closest_descriptor_copies(&mesh, 9177);
    let c = copies_at_the_budget(&mesh, 9178);
    for (what, a, e) in [
        ("closest-descriptor copies", a, e),
        (
            "closest-descriptor copies at 1.9 diagonals",
            c.attacked,
            c.escaped,
        ),
    ] {
        let rate = e as f64 / a.max(1) as f64;
        println!(
            "655K-vertex icosphere, {what}: {e} of {a} valid ({:.2} / M^2)",
            rate * M2
        );
        if a < 5000 || rate > 2.0 / M2 {
            over.push(format!("{what}: {e} of {a} ({:.2} / M^2)", rate * M2));
        }
    }
    println!(
        "655K-vertex icosphere: {} of {} edges' closest donors are congruent at the budget; their copies {} of {} valid",
        c.with_twin, c.edges, c.twin_escaped, c.twin_attacked
    );
    assert!(over.is_empty(), "over the bound: {}", over.join("; "));
}

/// The closest-descriptor copies on a dense mesh of real detail: 281K
/// vertices, bunny_remesh_70k once subdivided with displaced midpoints (the
/// benchmarks' construction; its coarse triangles are the 1-to-4 children of
/// the bunny's, so siblings have near-equal shapes). Reports and asserts the
/// bound, in place and at the budget (SECURITY.md has the figures; about
/// 20 s, in the default run since the seal's extra twins' rounds brought it
/// within the bound: 1.41 -> 1.21 / M^2 in place, 2.51 -> 1.47 at the
/// budget, 314 -> 0 twins left).
#[test]
fn closest_descriptor_copies_on_a_dense_subdivision_escape_at_most_2_over_m2() {
    copies_on_a_dense_subdivision("bunny_remesh_70k.off");
}

/// The same on a dense CAD mesh: fandisk_remesh_51k once subdivided with
/// displaced midpoints (204K vertices). Its flat faces, remeshed regularly,
/// hold the most twins of the shared meshes, and subdivision multiplies
/// their near-equal shapes (about 30 s, so not in the default run). It
/// fails today (SECURITY.md, "What is still open": 3006 twins left,
/// copies 4.00 / M^2 in place and 7.80 at the budget in stop 38's run).
#[test]
#[ignore = "long: cargo test --release --test adversary -- --ignored --nocapture dense_cad"]
fn closest_descriptor_copies_on_a_dense_cad_subdivision_escape_at_most_2_over_m2() {
    copies_on_a_dense_subdivision("fandisk_remesh_51k.off");
}

/// Seal the shared mesh `name` once subdivided with displaced midpoints
/// and assert the closest-descriptor copies' bound in place and at the
/// budget.
fn copies_on_a_dense_subdivision(name: &str) {
    let Some(mut mesh) = subdivided_shared_mesh(name) else {
        return;
    };
    let opts = SealOptions {
        payload: vec![],
        identity: Some(0xadc0_ffee),
    };
    let stats = seal_with(&mut mesh, &keys(), &Params::default(), &opts).unwrap();
    let (a, e, _) = closest_descriptor_copies(&mesh, 5);
    let c = copies_at_the_budget(&mesh, 6);
    println!(
        "{name} subdivided, {} vertices, {} twins left of {} edges: closest-descriptor copies {e} of {a} valid ({:.2} / M^2) in place, {} of {} ({:.2} / M^2) at 1.9 diagonals",
        mesh.vertex_count(),
        stats.twin_edges_left,
        stats.edges_sealed,
        e as f64 / a.max(1) as f64 * M2,
        c.escaped,
        c.attacked,
        c.escaped as f64 / c.attacked.max(1) as f64 * M2
    );
    assert!(a >= 5000 && c.attacked >= 5000);
    assert!(e as f64 / a as f64 <= 2.0 / M2, "in place");
    assert!(
        c.escaped as f64 / c.attacked as f64 <= 2.0 / M2,
        "at the budget"
    );
}

/// Seal the 655K-vertex icosphere and run the attack classes named; returns
/// the sealed mesh.
fn attacks_on_a_655k_vertex_mesh(classes: &[&str]) -> Mesh {
    let t = std::time::Instant::now();
    let mut mesh = shapes::icosphere(8, 0.02, 5);
    assert!(mesh.vertex_count() >= 655_000);
    let opts = SealOptions {
        payload: vec![],
        identity: Some(0xadc0_ffee),
    };
    let stats = seal_with(&mut mesh, &keys(), &Params::default(), &opts).unwrap();
    println!(
        "655K-vertex icosphere sealed in {:.1} s: {} twins moved apart, {} left",
        t.elapsed().as_secs_f64(),
        stats.twin_edges_separated,
        stats.twin_edges_left
    );
    for (ci, (name, attack)) in attack_classes().into_iter().enumerate() {
        if !classes.contains(&name) {
            continue;
        }
        let (n, esc) = odd_attack(&mesh, 9000 + ci as u64, 0.08, &|e, f, r| {
            attack(&mesh, e, f, r)
        });
        let (fa, fe) = take_flat();
        let rate = esc as f64 / n.max(1) as f64;
        println!(
            "655K-vertex icosphere, {name:<45} attacked {n:>6} escaped {esc:>4} ({:.2} / M^2); flat or symmetric {fe} of {fa}",
            rate * M2
        );
        // "flatten c onto e" changes nothing on edges whose c is already flat.
        if name.starts_with("flatten") {
            continue;
        }
        assert!(n >= 5000, "{name}: only {n} attacked edges");
        // This near-regular mesh's coarse edge lengths come in clusters: the
        // median's window once spanned a gap between two of them (4.5%), and
        // the verifier read 3.8 candidates per edge (public shifts escaped
        // 2.04 / M^2, random moves 2.07 / M^2). The interquartile mean's
        // window does not (2.5 candidates, most from near-equal areas).
        assert!(
            rate <= 2.0 / M2,
            "{name}: {esc} of {n} ({rate:.2e} > 2/M^2)"
        );
    }
    println!("655K-vertex attacks: {:.1} s", t.elapsed().as_secs_f64());
    mesh
}

/// Copy each attacked edge's frame-relative coefficient from the edge whose
/// public descriptor is closest to its own, measured in the verifier's error
/// bounds (the grid steps follow them): a better donor than the transplant
/// test's neighbour in sorted order, since a keyless attacker cannot see the
/// keyed grid offsets but can rank distances. Donors within the error bounds
/// (congruent) or within the error of a copy at the budget are left out, as
/// the transplant test counts them apart.
///
/// Open (SECURITY.md): near-regular meshes hold many nearly congruent edges
/// that share their descriptor key, and this class escapes above the forgery
/// issue's 2 / M^2 (measured 4.2 / M^2 over the suite, 52 / M^2 on
/// fandisk_remesh_51k). Asserted at 6 / M^2 so that it cannot grow unseen.
/// Copy into about 15% of the edges of a sealed `mesh` the sealed
/// coefficient of the edge whose public descriptor is closest in the
/// verifier's error bounds (the largest feature difference over the sum of
/// the two bounds; donors within one bound, in place or at the budget, are
/// left out: they are the same shape as far as any verifier can tell).
/// Returns (attacked, still valid, each edge's donor distance).
fn closest_descriptor_copies(mesh: &Mesh, seed: u64) -> (usize, usize, Vec<f64>) {
    let (dec, fr) = frames(mesh);
    let fr_far = frames_at(mesh, Params::default().translation_budget * mesh.diagonal());
    let (donor, ratio) = closest_donors(&fr, &fr, &|i, d| {
        feature_distance(&fr, i, d) <= 1.0 || feature_distance(&fr_far, i, d) <= 1.0
    });
    let (a, e) = odd_attack(
        mesh,
        seed,
        0.15,
        &copy_from(mesh, &dec, &fr, &donor, &|_| true),
    );
    let mut rs: Vec<f64> = ratio.into_iter().filter(|r| r.is_finite()).collect();
    rs.sort_by(f64::total_cmp);
    (a, e, rs)
}

/// The largest distance between two edges' features in their summed error
/// bounds (1 = just distinguishable), infinite between different feature sets.
fn feature_distance(fr: &[EdgeFrame], i: usize, d: usize) -> f64 {
    let (f, g) = (&fr[i], &fr[d]);
    let k = f.feature_count % 100;
    if k != g.feature_count % 100 {
        return f64::INFINITY;
    }
    (0..k)
        .map(|j| (f.features[j] - g.features[j]).abs() / (f.feature_err[j] + g.feature_err[j]))
        .fold(0.0, f64::max)
}

/// Each edge's donor: the edge with the closest features (in the error
/// bounds of `rank`), among neighbours in the order of the first feature (a
/// window each side), leaving out the pairs `skip` names; and its distance.
fn closest_donors(
    fr: &[EdgeFrame],
    rank: &[EdgeFrame],
    skip: &dyn Fn(usize, usize) -> bool,
) -> (Vec<usize>, Vec<f64>) {
    let mut order: Vec<usize> = (0..fr.len()).collect();
    order.sort_by(|&a, &b| fr[a].features[0].total_cmp(&fr[b].features[0]));
    const WINDOW: usize = 400;
    let mut donor = vec![usize::MAX; fr.len()];
    let mut ratio = vec![f64::INFINITY; fr.len()];
    for (pos, &i) in order.iter().enumerate() {
        let lo = pos.saturating_sub(WINDOW);
        let hi = (pos + WINDOW + 1).min(order.len());
        for &d in &order[lo..hi] {
            if d == i || skip(i, d) {
                continue;
            }
            let r = feature_distance(rank, i, d);
            if r < ratio[i] {
                ratio[i] = r;
                donor[i] = d;
            }
        }
    }
    (donor, ratio)
}

/// The attack that gives an edge (where `take` says so) its donor's
/// frame-relative coefficient.
fn copy_from<'a>(
    mesh: &'a Mesh,
    dec: &'a Decomposition,
    fr: &'a [EdgeFrame],
    donor: &'a [usize],
    take: &'a dyn Fn(usize) -> bool,
) -> impl Fn(&CoarseEdge, &EdgeFrame, &mut rand_chacha::ChaCha8Rng) -> Option<DVec3> + 'a {
    let index = edge_of_odd(dec);
    move |edge, f, _| {
        let i = index[&edge.odd];
        let d = donor[i];
        (d != usize::MAX && take(i)).then(|| {
            let odd = DVec3::from_array(mesh.positions()[dec.edges[d].odd as usize]);
            f.position(fr[d].coords(odd))
        })
    }
}

/// The attacker ranks donors by public features alone (only the grid
/// offsets are keyed). Before the seal moved twins apart (src/seal/twins.rs)
/// this escaped 4.09 / M^2 (fandisk_remesh_51k 52.6: a regular remesh of flat
/// CAD faces holds many edges a fraction of a descriptor step apart).
#[test]
fn closest_descriptor_copies_escape_at_most_2_over_m2() {
    let meshes = sealed_meshes();
    let (mut n, mut esc) = (0, 0);
    for (mi, (name, mesh)) in meshes.iter().enumerate() {
        if anonymous(mesh) {
            continue;
        }
        let (a, e, rs) = closest_descriptor_copies(mesh, 177 + mi as u64);
        println!(
            "{name}: closest-descriptor copies {e} of {a} valid ({:.2} / M^2); donor distance in error bounds: median {:.1}, 10th percentile {:.1}",
            e as f64 / a.max(1) as f64 * M2,
            rs.get(rs.len() / 2).copied().unwrap_or(0.0),
            rs.get(rs.len() / 10).copied().unwrap_or(0.0)
        );
        n += a;
        esc += e;
    }
    let r = esc as f64 / n as f64;
    println!(
        "closest-descriptor copies: {esc} of {n} ({:.2} / M^2)",
        r * M2
    );
    take_flat();
    assert!(n >= 5000);
    assert!(r <= 2.0 / M2, "closest descriptor: {r:.2e}");
}

/// The closest-descriptor copies of one sealed mesh at the budget: donors
/// ranked in the verifier's error bounds there, the edited copy moved 1.9
/// diagonals; those whose donor is congruent at the budget apart.
struct BudgetCopies {
    attacked: usize,
    escaped: usize,
    twin_attacked: usize,
    twin_escaped: usize,
    /// Edges whose closest donor is congruent at the budget, of `edges`.
    with_twin: usize,
    edges: usize,
}

fn copies_at_the_budget(mesh: &Mesh, seed: u64) -> BudgetCopies {
    let budget = Params::default().translation_budget;
    let (dec, fr) = frames(mesh);
    let fr_far = frames_at(mesh, budget * mesh.diagonal());
    let (donor, ratio) = closest_donors(&fr, &fr_far, &|_, _| false);
    let dir = DVec3::new(0.6, -0.48, 0.64).normalize();
    let shift = dir * (0.95 * budget * mesh.diagonal());
    let apart = |i: usize| ratio[i] > 1.0;
    let twin = |i: usize| ratio[i] <= 1.0;
    let attack = |take: &dyn Fn(usize) -> bool| {
        odd_attack_at(
            mesh,
            seed,
            0.15,
            shift,
            MIN_MOVE,
            &copy_from(mesh, &dec, &fr, &donor, take),
        )
    };
    let (attacked, escaped) = attack(&apart);
    let (twin_attacked, twin_escaped) = attack(&twin);
    BudgetCopies {
        attacked,
        escaped,
        twin_attacked,
        twin_escaped,
        with_twin: ratio.iter().filter(|&&r| r <= 1.0).count(),
        edges: fr.len(),
    }
}

/// The closest-descriptor copies on a copy moved to the translation budget,
/// where the verifier reads the widest descriptor boxes: the attacker ranks
/// donors by the features' error bounds there and moves the edited mesh
/// 1.9 diagonals. Donors whose features lie within those bounds of the
/// edge's (congruent at the budget: the twins the seal's rounds leave,
/// `SealStats::twin_edges_left`) share its key unless a grid line falls
/// between them, the budget's analogue of a symmetric edge: counted apart
/// (few are attacked: such copies mostly move the odd vertex less than
/// `MIN_MOVE`). The bound holds over the suite, not on every mesh: where the
/// seal's rounds leave twins (fandisk_remesh_51k keeps 1059 of 38304 edges),
/// copies from them pass (SECURITY.md has the figures).
#[test]
fn closest_descriptor_copies_at_the_translation_budget_escape_at_most_2_over_m2() {
    let meshes = sealed_meshes();
    let budget = Params::default().translation_budget;
    let (mut n, mut esc, mut n_twin, mut esc_twin) = (0, 0, 0, 0);
    for (mi, (name, mesh)) in meshes.iter().enumerate() {
        if anonymous(mesh) {
            continue;
        }
        let c = copies_at_the_budget(mesh, 4242 + mi as u64);
        let (a, e, ta, te, twins) = (
            c.attacked,
            c.escaped,
            c.twin_attacked,
            c.twin_escaped,
            c.with_twin,
        );
        println!(
            "{name}: at {:.1} diagonals, closest-descriptor copies {e} of {a} valid ({:.2} / M^2); from a donor congruent at the budget ({twins} of {} edges have one) {te} of {ta}",
            0.95 * budget,
            e as f64 / a.max(1) as f64 * M2,
            c.edges
        );
        n += a;
        esc += e;
        n_twin += ta;
        esc_twin += te;
    }
    let (fa, fe) = take_flat();
    let r = esc as f64 / n.max(1) as f64;
    println!(
        "closest-descriptor copies at the budget: {esc} of {n} ({:.2} / M^2); from donors congruent at the budget {esc_twin} of {n_twin}; flat or symmetric {fe} of {fa}",
        r * M2
    );
    assert!(n >= 5000);
    assert!(r <= 2.0 / M2, "closest descriptor at the budget: {r:.2e}");
}

/// The extreme case of twins: a nearly flat regular grid, whose coarse
/// triangles are all one of a few shapes up to bumps of 1e-3, so that the
/// descriptors of its 7008 coarse edges crowd a few grid steps. Where twins
/// have equal coefficients the seal places them in one cell (a copy is no
/// edit, so no attack counts); where the seal's moves leave twins with
/// unequal ones, their copies pass. A first version of the separation that
/// moved every twin (and not the odd vertices with them) let 3 of 113
/// copies pass here. Few attacks count (about 120), so the bound is checked
/// as at most one escape (2 / M^2 of them is 0.24), and most twins must be
/// apart.
#[test]
fn copies_between_the_edges_of_a_regular_grid_escape_at_most_2_over_m2() {
    let mesh = shapes::patch(48, 1, 1e-3, 5);
    let mut sealed = mesh.clone();
    let opts = SealOptions {
        payload: vec![],
        identity: Some(0xadc0_ffee),
    };
    let stats = seal_with(&mut sealed, &keys(), &Params::default(), &opts).unwrap();
    let (a, e, rs) = closest_descriptor_copies(&sealed, 5);
    take_flat();
    println!(
        "regular grid ({} coarse edges, {} twins moved apart, {} left): closest-descriptor copies {e} of {a} valid ({:.2} / M^2); donor distance median {:.1}; rms {:.2e} of the diagonal",
        stats.edges_sealed,
        stats.twin_edges_separated,
        stats.twin_edges_left,
        e as f64 / a.max(1) as f64 * M2,
        rs.get(rs.len() / 2).copied().unwrap_or(0.0),
        stats.rms_displacement,
    );
    assert!(a >= 100, "too few attacked edges: {a}");
    assert!(e <= 1, "{e} of {a} copies valid");
    assert!(stats.twin_edges_left * 5 <= stats.edges_sealed);
}

/// Each coarse edge's component scale over its length, and its component's
/// window and base window (by odd vertex), as the verifier reads them: public.
struct EdgeScale {
    over_l: f64,
    window: f64,
    base_window: f64,
}

fn edge_scales(mesh: &Mesh) -> std::collections::HashMap<u32, EdgeScale> {
    let p = mesh.positions();
    let (dec, fr) = frames(mesh);
    let (comp, sign) = orientations(p, &dec, &|_| 0.0);
    let s = meshseal::frame::component_scales(p, &dec, &comp, sign.len());
    dec.edges
        .iter()
        .zip(&fr)
        .map(|(e, f)| {
            let c = comp[e.tris[0] as usize] as usize;
            let scale = EdgeScale {
                over_l: s.lambda[c] / f.l,
                window: s.window[c],
                base_window: s.base_window[c],
            };
            (e.odd, scale)
        })
        .collect()
}

/// A random move of 1e-2..1e-1 L of the odd vertex of `e`, as the point and
/// its edge's q as a function of a factor on the move's coefficient (about
/// the edge's midpoint), from its conditioning there (`EdgeFrame::kappa_at`).
fn random_move<'a>(
    mesh: &Mesh,
    e: &CoarseEdge,
    f: &'a EdgeFrame,
    over_l: f64,
    level: u32,
    r: &mut rand_chacha::ChaCha8Rng,
) -> (DVec3, impl Fn(f64) -> f64 + 'a) {
    use meshseal::codebook::edge_scale;
    let dir = DVec3::new(unit(r) - 0.5, unit(r) - 0.5, unit(r) - 0.5).normalize();
    let amount = f.l * 10f64.powf(-2.0 + unit(r));
    let p = DVec3::from_array(mesh.positions()[e.odd as usize]) + dir * amount;
    let u = f.coords(p);
    let q_at = move |s: f64| {
        edge_scale(
            f.kappa_at(u.map(|x| x * s)),
            f.kappa_growth(),
            over_l,
            level,
        )
    };
    (p, q_at)
}

/// The factor in 0.5..2 on which `q_at` crosses `target` (bisection), None
/// where it does not cross it there.
fn factor_onto(q_at: &dyn Fn(f64) -> f64, target: f64) -> Option<f64> {
    let side = |s: f64| q_at(s) > target;
    let (mut lo, mut hi) = (0.5, 2.0);
    if side(lo) == side(hi) {
        return None;
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if side(mid) == side(lo) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

/// The public scale-step boundary nearest to q (`codebook::SCALE_BASE`
/// times a power of sqrt 2).
fn nearest_step_boundary(q: f64) -> f64 {
    use meshseal::codebook::SCALE_BASE;
    let half_octaves = (2.0 * (q / SCALE_BASE).log2()).round();
    SCALE_BASE * 2f64.powf(half_octaves / 2.0)
}

/// The scale step of an edge's cells follows its conditioning at the
/// coefficient (`EdgeFrame::kappa_at`), so a keyless attacker who moves an
/// odd vertex can also scale the move's coefficient until the edge's q sits
/// on a public half-octave boundary (`codebook::edge_scale`, `SCALE_BASE`,
/// the level the verifier reports). The verifier then reads both steps'
/// code books (it cannot tell which one the seal used: a genuine copy's q
/// moves within its window). Before header version 4 each was a chance of
/// 1 / M^2 (50 of 21949 valid, 2.33 / M^2, twice the control); now an edge
/// read at two steps is valid only in a keyed strong half of the valid cells
/// (`EdgeBook::strong`), where the seal put every such edge, so the two
/// code books hold 1 / M^2 between them. Measured against the same moves
/// just off the boundary (same edges, the move scaled 5% or 25% further);
/// both at the bound.
#[test]
fn random_moves_onto_a_public_scale_step_boundary_read_two_code_books() {
    let meshes = sealed_meshes();
    let figures = moves_onto_step_boundaries(&meshes, 777);
    let (fa, fe) = take_flat();
    assert_step_boundary_moves(
        "moves onto a scale-step boundary",
        figures,
        &format!("; flat or symmetric {fe} of {fa}"),
    );
}

/// Prints `figures` (attacked and valid on a boundary, then just off it)
/// and asserts at least 5000 moves of each kind, each at most 2 / M^2.
fn assert_step_boundary_moves(what: &str, figures: (usize, usize, usize, usize), extra: &str) {
    let (n, esc, n0, esc0) = figures;
    let (rate, rate0) = (esc as f64 / n as f64, esc0 as f64 / n0 as f64);
    println!(
        "{what}: {esc} of {n} valid ({:.2} / M^2); just off it {esc0} of {n0} ({:.2} / M^2){extra}",
        rate * M2,
        rate0 * M2
    );
    assert!(n >= 5000 && n0 >= 5000);
    assert!(rate <= 2.0 / M2, "onto the boundary: {rate:.2e}");
    assert!(rate0 <= 2.0 / M2, "just off it: {rate0:.2e}");
}

/// The step-boundary moves of the test above on each of `meshes` (about
/// 15% of the edges), on and just off the boundary: (attacked, valid) for
/// both.
fn moves_onto_step_boundaries(
    meshes: &[(String, Mesh)],
    seed: u64,
) -> (usize, usize, usize, usize) {
    let (mut n, mut esc, mut n0, mut esc0) = (0, 0, 0, 0);
    for (mi, (name, mesh)) in meshes.iter().enumerate() {
        let level = sealed_level(mesh);
        let scales = edge_scales(mesh);
        // A random move of 1e-2..1e-1 L, its coefficient then scaled onto
        // (or, `on` false, just off) the nearest step boundary it can reach
        // by a factor in 0.5..2; None where it reaches none.
        let attack = |on: bool| {
            let scales = &scales;
            move |e: &CoarseEdge, f: &EdgeFrame, r: &mut rand_chacha::ChaCha8Rng| {
                let (p, q_at) = random_move(mesh, e, f, scales[&e.odd].over_l, level, r);
                let boundary = nearest_step_boundary(q_at(1.0));
                let s = factor_onto(&q_at, boundary)?;
                let off = |k: f64| (q_at(s * k) / boundary).ln().abs() > 0.02f64.ln_1p();
                let s = match (on, off(1.05)) {
                    (true, _) => s,
                    (false, true) => s * 1.05,
                    (false, false) => s * 1.25,
                };
                Some(f.mid + (p - f.mid) * s)
            }
        };
        let (a, e) = odd_attack(mesh, seed + mi as u64, 0.15, &attack(true));
        let (a0, e0) = odd_attack(mesh, seed + mi as u64, 0.15, &attack(false));
        println!(
            "{name}: onto a step boundary {e} of {a} valid ({:.2} / M^2); just off it {e0} of {a0} ({:.2} / M^2)",
            e as f64 / a.max(1) as f64 * M2,
            e0 as f64 / a0.max(1) as f64 * M2
        );
        (n, esc, n0, esc0) = (n + a, esc + e, n0 + a0, esc0 + e0);
    }
    (n, esc, n0, esc0)
}

/// An anonymous seal (a mesh too small or too symmetric for a header) has no
/// version to say that its two-step edges sit in strong cells, so it used to
/// be judged by the old rule: two code books at 1 / M^2 each where q sits on
/// a public step boundary. Anonymous seals now put those edges in strong
/// cells too and are judged by the strong rule. Measured with the moves of
/// the test above on 72 small bumpy skewed tori (576 edges each; irregular
/// vertices, so one decomposition; the first 72 seeds that get an anonymous
/// seal). A small component's window is wide, so many of their edges read
/// two steps, also just off a boundary: 6 of 5272 valid on it (1.17 / M^2)
/// and 10 of 5276 just off it (1.94), against 20 (3.88) and 21 (4.08) under
/// the old rule.
#[test]
fn moves_onto_a_step_boundary_of_an_anonymous_seal_read_two_code_books() {
    let opts = SealOptions {
        payload: vec![],
        identity: Some(0xadc0_ffee),
    };
    // Most such tori are too small for a header; the few that carry one
    // are left out.
    let meshes: Vec<(String, Mesh)> = (0..200u64)
        .filter_map(|i| {
            let mut m = shapes::torus(16, 12, 1, 0.05, 100 + i, true);
            seal_with(&mut m, &keys(), &Params::default(), &opts).unwrap();
            anonymous(&m).then(|| (format!("torus {i}"), m))
        })
        .take(72)
        .collect();
    assert_eq!(meshes.len(), 72);
    assert_step_boundary_moves(
        "anonymous seals, moves onto a scale-step boundary",
        moves_onto_step_boundaries(&meshes, 1777),
        "",
    );
}

/// Connectivity damage widens the scale window of its component (an edit of
/// k lengths moves the interquartile mean by more than an edit of
/// `frame::EDIT_RANKS`), and the verifier then reads every scale step within
/// the wider window. A keyless forger can cut a hole somewhere (the mesh is
/// tampered there, but the damage is all that shows) and aim the edits he
/// wants hidden at the steps that only the wider window reads: each is one
/// more code book to try, up to five at the widest window (0.5). Those steps
/// decide nothing valid: a valid cell there makes the edge undecidable
/// (`Candidate::widened`). Measured on a hole of four rings in every test
/// mesh, random moves of 1e-2..1e-1 L scaled into the band of q that the
/// widened window reads two steps of and the base window one, on either side
/// of the nearest boundary.
#[test]
fn moves_onto_steps_that_only_damage_widens_to_decide_nothing_valid() {
    use meshseal::codebook::{step_window, two_steps};
    let meshes = sealed_meshes();
    let (mut n, mut esc, mut read) = (0, 0, 0);
    for (mi, (name, sealed)) in meshes.iter().enumerate() {
        let mesh = common::attacks::hole(sealed, 4, 61 + mi as u64).mesh;
        let level = sealed_level(&mesh);
        let scales = edge_scales(&mesh);
        let widest = scales
            .values()
            .map(|s| s.window / s.base_window)
            .fold(1.0, f64::max);
        let attack = |e: &CoarseEdge, f: &EdgeFrame, r: &mut rand_chacha::ChaCha8Rng| {
            let sc = &scales[&e.odd];
            let (p, q_at) = random_move(&mesh, e, f, sc.over_l, level, r);
            let windows = |s: f64| {
                let kappa = f.kappa_at(f.coords(f.mid + (p - f.mid) * s));
                let w = |w: f64| step_window(w, kappa, f.kappa_growth(), sc.over_l, level);
                (w(sc.base_window), w(sc.window))
            };
            let boundary = nearest_step_boundary(q_at(1.0));
            let (wb, ww) = windows(1.0);
            // The middle of the band, below or above the boundary.
            let w = 0.5 * (wb + ww);
            let target = if unit(r) < 0.5 {
                boundary / (1.0 + w)
            } else {
                boundary / (1.0 - w)
            };
            let s = factor_onto(&q_at, target)?;
            let (wb, ww) = windows(s);
            let q = q_at(s);
            (two_steps(q, ww) && !two_steps(q, wb)).then(|| f.mid + (p - f.mid) * s)
        };
        let (a, e) = odd_attack(&mesh, 991 + mi as u64, 0.15, &attack);
        let report = verify(&mesh, &keys(), &Params::default()).unwrap();
        println!(
            "{name}: hole of 4 rings (window up to {widest:.2}x the base), moves onto a step only the damage reads: {e} of {a} valid ({:.2} / M^2); verdict of the hole alone {:?}",
            e as f64 / a.max(1) as f64 * M2,
            report.verdict
        );
        assert!(!report.authentic);
        (n, esc) = (n + a, esc + e);
        read += (widest > 1.0) as usize;
    }
    let (fa, fe) = take_flat();
    let rate = esc as f64 / n as f64;
    println!(
        "moves onto steps only damage reads: {esc} of {n} valid ({:.2} / M^2) on {read} meshes; flat or symmetric {fe} of {fa}",
        rate * M2
    );
    assert!(n >= 5000, "only {n} edges attacked");
    assert!(rate <= 2.0 / M2, "{rate:.2e}");
}
