//! Issue 8's acceptance: silent under similarity transforms stored in float32,
//! still fragile at the sealed placement, small distortion, local alarms.

#![allow(clippy::needless_range_loop)]
mod common;
use common::*;
use meshseal::{decompose, seal, shapes, verify, EdgeState, KeySet, Mesh, Params, Precision};

fn key() -> KeySet {
    KeySet::from_secret(*b"precision test key -- 32 bytes!!")
}

fn meshes() -> Vec<(String, Mesh)> {
    let mut v: Vec<(String, Mesh)> = vec![
        ("icosphere L4".into(), shapes::icosphere(4, 0.05, 1)),
        ("patch".into(), shapes::patch(8, 3, 0.08, 2)),
        (
            "regular torus".into(),
            shapes::torus(12, 8, 2, 0.05, 3, false),
        ),
    ];
    v.extend(shared_meshes());
    if let Ok(only) = std::env::var("MESHSEAL_ONLY") {
        v.retain(|(n, _)| n.contains(&only));
    }
    v
}

fn trials() -> u64 {
    std::env::var("MESHSEAL_TRIALS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(100)
}

#[test]
fn zero_false_alarms_under_random_similarities_stored_in_f32() {
    let p = Params::calibrated();
    for (name, mesh) in meshes() {
        // The identity is drawn at random, as a seal with the defaults does
        // (the seals that flagged an edge are kept below).
        let mut sealed = mesh.clone();
        let stats = seal(&mut sealed, &key(), &p).unwrap();
        let at_home = verify(&shuffle(&sealed, 99).0, &key(), &p).unwrap();
        assert!(at_home.authentic, "{name}: sealed mesh not authentic");
        assert_eq!(
            at_home.step_level, stats.step_level,
            "{name}: the verifier found another step level"
        );
        // The copies are independent (seeded by t): half on another thread.
        let copies = |ts: std::ops::Range<u64>| {
            let mut needing = 0;
            for t in ts {
                let r = verify(&f32_copy(&sealed, &p, t, 1000 + t), &key(), &p).unwrap();
                // The seal's identity is drawn at random: printed, so that
                // a failure can be sealed again with it (SealOptions).
                assert!(
                    r.authentic,
                    "{name}, identity {:?}, transform {t}: {} vertices flagged, {} edges undecidable ({:?})",
                    at_home.identity,
                    r.invalid_vertex_count(),
                    r.edge_state
                        .iter()
                        .filter(|&&s| s == EdgeState::Undecidable)
                        .count(),
                    r.reason
                );
                needing += r.edges_needing_tolerance;
            }
            needing
        };
        let half = trials() / 2;
        let needing = std::thread::scope(|s| {
            let other = s.spawn(|| copies(half..trials()));
            copies(0..half) + other.join().unwrap()
        });
        eprintln!(
            "{name}: {} copies silent; level {}; edges needing the tolerance: {:.2} per copy of {}",
            trials(),
            stats.step_level,
            needing as f64 / trials() as f64,
            stats.edges_sealed
        );
    }
}

#[test]
fn fragile_at_the_sealed_placement_and_small_distortion() {
    let p = Params::calibrated();
    let mut shares_1e5 = Vec::new();
    for (name, mesh) in meshes() {
        let mut sealed = mesh.clone();
        let stats = seal(&mut sealed, &key(), &p).unwrap();
        let diag = sealed.diagonal();
        // Detection at 1e-5 and 1e-4 of the diagonal, and at the sensitivity
        // the seal states and a quarter of it.
        let mut det = [0.0f64; 4];
        let runs = 5;
        let amps = [1e-5, 1e-4, stats.sensitivity, stats.sensitivity / 4.0];
        for (i, amp) in amps.into_iter().enumerate() {
            for s in 0..runs {
                let patch = patch(&sealed, 0.01, 77 + s);
                let attacked = noise(&sealed, &patch, amp * diag, s, Precision::F32);
                det[i] +=
                    flagged_share(&verify(&attacked, &key(), &p).unwrap(), &patch) / runs as f64;
            }
        }
        eprintln!(
            "{name}: rms {:.2e} max {:.2e} mean {:.2e} | 1% patch noise flagged: 1e-5 {:.3}, 1e-4 {:.3}, \
             at the stated sensitivity {:.2e} {:.3}, at a quarter of it {:.3}",
            stats.rms_displacement,
            stats.max_displacement,
            stats.mean_displacement,
            det[0],
            det[1],
            stats.sensitivity,
            det[2],
            det[3]
        );
        // Tiny meshes (a 1% patch of a few vertices) are reported, not asserted.
        if mesh.vertex_count() >= 5000 {
            // Targets of the forgery issue: rms <= 1e-4, 1e-5 noise >= 85% (mean
            // >= 90%), 1e-4 noise >= 97%.
            assert!(
                stats.rms_displacement <= 1e-4,
                "{name}: rms {:.2e}",
                stats.rms_displacement
            );
            assert!(
                det[0] >= 0.85,
                "{name}: 1e-5 patch noise flagged {:.3}",
                det[0]
            );
            assert!(
                det[1] >= 0.97,
                "{name}: 1e-4 patch noise flagged {:.3}",
                det[1]
            );
            // The stated sensitivity is caught (issue 17: >= 97%), and it is
            // not a loose bound: a quarter of it is caught less often.
            assert!(
                det[2] >= 0.97,
                "{name}: noise at the stated sensitivity {:.2e} flagged {:.3}",
                stats.sensitivity,
                det[2]
            );
            assert!(
                det[3] < 0.97,
                "{name}: a quarter of the stated sensitivity {:.2e} flagged {:.3}: the estimate is loose",
                stats.sensitivity,
                det[3]
            );
            shares_1e5.push(det[0]);
        }
    }
    if !shares_1e5.is_empty() {
        let mean = shares_1e5.iter().sum::<f64>() / shares_1e5.len() as f64;
        eprintln!("mean detection at 1e-5: {mean:.3}");
        assert!(mean >= 0.9, "mean detection at 1e-5: {mean:.3}");
    }
}

/// Fine-mesh ring distance from a vertex set (breadth-first).
fn rings(mesh: &Mesh, from: &[u32]) -> Vec<u32> {
    let n = mesh.vertex_count();
    let mut adj: Vec<Vec<u32>> = vec![Vec::new(); n];
    for t in mesh.triangles() {
        for k in 0..3 {
            adj[t[k] as usize].push(t[(k + 1) % 3]);
            adj[t[(k + 1) % 3] as usize].push(t[k]);
        }
    }
    let mut d = vec![u32::MAX; n];
    let mut q = std::collections::VecDeque::new();
    for &v in from {
        d[v as usize] = 0;
        q.push_back(v);
    }
    while let Some(v) = q.pop_front() {
        for &w in &adj[v as usize] {
            if d[w as usize] == u32::MAX {
                d[w as usize] = d[v as usize] + 1;
                q.push_back(w);
            }
        }
    }
    d
}

fn assert_local(name: &str, original: &Mesh, attacked: &Mesh, p: &Params) {
    let modified: Vec<u32> = (0..original.vertex_count() as u32)
        .filter(|&v| original.positions()[v as usize] != attacked.positions()[v as usize])
        .collect();
    let r = verify(attacked, &key(), p).unwrap();
    let d = rings(original, &modified);
    let far = (0..original.vertex_count())
        .filter(|&v| !r.vertex_valid[v] && d[v] > 2)
        .count();
    assert_eq!(
        far,
        0,
        "{name}: {far} flagged vertices are more than two rings from the {} modified",
        modified.len()
    );
    assert!(!r.authentic, "{name}: not detected");
}

#[test]
fn local_edits_flag_nothing_beyond_two_rings() {
    let p = Params::calibrated();
    for (name, mesh) in meshes()
        .into_iter()
        .filter(|(_, m)| m.vertex_count() > 1000)
        .take(6)
    {
        let mut sealed = mesh.clone();
        seal(&mut sealed, &key(), &p).unwrap();
        let diag = sealed.diagonal();
        let patch_v = patch(&sealed, 0.01, 5);
        assert_local(
            &format!("{name} noise"),
            &sealed,
            &noise(&sealed, &patch_v, 1e-4 * diag, 1, Precision::F32),
            &p,
        );
        // A few even vertices moved.
        let dec = decompose(&sealed).unwrap();
        let evens: Vec<u32> = patch_v
            .iter()
            .copied()
            .filter(|&v| dec.is_even[v as usize])
            .take(3)
            .collect();
        assert_local(
            &format!("{name} evens"),
            &sealed,
            &noise(&sealed, &evens, 1e-3 * diag, 2, Precision::F32),
            &p,
        );
        // The patch scaled by 1.2 about its centroid.
        let mut pos = sealed.positions().to_vec();
        let mut c = [0.0; 3];
        for &v in &patch_v {
            for k in 0..3 {
                c[k] += pos[v as usize][k] / patch_v.len() as f64;
            }
        }
        for &v in &patch_v {
            for k in 0..3 {
                pos[v as usize][k] = Precision::F32.round(c[k] + 1.2 * (pos[v as usize][k] - c[k]));
            }
        }
        let mut scaled = sealed.clone();
        scaled.set_positions(pos, Precision::F32).unwrap();
        assert_local(&format!("{name} scaled patch"), &sealed, &scaled, &p);
    }
}

/// bunny_remesh_70k.off, None (with a printed reason) when it is absent.
fn bunny_70k() -> Option<Mesh> {
    let found = meshes()
        .into_iter()
        .find(|(n, _)| n == "bunny_remesh_70k.off");
    if found.is_none() {
        eprintln!("skipped: bunny_remesh_70k.off not found (../shared/meshes)");
    }
    found.map(|(_, m)| m)
}

/// A content-preserving copy of `sealed`: vertices and faces shuffled with
/// seed `order`, then a random similarity (seed `motion`: scale 0.01..100,
/// translation within the budget) stored at f32.
fn f32_copy(sealed: &Mesh, p: &Params, order: u64, motion: u64) -> Mesh {
    let (shuffled, _) = shuffle(sealed, order);
    random_similarity(
        &shuffled,
        motion,
        0.01,
        100.0,
        p.translation_budget,
        Precision::F32,
    )
}

/// `mesh` sealed with identity `id`.
fn sealed_with_identity(mesh: &Mesh, p: &Params, id: u64) -> Mesh {
    let mut sealed = mesh.clone();
    let opts = meshseal::SealOptions {
        payload: vec![],
        identity: Some(id),
    };
    meshseal::seal_with(&mut sealed, &key(), p, &opts).unwrap();
    sealed
}

/// `mesh` sealed with identity `id`, copied through the 100-similarity
/// test's transform `t` (shuffle, similarity, float32) and verified.
fn identity_seal_copied(mesh: &Mesh, p: &Params, id: u64, t: u64) -> meshseal::Report {
    let sealed = sealed_with_identity(mesh, p, id);
    verify(&f32_copy(&sealed, p, t, 1000 + t), &key(), p).unwrap()
}

/// Seals whose identities put an edge's cell step within rounding of a step
/// boundary (bunny_remesh_70k, found by the random identities of the test
/// above), each listed here with the first copy that flagged one edge:
/// the first five (5 of 40 identities, 12 similarities each) before the
/// verifier read the step within its conditioning's rounding window, the
/// last (one run of the test above in four) before that window followed
/// q's gain through the room left (`codebook::step_window`): that edge's
/// room was 0.07, and a 0.05% change of its growth moved q by 0.9%.
#[test]
fn seals_with_a_step_at_a_boundary_stay_silent_under_similarities() {
    let p = Params::calibrated();
    let Some(mesh) = bunny_70k() else { return };
    let cases: [(u64, u64); 6] = [
        (3, 3),
        (19, 0),
        (20, 3),
        (36, 0),
        (40, 3),
        (14_498_831_181_060_330_535, 55),
    ];
    let check = |&(id, t): &(u64, u64)| {
        let r = identity_seal_copied(&mesh, &p, id, t);
        assert!(
            r.authentic,
            "identity {id}, transform {t}: {} edges invalid",
            r.invalid_edge_count()
        );
    };
    std::thread::scope(|s| {
        let other = s.spawn(|| cases[3..].iter().for_each(check));
        cases[..3].iter().for_each(check);
        other.join().unwrap();
    });
}

/// The false-alarm sweep behind SECURITY.md (hardening item 8): `SWEEP_IDS`
/// identities (default 24) times `SWEEP_COPIES` random similarities stored
/// at f32 (default 25) per mesh, `MESHSEAL_ONLY` to pick meshes; prints the
/// copies that are not authentic and fails if there are any.
/// `cargo test --release --test precision -- --ignored --nocapture false_alarm_sweep`
#[test]
#[ignore = "long: about 5 minutes on 2 cores"]
fn false_alarm_sweep_over_identities_and_similarities() {
    let p = Params::calibrated();
    let (ids, copies) = (env_u64("SWEEP_IDS", 24), env_u64("SWEEP_COPIES", 25));
    let mut failed = 0;
    for (name, mesh) in meshes() {
        let run = |ids: &[u64]| {
            let mut bad = vec![];
            for &id in ids {
                let sealed = sealed_with_identity(&mesh, &p, id);
                for t in 0..copies {
                    let moved = f32_copy(&sealed, &p, t + 7 * id, 5000 + t + 131 * id);
                    let r = verify(&moved, &key(), &p).unwrap();
                    if !r.authentic {
                        bad.push((id, t, r.invalid_edge_count()));
                    }
                }
            }
            bad
        };
        let all: Vec<u64> = (1..=ids)
            .map(|i| 0x9e37_79b9_7f4a_7c15u64.wrapping_mul(i))
            .collect();
        let (a, b) = all.split_at(all.len() / 2);
        let bad = std::thread::scope(|s| {
            let other = s.spawn(|| run(b));
            let mut v = run(a);
            v.extend(other.join().unwrap());
            v
        });
        eprintln!(
            "{name}: {} of {} copies not authentic (identity, copy, invalid edges): {bad:?}",
            bad.len(),
            ids * copies
        );
        failed += bad.len();
    }
    assert_eq!(failed, 0, "copies not authentic");
}

/// A seal draws its identity once: every pass that moved twins or over-read
/// edges seals the moved mesh again with the same code word, so a seal of a
/// fresh identity is the seal of that identity fixed. A draw per pass
/// re-rolled every edge's cell each time, and with it the few edges that
/// find none: the bench's 1.1M-vertex mesh at budget 2 was refused in five
/// seals of six with random identities.
#[test]
fn a_fresh_identity_is_drawn_once_per_seal() {
    let mesh = shapes::patch(48, 1, 1e-3, 5);
    for _ in 0..2 {
        let mut fresh = mesh.clone();
        let st = meshseal::seal(&mut fresh, &key(), &Params::calibrated()).unwrap();
        assert!(!st.anonymous && st.identity != 0);
        assert!(
            st.twin_edges_separated > 0,
            "the grid must need more than one pass for this test to say anything"
        );
        let mut fixed = mesh.clone();
        let opts = meshseal::SealOptions {
            payload: vec![],
            identity: Some(st.identity),
        };
        meshseal::seal_with(&mut fixed, &key(), &Params::calibrated(), &opts).unwrap();
        assert_eq!(
            fresh.positions(),
            fixed.positions(),
            "identity {:x}: the fresh seal is not the seal of its identity",
            st.identity
        );
    }
}

/// Moving twins apart must not cost the seal its level: the moved mesh can
/// hold thinner coarse triangles that only a coarser level seals (fandisk
/// sealed at level 15, RMS 9.7e-5, for most identities once a fourth pass
/// of twins was allowed, against 13 and 4.8e-5), and then the seal keeps
/// the earlier pass's complete seal. Whatever the identity, the level stays
/// within a half octave of the others'.
#[test]
fn moving_twins_apart_keeps_the_level_whatever_the_identity() {
    let mut meshes = vec![("regular grid".to_string(), shapes::patch(48, 1, 1e-3, 5))];
    if let Some(m) = shared_mesh("fandisk_remesh_51k.off") {
        meshes.push(("fandisk_remesh_51k.off".into(), m));
    }
    for (name, mesh) in meshes {
        let mut levels = Vec::new();
        for id in 1..=4u64 {
            let mut sealed = mesh.clone();
            let opts = meshseal::SealOptions {
                payload: vec![],
                identity: Some(id),
            };
            let st =
                meshseal::seal_with(&mut sealed, &key(), &Params::calibrated(), &opts).unwrap();
            eprintln!(
                "{name}, identity {id}: level {}, RMS {:.2e}, twins moved {} left {}",
                st.step_level, st.rms_displacement, st.twin_edges_separated, st.twin_edges_left
            );
            assert!(
                verify(&sealed, &key(), &Params::calibrated())
                    .unwrap()
                    .authentic
            );
            levels.push(st.step_level);
        }
        let (lo, hi) = (levels.iter().min().unwrap(), levels.iter().max().unwrap());
        assert!(hi - lo <= 1, "{name}: levels {levels:?}");
    }
}

/// The bench's 1.1M-vertex mesh (bunny_remesh_70k twice subdivided with
/// displaced midpoints, as f32 buffers) seals at the default budget with
/// fresh identities, every twins' round run. Before the identity was drawn
/// once per seal and a few failing edges' moves were tried locally
/// (`src/seal/repair.rs`), five seals of six were refused there and the
/// sixth kept 109869 of its 843264 edges' twins.
#[test]
#[ignore = "about 2 min: three seals of a 1.1M-vertex mesh"]
fn a_million_vertex_mesh_seals_at_the_budget_with_fresh_identities() {
    let Some(base) = shared_mesh("bunny_remesh_70k.off") else {
        return;
    };
    let (mut pos, mut tris) = (base.positions().to_vec(), base.triangles().to_vec());
    for _ in 0..2 {
        (pos, tris) = shapes::subdivide(&pos, &tris, shapes::displaced_midpoint);
    }
    let xyz: Vec<f32> = pos.iter().flatten().map(|&c| c as f32).collect();
    let idx: Vec<u32> = tris.iter().flatten().copied().collect();
    let mesh = Mesh::from_flat_f32(&xyz, &idx).unwrap();
    let params = Params::calibrated();
    for i in 0..3 {
        let mut sealed = mesh.clone();
        let t = std::time::Instant::now();
        let st = seal(&mut sealed, &key(), &params).unwrap();
        eprintln!(
            "seal {i}: level {}, twins left {} of {}, RMS {:.2e}, {:.1} s",
            st.step_level,
            st.twin_edges_left,
            st.edges_sealed,
            st.rms_displacement,
            t.elapsed().as_secs_f64()
        );
        assert!(
            st.twin_edges_left * 100 <= st.edges_sealed,
            "seal {i}: {} twins left",
            st.twin_edges_left
        );
        assert!(verify(&sealed, &key(), &params).unwrap().authentic);
    }
}

/// A dense CAD mesh: fandisk_remesh_51k once subdivided with displaced
/// midpoints (204K vertices, stored f32 at the origin). A few of its 153216
/// coarse edges are slivers with no descriptor feature on a grid, and none
/// found a decidable cell at any level: until the seal moved such an edge
/// by a few of its cells (as it moves an over-read one), the whole mesh was
/// refused as "too coarse for any useful seal". It seals now, at the level
/// of its bulk, and its copies verify authentic (about 15 s).
#[test]
fn a_dense_cad_subdivision_seals_and_its_copies_verify_authentic() {
    let Some(mesh) = subdivided_shared_mesh("fandisk_remesh_51k.off") else {
        return;
    };
    let p = Params::default();
    let sealed = sealed_with_identity(&mesh, &p, 0x5eed);
    let report = verify(&sealed, &key(), &p).unwrap();
    assert!(report.authentic, "in place: {:?}", report.verdict);
    for t in 0..2 {
        let r = verify(&f32_copy(&sealed, &p, t, 2000 + t), &key(), &p).unwrap();
        assert!(r.authentic, "copy {t}: {:?}", r.verdict);
    }
}
