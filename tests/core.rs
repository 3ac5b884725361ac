//! The core method end to end: decomposition, seal, verify, invariances,
//! tamper detection and its statistics (issue 2).

#![allow(clippy::needless_range_loop)]
mod common;
use common::*;
use meshseal::{
    decompose, seal, seal_with, shapes, verify, CoarseEdge, Error, KeySet, Mesh, Params, Precision,
    Primitives, SealOptions,
};

fn key() -> KeySet {
    KeySet::from_secret(*b"meshseal test key, 32 bytes long")
}

fn synthetic() -> Vec<(&'static str, Mesh)> {
    vec![
        ("tetrasphere", shapes::tetrasphere(4, 0.04, 11)),
        ("octasphere", shapes::octasphere(4, 0.05, 12)),
        ("icosphere", shapes::icosphere(3, 0.05, 13)),
        ("patch", shapes::patch(6, 3, 0.08, 14)),
        ("torus", shapes::torus(10, 6, 2, 0.05, 15, true)),
        ("regular torus", shapes::torus(8, 6, 2, 0.05, 16, false)),
        (
            "two components",
            shapes::union(
                &shapes::icosphere(2, 0.05, 17),
                &shapes::patch(4, 2, 0.05, 18),
                [3.0, 0.0, 0.0],
            ),
        ),
    ]
}

fn all_meshes() -> Vec<(String, Mesh)> {
    synthetic()
        .into_iter()
        .map(|(n, m)| (n.to_string(), m))
        .chain(shared_meshes())
        .collect()
}

#[test]
fn seal_then_verify_is_authentic_with_both_presets() {
    for (name, mesh) in all_meshes() {
        for (pname, params) in [
            ("calibrated", Params::calibrated()),
            ("paper", Params::paper()),
        ] {
            let mut m = mesh.clone();
            let stats =
                seal(&mut m, &key(), &params).unwrap_or_else(|e| panic!("{name} {pname}: {e}"));
            assert_eq!(stats.edges_sealed, decompose(&mesh).unwrap().edges.len());
            let r = verify(&m, &key(), &params).unwrap();
            assert!(
                r.authentic,
                "{name} {pname}: {} invalid vertices",
                r.invalid_vertex_count()
            );
            assert_eq!(r.coarse_edge_count(), stats.edges_sealed);
            assert!(r.regions.is_empty());
        }
    }
}

/// The anonymous seal of a regular icosahedron subdivided once: its 30 coarse
/// edges are congruent, so at any level they all read one cell, and for
/// about one key in a hundred a wrong level's weak cell carried their value
/// by chance. The verifier's level search counted those as hits and took
/// that level, where the judge (asking for strong cells) found every edge
/// invalid: a fresh seal read tampered (keys 22 and 97 of these, found by
/// the fuzzer's `shapes_seal_verify`). The search now counts what the judge
/// accepts.
#[test]
fn every_key_seals_a_regular_icosahedron_authentic() {
    let params = Params::calibrated();
    for k in 0..200u32 {
        let mut secret = [0u8; 32];
        for (i, b) in secret.iter_mut().enumerate() {
            *b = (k as u8).wrapping_mul(31).wrapping_add(i as u8 * 7) ^ (k >> 8) as u8;
        }
        let keys = KeySet::from_secret(secret);
        let mut mesh = shapes::icosphere(1, 0.0, 1);
        let stats = seal(&mut mesh, &keys, &params).unwrap();
        assert!(
            stats.anonymous,
            "key {k}: the regular icosahedron seals anonymously"
        );
        let r = verify(&mesh, &keys, &params).unwrap();
        assert!(
            r.authentic,
            "key {k}: {:?}, {} of {} edges invalid, verified at level {} (sealed at {})",
            r.verdict,
            r.invalid_edge_count(),
            r.coarse_edge_count(),
            r.step_level,
            stats.step_level
        );
    }
}

#[test]
fn only_odd_vertices_move() {
    let mesh = shapes::icosphere(3, 0.05, 3);
    let dec = decompose(&mesh).unwrap();
    let mut p = Params::calibrated();
    p.target_precision = Precision::F64;
    let mut m = mesh.clone();
    seal(&mut m, &key(), &p).unwrap();
    let mut moved = 0;
    for v in 0..mesh.vertex_count() {
        let same = mesh.positions()[v] == m.positions()[v];
        if dec.is_even[v] {
            assert!(same, "even vertex {v} moved");
        } else if !same {
            moved += 1;
        }
    }
    assert!(
        moved > dec.edges.len() * 9 / 10,
        "only {moved} of {} odd vertices moved",
        dec.edges.len()
    );
}

#[test]
fn wrong_key_or_unsealed_mesh_is_not_authentic() {
    let mesh = shapes::icosphere(3, 0.05, 4);
    let p = Params::calibrated();
    let mut m = mesh.clone();
    seal(&mut m, &key(), &p).unwrap();
    let other = KeySet::from_secret([9; 32]);
    // Nothing decodes under another key: never authentic, and almost no edge
    // decided valid (invalid, or undecidable where the boxes are not read).
    let r = verify(&m, &other, &p).unwrap();
    let valid = r.edge_valid.iter().filter(|&&v| v).count();
    assert!(
        !r.authentic && valid * 10 < r.coarse_edge_count(),
        "{valid} valid"
    );
    let r = verify(&mesh, &key(), &p).unwrap();
    let valid = r.edge_valid.iter().filter(|&&v| v).count();
    assert!(
        !r.authentic && valid * 10 < r.coarse_edge_count(),
        "{valid} valid"
    );
}

/// The decomposition of a shuffled mesh, mapped back through the permutation.
fn canonical(dec: &meshseal::Decomposition, perm_inv: &[u32]) -> (Vec<bool>, Vec<(u32, u32, u32)>) {
    let n = dec.is_even.len();
    let mut even = vec![false; n];
    for v in 0..n {
        even[perm_inv[v] as usize] = dec.is_even[v];
    }
    let mut edges: Vec<(u32, u32, u32)> = dec
        .edges
        .iter()
        .map(|e| {
            let (a, b, o) = (
                perm_inv[e.a as usize],
                perm_inv[e.b as usize],
                perm_inv[e.odd as usize],
            );
            (o, a.min(b), a.max(b))
        })
        .collect();
    edges.sort_unstable();
    (even, edges)
}

#[test]
fn decomposition_and_validity_are_order_invariant() {
    let p = Params::calibrated();
    for (name, mesh) in all_meshes() {
        let mut sealed = mesh.clone();
        seal(&mut sealed, &key(), &p).unwrap();
        let base = decompose(&sealed).unwrap();
        let id: Vec<u32> = (0..mesh.vertex_count() as u32).collect();
        let want = canonical(&base, &id);
        for seed in 0..3 {
            let (shuffled, perm) = shuffle(&sealed, seed);
            let mut inv = vec![0u32; perm.len()];
            for (v, &p) in perm.iter().enumerate() {
                inv[p as usize] = v as u32;
            }
            let r = verify(&shuffled, &key(), &p).unwrap();
            assert!(
                r.authentic,
                "{name} shuffle {seed}: {} invalid",
                r.invalid_vertex_count()
            );
            if base.tie_broken_components == 0 {
                assert_eq!(
                    canonical(&decompose(&shuffled).unwrap(), &inv),
                    want,
                    "{name} shuffle {seed}"
                );
            }
        }
    }
}

#[test]
fn similarity_transforms_in_f64_keep_it_authentic() {
    let mut p = Params::calibrated();
    p.target_precision = Precision::F64;
    for (name, mesh) in all_meshes() {
        let mut sealed = mesh.clone();
        seal(&mut sealed, &key(), &p).unwrap();
        for seed in 0..4 {
            let t = random_similarity(&sealed, 100 + seed, 0.01, 100.0, 10.0, Precision::F64);
            let r = verify(&t, &key(), &p).unwrap();
            assert!(
                r.authentic,
                "{name} transform {seed}: {} invalid",
                r.invalid_vertex_count()
            );
        }
    }
}

/// Move one vertex by `amount` along a random direction.
fn moved(mesh: &Mesh, v: u32, amount: f64, seed: u64) -> Mesh {
    let mut r = rng(seed);
    let d = [unit(&mut r) - 0.5, unit(&mut r) - 0.5, unit(&mut r) - 0.5];
    let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let mut pos = mesh.positions().to_vec();
    for k in 0..3 {
        pos[v as usize][k] += amount * d[k] / n;
    }
    let mut m = mesh.clone();
    m.set_positions(pos, Precision::F64).unwrap();
    m
}

fn len(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Single odd-vertex changes: flagged with its two ends, or escaped. Returns the
/// escape count over `trials`. The changes are drawn in order, then verified
/// on two threads (each trial is independent: the count does not depend on it).
fn odd_vertex_trials(mesh: &Mesh, p: &Params, trials: usize, rel: (f64, f64), seed: u64) -> usize {
    let mut sealed = mesh.clone();
    seal(&mut sealed, &key(), p).unwrap();
    let dec = decompose(&sealed).unwrap();
    let mut r = rng(seed);
    let changes: Vec<(CoarseEdge, f64, u64)> = (0..trials)
        .map(|t| {
            let e = dec.edges[below(&mut r, dec.edges.len())];
            let amount = len(
                sealed.positions()[e.a as usize],
                sealed.positions()[e.b as usize],
            ) * (rel.0 + (rel.1 - rel.0) * unit(&mut r));
            (e, amount, seed * 1_000_003 + t as u64)
        })
        .collect();
    let escapes = |part: &[(CoarseEdge, f64, u64)]| {
        let mut escaped = 0;
        for &(e, amount, s) in part {
            let m = moved(&sealed, e.odd, amount, s);
            let rep = verify(&m, &key(), p).unwrap();
            if rep.vertex_valid[e.odd as usize] {
                escaped += 1;
                assert!(
                    rep.authentic,
                    "an escaped change must leave everything valid"
                );
            } else {
                assert!(!rep.vertex_valid[e.a as usize] && !rep.vertex_valid[e.b as usize]);
                assert_eq!(
                    rep.invalid_edge_count(),
                    1,
                    "one odd vertex invalidates one edge"
                );
                assert_eq!(rep.invalid_vertex_count(), 3);
            }
        }
        escaped
    };
    let (first, second) = changes.split_at(trials / 2);
    std::thread::scope(|s| {
        let other = s.spawn(|| escapes(second));
        escapes(first) + other.join().unwrap()
    })
}

#[test]
fn one_odd_vertex_moved_by_1e3_of_its_edge_is_flagged_with_its_ends() {
    let mesh = shapes::icosphere(3, 0.05, 21);
    let mut p = Params::calibrated();
    p.primitives = Primitives::Two;
    let trials = 200;
    let escaped = odd_vertex_trials(&mesh, &p, trials, (1e-3, 1e-3), 5);
    // Escape ~ 1/M = 3.1%: 200 trials, mean 6.25; P(X > 20) is ~1e-6 for a binomial.
    assert!(
        escaped <= 20,
        "{escaped} of {trials} escaped (expected about {})",
        trials / 32
    );
}

/// Odd-vertex changes counted as [`odd_vertex_trials`] counts them, but
/// `per_round` at a time on distinct random edges, verified once per round:
/// no other edge reads an odd vertex (its coefficient is its own edge's
/// alone; frames, descriptors and scales come from the coarse mesh), so a
/// round counts what its single changes would, at a verify per round
/// instead of one per change (a 642-vertex keyed verify is most of its
/// level search: 5000 single verifies took about 100 s of CI). Each round:
/// every changed edge is valid (escaped) or invalid with both its ends
/// flagged, and every other edge stays valid. Returns (changes, escapes).
fn odd_vertex_rounds(
    mesh: &Mesh,
    p: &Params,
    trials: usize,
    per_round: usize,
    rel: (f64, f64),
    seed: u64,
) -> (usize, usize) {
    let mut sealed = mesh.clone();
    seal(&mut sealed, &key(), p).unwrap();
    let dec = decompose(&sealed).unwrap();
    let n = dec.edges.len();
    assert!(
        per_round * 4 <= n,
        "{per_round} changes a round on {n} edges"
    );
    let index_of_odd: std::collections::HashMap<u32, usize> = dec
        .edges
        .iter()
        .enumerate()
        .map(|(i, e)| (e.odd, i))
        .collect();
    let rounds: Vec<Vec<(usize, f64, [f64; 3])>> = {
        let mut r = rng(seed);
        (0..trials.div_ceil(per_round))
            .map(|_| {
                let mut picked = permutation(&mut r, n);
                picked.truncate(per_round);
                picked
                    .into_iter()
                    .map(|i| {
                        let e = &dec.edges[i as usize];
                        let l = len(
                            sealed.positions()[e.a as usize],
                            sealed.positions()[e.b as usize],
                        );
                        let amount = l * (rel.0 + (rel.1 - rel.0) * unit(&mut r));
                        let d = [unit(&mut r) - 0.5, unit(&mut r) - 0.5, unit(&mut r) - 0.5];
                        (i as usize, amount, d)
                    })
                    .collect()
            })
            .collect()
    };
    let escapes = |part: &[Vec<(usize, f64, [f64; 3])>]| {
        let mut escaped = 0;
        for round in part {
            let mut pos = sealed.positions().to_vec();
            let mut changed = vec![false; n];
            for &(i, amount, d) in round {
                let norm = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                let v = dec.edges[i].odd as usize;
                for k in 0..3 {
                    pos[v][k] += amount * d[k] / norm;
                }
                changed[i] = true;
            }
            let mut m = sealed.clone();
            m.set_positions(pos, Precision::F64).unwrap();
            let rep = verify(&m, &key(), p).unwrap();
            assert_eq!(rep.edges.len(), n);
            for (i, e) in rep.edges.iter().enumerate() {
                let valid = rep.edge_state[i] == meshseal::EdgeState::Valid;
                if !changed[index_of_odd[&e.odd]] {
                    assert!(valid, "an unchanged edge was flagged");
                } else if valid {
                    escaped += 1;
                } else {
                    assert!(!rep.vertex_valid[e.a as usize] && !rep.vertex_valid[e.b as usize]);
                }
            }
        }
        escaped
    };
    let (first, second) = rounds.split_at(rounds.len() / 2);
    let escaped = std::thread::scope(|s| {
        let other = s.spawn(|| escapes(second));
        escapes(first) + other.join().unwrap()
    });
    (rounds.len() * per_round, escaped)
}

#[test]
fn miss_rate_of_single_odd_vertex_changes_is_about_1_over_m() {
    // The paper's scheme (two primitives): escape probability ~ 1/M. The keyed
    // code book: ~ 1/M^2.
    let mesh = shapes::icosphere(3, 0.05, 22);
    let trials = 1500;
    let mut p = Params::paper();
    p.primitives = Primitives::Two;
    let m = p.symbols as f64;
    let esc2 = odd_vertex_trials(&mesh, &p, trials, (1e-2, 1e-1), 7) as f64;
    // Binomial(1500, 1/32): mean 46.9, sd 6.7; accept mean +- 5 sd and a 25% model slack.
    let mean = trials as f64 / m;
    let sd = (trials as f64 * (1.0 / m) * (1.0 - 1.0 / m)).sqrt();
    assert!(
        esc2 > mean * 0.75 - 5.0 * sd && esc2 < mean * 1.25 + 5.0 * sd,
        "two primitives: {esc2} escapes of {trials}, expected about {mean:.1}"
    );
    eprintln!("two primitives: {esc2} of {trials} single odd-vertex changes escaped ({:.2}%, 1/M = {:.2}%)", 100.0 * esc2 / trials as f64, 100.0 / m);
    let p = Params::calibrated();
    // At least 5000 changes, escape <= 0.5% (1/M^2 = 0.1%): on a mesh this
    // small (642 vertices) the verifier reads several candidates per edge
    // (scale windows of a few percent, two frames on equal-area triangles:
    // SECURITY.md), each one more chance for a random move; measured 0.36%.
    // The 2/M^2 bound of the forgery issue is asserted on dense meshes in
    // tests/adversary.rs.
    let (trials3, esc3) = odd_vertex_rounds(&mesh, &p, 5000, 40, (1e-2, 1e-1), 7);
    let esc3 = esc3 as f64;
    eprintln!(
        "keyed code book: {esc3} of {trials3} escaped ({:.3}%, 1/M^2 = {:.3}%)",
        100.0 * esc3 / trials3 as f64,
        100.0 / m / m
    );
    assert!(
        esc3 <= 0.005 * trials3 as f64,
        "keyed code book: {esc3} escapes of {trials3}"
    );
}

#[test]
fn one_even_vertex_moved_flags_its_neighbourhood() {
    let mesh = shapes::icosphere(3, 0.05, 23);
    let p = Params::calibrated();
    let mut sealed = mesh.clone();
    seal(&mut sealed, &key(), &p).unwrap();
    let dec = decompose(&sealed).unwrap();
    let evens: Vec<u32> = (0..mesh.vertex_count() as u32)
        .filter(|&v| dec.is_even[v as usize])
        .collect();
    let mut r = rng(3);
    let mut flagged_self = 0;
    for t in 0..50 {
        let v = evens[below(&mut r, evens.len())];
        let e = dec.edges.iter().find(|e| e.a == v || e.b == v).unwrap();
        let amount = 1e-2
            * len(
                sealed.positions()[e.a as usize],
                sealed.positions()[e.b as usize],
            );
        let rep = verify(&moved(&sealed, v, amount, t), &key(), &p).unwrap();
        assert!(!rep.authentic);
        flagged_self += !rep.vertex_valid[v as usize] as usize;
        // Every incident coarse edge sees the change: most of its odd vertices are flagged.
        let incident: Vec<_> = dec.edges.iter().filter(|e| e.a == v || e.b == v).collect();
        let hit = incident
            .iter()
            .filter(|e| !rep.vertex_valid[e.odd as usize])
            .count();
        assert!(
            hit * 2 >= incident.len(),
            "trial {t}: {hit} of {} incident edges flagged",
            incident.len()
        );
    }
    assert!(
        flagged_self >= 49,
        "the moved even vertex itself was flagged in {flagged_self} of 50 trials"
    );
}

#[test]
fn wavelet_synthesis_inverts_analysis() {
    let mesh = shapes::icosphere(3, 0.05, 24);
    let dec = decompose(&mesh).unwrap();
    let c = meshseal::wavelet::analyze(mesh.positions(), &dec);
    let back = meshseal::wavelet::synthesize(mesh.positions(), &dec, &c);
    for (p, q) in mesh.positions().iter().zip(&back) {
        for k in 0..3 {
            assert!((p[k] - q[k]).abs() <= 4.0 * f64::EPSILON * p[k].abs().max(1.0));
        }
    }
}

#[test]
fn non_semi_regular_meshes_give_the_specific_error() {
    // A coarse icosahedron-like sphere (not subdivided): irregular vertices adjacent.
    let coarse = shapes::icosphere(1, 0.0, 1);
    let (pos, tris) = (coarse.positions().to_vec(), coarse.triangles().to_vec());
    let base = Mesh::new(pos[..12].to_vec(), icosahedron_faces(), Precision::F64).unwrap();
    assert!(
        matches!(decompose(&base), Err(Error::NotSemiRegular(_))),
        "{:?}",
        decompose(&base).err()
    );
    // A semi-regular mesh after one edge flip.
    let mesh = Mesh::new(pos, tris, Precision::F64).unwrap();
    let flipped = flip_one_edge(&mesh);
    match decompose(&flipped) {
        Err(Error::NotSemiRegular(msg)) => assert!(!msg.is_empty()),
        other => panic!("expected NotSemiRegular, got {other:?}"),
    }
    // Face count not a multiple of 4.
    let mut t = mesh.triangles().to_vec();
    t.truncate(t.len() - 1);
    let cut = Mesh::new(mesh.positions().to_vec(), t, Precision::F64);
    if let Ok(cut) = cut {
        assert!(matches!(decompose(&cut), Err(Error::NotSemiRegular(_))));
    }
}

fn icosahedron_faces() -> Vec<[u32; 3]> {
    shapes::icosahedron_faces().to_vec()
}

/// Flip the first interior edge whose flip keeps the mesh valid.
pub fn flip_one_edge(mesh: &Mesh) -> Mesh {
    let tris = mesh.triangles();
    for (f, t) in tris.iter().enumerate() {
        let (u, v, w) = (t[0], t[1], t[2]);
        if let Some((g, h)) = tris
            .iter()
            .enumerate()
            .find(|(g, h)| *g != f && h.contains(&u) && h.contains(&v))
        {
            let x = *h.iter().find(|&&x| x != u && x != v).unwrap();
            let mut out = tris.to_vec();
            out[f] = [w, u, x];
            out[g] = [x, v, w];
            return Mesh::new(mesh.positions().to_vec(), out, mesh.precision()).unwrap();
        }
    }
    unreachable!()
}

#[test]
fn zero_length_coarse_edge_is_refused() {
    let mesh = shapes::icosphere(2, 0.0, 1);
    let dec = decompose(&mesh).unwrap();
    let e = dec.edges[0];
    let mut pos = mesh.positions().to_vec();
    pos[e.b as usize] = pos[e.a as usize];
    let m = Mesh::new(pos, mesh.triangles().to_vec(), Precision::F64).unwrap();
    assert!(matches!(
        decompose(&m),
        Err(Error::ZeroLengthCoarseEdge { .. })
    ));
}

#[test]
fn tie_rule_is_order_invariant_and_stable_under_sealing() {
    let mesh = shapes::torus(8, 6, 2, 0.05, 31, false);
    let dec = decompose(&mesh).unwrap();
    assert_eq!(dec.tie_broken_components, 1);
    assert!(dec.alternative_counts()[0] >= 2);
    let id: Vec<u32> = (0..mesh.vertex_count() as u32).collect();
    let want = canonical(&dec, &id);
    for seed in 0..4 {
        let (s, perm) = shuffle(&mesh, seed);
        let mut inv = vec![0u32; perm.len()];
        for (v, &p) in perm.iter().enumerate() {
            inv[p as usize] = v as u32;
        }
        assert_eq!(
            canonical(&decompose(&s).unwrap(), &inv),
            want,
            "keyless tie rule, shuffle {seed}"
        );
    }
    // After sealing, verification finds the sealed decomposition whatever the order.
    let p = Params::calibrated();
    let mut sealed = mesh.clone();
    seal(&mut sealed, &key(), &p).unwrap();
    for seed in 0..4 {
        let t = random_similarity(
            &shuffle(&sealed, seed).0,
            seed,
            0.1,
            10.0,
            2.0,
            Precision::F32,
        );
        assert!(
            verify(&t, &key(), &p).unwrap().authentic,
            "torus copy {seed}"
        );
    }
}

#[test]
fn f32_input_and_output() {
    let mesh = shapes::icosphere(3, 0.05, 40);
    let f32s = mesh.positions_f32();
    let m32 = Mesh::from_f32(&f32s, mesh.triangles()).unwrap();
    assert_eq!(m32.precision(), Precision::F32);
    let p = Params::calibrated();
    let mut sealed = m32.clone();
    let stats = seal(&mut sealed, &key(), &p).unwrap();
    assert_eq!(stats.precision, Precision::F32);
    assert!(sealed
        .positions()
        .iter()
        .flatten()
        .all(|&c| c as f32 as f64 == c));
    let back = Mesh::from_f32(&sealed.positions_f32(), sealed.triangles()).unwrap();
    assert!(verify(&back, &key(), &p).unwrap().authentic);
}

#[test]
fn parameters_are_checked_by_seal_and_verify() {
    let mut mesh = shapes::icosphere(2, 0.05, 1);
    let mut p = Params::calibrated();
    p.symbols = 1;
    let before = mesh.clone();
    assert!(matches!(
        seal(&mut mesh, &key(), &p),
        Err(Error::InvalidParameter {
            name: "symbols",
            ..
        })
    ));
    assert_eq!(mesh, before, "a failed seal leaves the mesh as it was");
    assert!(matches!(
        verify(&mesh, &key(), &p),
        Err(Error::InvalidParameter { .. })
    ));
}

#[test]
fn parallel_path_gives_identical_results() {
    // Issue 14: identical results for 1, 2 and 4 threads (bit for bit).
    let mesh = shapes::icosphere(6, 0.05, 50); // 30720 edges: enough for 4 threads
    let seq = Params::calibrated();
    let opts = SealOptions {
        payload: vec![],
        identity: Some(7),
    };
    let bits = |m: &Mesh| -> Vec<u64> {
        m.positions()
            .iter()
            .flatten()
            .map(|x| x.to_bits())
            .collect()
    };
    let mut a = mesh.clone();
    let sa = seal_with(&mut a, &key(), &seq, &opts).unwrap();
    for t in [2, 4] {
        let mut par = seq.clone();
        par.threads = t;
        let mut b = mesh.clone();
        let sb = seal_with(&mut b, &key(), &par, &opts).unwrap();
        assert!(
            bits(&a) == bits(&b),
            "sealed positions differ between 1 and {t} threads"
        );
        assert_eq!(a, b);
        assert_eq!(sa, sb, "threads = {t}");
    }
    let attacked = noise(
        &a,
        &patch(&a, 0.05, 1),
        1e-4 * a.diagonal(),
        2,
        Precision::F32,
    );
    for m in [&a, &attacked] {
        let one = verify(m, &key(), &seq).unwrap();
        for t in [2, 4] {
            let mut p = seq.clone();
            p.threads = t;
            assert_eq!(one, verify(m, &key(), &p).unwrap(), "threads = {t}");
        }
    }
    // The decomposition itself (topology and labelling run on the threads
    // too): intact, with flipped edges (damage regions, partial labelling),
    // and with a second, ambiguous component (a regular torus).
    use meshseal::subdivision::{
        decompose_partial, decompose_partial_threads, decompose_parts, decompose_parts_threads,
    };
    use meshseal::topology::Topology;
    let flipped = common::attacks::flip(&common::attacks::flip(&mesh, 3).mesh, 4).mesh;
    let two = shapes::union(
        &mesh,
        &shapes::torus(24, 6, 3, 0.05, 16, false),
        [3.0, 0.0, 0.0],
    );
    for (m, damaged, ambiguous) in [
        (&mesh, false, false),
        (&flipped, true, false),
        (&two, false, true),
    ] {
        let (n, pos, tris) = (m.vertex_count(), m.positions(), m.triangles());
        let topo = Topology::build(n, tris).unwrap();
        let strict = decompose_parts(pos, tris, &topo);
        let partial = decompose_partial(pos, tris, &topo);
        assert_eq!(!partial.damage.is_empty(), damaged);
        assert_eq!(!partial.alternative_counts().is_empty(), ambiguous);
        for t in [2, 4] {
            let par = Topology::build_threads(n, tris, t).unwrap();
            assert_eq!(
                (&par.vf_start, &par.vf, &par.adj),
                (&topo.vf_start, &topo.vf, &topo.adj),
                "topology, threads = {t}"
            );
            assert_eq!(
                strict,
                decompose_parts_threads(pos, tris, &par, t),
                "threads = {t}"
            );
            assert_eq!(
                partial,
                decompose_partial_threads(pos, tris, &par, t),
                "threads = {t}"
            );
        }
    }
}
