//! Topology and the decomposition's precheck are linear in the number of
//! corners whatever the valences (issue 14 and the forgery issue's DoS items):
//! a valid fan with one vertex of valence 80K (quadratic per-vertex scans took
//! 4.3 s, and 11 minutes at 1M) is refused as not semi-regular in well under
//! 50 ms, end to end through `decompose` and `info`; invalid meshes of the same
//! size (a duplicate face, a flipped face, 80K faces on one edge, two fans
//! sharing their centre) are refused with their own error just as fast.
//!
//! Times are thread CPU time, best of three runs (the machine is shared), and
//! printed. The bounds hold in release builds (`cargo test --release`); debug
//! builds (which also cross-check every topology against the checked
//! construction) only print them.

use meshseal::{decompose, info, seal, shapes, verify, Error, KeySet, Mesh, Params, Precision};

fn thread_cpu_ms() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: valid pointer to a timespec.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 * 1e3 + ts.tv_nsec as f64 * 1e-6
}

/// Best of three runs of `f`, in ms of this thread's CPU time.
fn best_ms<T>(what: &str, mut f: impl FnMut() -> T) -> (T, f64) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..3 {
        let c = thread_cpu_ms();
        let r = f();
        best = best.min(thread_cpu_ms() - c);
        out = Some(r);
    }
    eprintln!("{what}: {best:.2} ms (thread CPU, best of 3)");
    (out.unwrap(), best)
}

fn check_bound(what: &str, ms: f64, bound: f64) {
    if cfg!(debug_assertions) {
        eprintln!("(debug build: {what} bound of {bound} ms not checked)");
    } else {
        assert!(ms < bound, "{what}: {ms:.1} ms, bound {bound} ms");
    }
}

/// A disc: vertex 0 in the middle, `n` rim vertices, `n` faces (0, i, i+1).
fn fan(n: u32) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let mut pos = vec![[0.0, 0.0, 0.0]];
    for i in 0..n {
        let a = i as f64 * std::f64::consts::TAU / n as f64;
        pos.push([a.cos(), a.sin(), 0.0]);
    }
    let tris = (1..=n).map(|i| [0, i, i % n + 1]).collect();
    (pos, tris)
}

fn mesh(pos: Vec<[f64; 3]>, tris: Vec<[u32; 3]>) -> Mesh {
    Mesh::new(pos, tris, Precision::F64).unwrap()
}

/// The fan is a valid manifold disc: topology accepts it and the
/// decomposition refuses it (vertex 0 cannot be odd, nor can the rim
/// vertices of valence 2, and they are adjacent).
fn fan_refused_in(n: u32, bound: f64) {
    let (pos, tris) = fan(n);
    let m = mesh(pos, tris);
    let what = format!("decompose of a {n}-face fan");
    let (r, ms) = best_ms(&what, || decompose(&m));
    match r {
        Err(Error::NotSemiRegular(why)) => assert!(why.contains("irregular vertices"), "{why}"),
        other => panic!("{what}: {other:?}"),
    }
    check_bound(&what, ms, bound);
    let what = format!("info of a {n}-face fan");
    let (r, ms) = best_ms(&what, || info(&m).unwrap());
    assert_eq!(r.shape.components, 1);
    assert_eq!(r.shape.boundary_loops, 1);
    assert_eq!(r.shape.boundary_edges, n as usize);
    assert!(matches!(r.decomposition, Err(Error::NotSemiRegular(_))));
    check_bound(&what, ms, bound);
}

#[test]
fn fan_of_80k_faces_is_refused_in_under_50_ms() {
    fan_refused_in(80_000, 50.0);
}

#[test]
fn fan_of_1m_faces_is_refused_in_under_half_a_second() {
    fan_refused_in(1_000_000, 500.0);
}

/// Invalid meshes with a vertex of valence 80K take the checked construction
/// (three counting sorts of the half-edges); it is linear too.
#[test]
fn invalid_80k_fans_are_refused_with_their_error_in_under_50_ms_per_80k_faces() {
    let n = 80_000u32;
    let (pos, tris) = fan(n);
    type Case = (&'static str, Vec<[f64; 3]>, Vec<[u32; 3]>, Error);
    let cases: Vec<Case> = vec![
        {
            let mut t = tris.clone();
            t.push([t[7][1], t[7][2], t[7][0]]);
            (
                "a duplicate face",
                pos.clone(),
                t,
                Error::DuplicateFace {
                    first: 7,
                    second: n as usize,
                },
            )
        },
        {
            let mut t = tris.clone();
            t[40_000].swap(1, 2);
            (
                "a flipped face",
                pos.clone(),
                t,
                Error::InconsistentOrientation { a: 0, b: 40_001 },
            )
        },
        {
            // A book: n faces on edge (0, 1), alternating directions.
            let mut p = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
            let mut t = Vec::new();
            for i in 0..n {
                let a = i as f64 * std::f64::consts::TAU / n as f64;
                p.push([0.5, a.cos(), a.sin()]);
                t.push(if i % 2 == 0 {
                    [0, 1, i + 2]
                } else {
                    [1, 0, i + 2]
                });
            }
            (
                "80K faces on one edge",
                p,
                t,
                Error::NonManifoldEdge { a: 0, b: 1 },
            )
        },
        {
            // Two fans sharing their centre.
            let mut p = pos.clone();
            p.extend(pos[1..].iter().map(|q| [q[0], q[1], 1.0]));
            let mut t = tris.clone();
            t.extend(
                tris.iter()
                    .map(|f| f.map(|x| if x == 0 { 0 } else { x + n })),
            );
            (
                "two fans on one vertex",
                p,
                t,
                Error::NonManifoldVertex { vertex: 0 },
            )
        },
    ];
    for (what, p, t, want) in cases {
        // 50 ms per 80K faces (two fans have twice as many).
        let bound = 50.0 * t.len() as f64 / n as f64;
        let m = mesh(p, t);
        let what = format!("decompose of an 80K fan with {what}");
        let (r, ms) = best_ms(&what, || decompose(&m));
        assert_eq!(r.err(), Some(want.clone()), "{what}");
        check_bound(&what, ms, bound);
        assert_eq!(info(&m).err(), Some(want), "{what}");
    }
}

/// 1000 small regular tori side by side: 1000 components with several valid
/// labelings each. The tie rule judges each on its own edges (it used to
/// judge the whole mesh once per labeling: 1.36 s for 100 tori, 4x per
/// doubling). Sealing reorders many tori's near-equal labelings, so no code
/// word reads under the first ones: the verifier judges every torus locally
/// and the whole mesh twice. The target is 1 s. Measured (thread
/// CPU, best of 3): 577 ms on an earlier 2-core machine, 990-1030 ms on a
/// slower one before the strong cells and 1150-1180 ms with them (their
/// seal moves the tori's coefficients further, and more default labelings
/// then miss the sealed one: 28032 of 36000 edges judged past their central
/// reading, not 24777); on this stop's machine 762 ms, and 365 ms since a
/// component's labelings are ranked by their exact readings alone (the
/// wrong ones read almost nothing there, and enumerating their other
/// readings was most of the work; the one chosen is judged in full). The
/// bound is the target.
#[test]
fn a_thousand_ambiguous_tori_verify_in_linear_time() {
    let (mut pos, mut tris) = (Vec::new(), Vec::new());
    for i in 0..1000u32 {
        let t = shapes::torus(4, 3, 1, 0.05, 7 + i as u64, false);
        let base = pos.len() as u32;
        let (dx, dy) = ((i % 40) as f64 * 3.0, (i / 40) as f64 * 3.0);
        pos.extend(t.positions().iter().map(|p| [p[0] + dx, p[1] + dy, p[2]]));
        tris.extend(t.triangles().iter().map(|f| f.map(|v| v + base)));
    }
    let mut m = mesh(pos, tris);
    let d = decompose(&m).unwrap();
    assert!(
        d.alternative_counts().len() >= 1000,
        "{:?}",
        d.alternative_counts().len()
    );
    let key = KeySet::from_secret([9; 32]);
    let p = Params::default();
    seal(&mut m, &key, &p).unwrap();
    let what = format!(
        "verify of 1000 sealed ambiguous tori ({} faces)",
        m.triangles().len()
    );
    let (r, ms) = best_ms(&what, || verify(&m, &key, &p).unwrap());
    assert!(r.authentic, "{:?}", r.reason);
    check_bound(&what, ms, 1000.0);
    // Every torus touched (one odd vertex moved 5% of the diagonal): each
    // component's labelings are judged again.
    let mut pos = m.positions().to_vec();
    for e in d.edges.iter().step_by(d.edges.len() / 1000) {
        pos[e.odd as usize][2] += 0.1;
    }
    let mut touched = m.clone();
    touched.set_positions(pos, Precision::F32).unwrap();
    let what = format!(
        "verify of 1000 touched ambiguous tori ({} faces)",
        m.triangles().len()
    );
    let (r, ms) = best_ms(&what, || verify(&touched, &key, &p).unwrap());
    assert!(!r.authentic);
    // Not authentic: the verifier also probes the paper scheme's settings
    // (its own tie rule capped at 16 whole-mesh passes); measured 696 ms on
    // an earlier machine, 880 -> 439 ms here with the exact-reading ranking.
    check_bound(&what, ms, 2000.0);
}
