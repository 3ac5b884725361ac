//! Partial decomposition (issue 13): connectivity damage is located, the rest
//! is decomposed exactly as before. Fixed seeds; every case prints its figures.
//! The attacks run on the generated meshes and every shared mesh but the
//! three largest by default (intact meshes and holes: every mesh); the
//! ignored sweep runs every attack on every mesh.

#![allow(clippy::needless_range_loop)]
mod common;
use common::attacks::*;
use common::*;
use meshseal::subdivision::{decompose_partial, decompose_parts};
use meshseal::topology::Topology;
use meshseal::{shapes, Decomposition, Mesh, Precision};
// Ordered maps and sets: the figures must not depend on a
// per-process hash seed.
use std::collections::BTreeSet as HashSet;

fn partial(mesh: &Mesh) -> Decomposition {
    let topo = Topology::build(mesh.vertex_count(), mesh.triangles()).unwrap();
    decompose_partial(mesh.positions(), mesh.triangles(), &topo)
}

fn strict(mesh: &Mesh) -> Decomposition {
    let topo = Topology::build(mesh.vertex_count(), mesh.triangles()).unwrap();
    decompose_parts(mesh.positions(), mesh.triangles(), &topo).unwrap()
}

fn generated() -> Vec<(String, Mesh)> {
    vec![
        ("tetrasphere".into(), shapes::tetrasphere(4, 0.04, 11)),
        ("octasphere".into(), shapes::octasphere(4, 0.05, 12)),
        ("icosphere".into(), shapes::icosphere(4, 0.05, 13)),
        ("patch".into(), shapes::patch(6, 3, 0.08, 14)),
        ("torus".into(), shapes::torus(10, 6, 3, 0.05, 15, true)),
        (
            "regular torus".into(),
            shapes::torus(8, 6, 3, 0.05, 16, false),
        ),
        (
            "two components".into(),
            shapes::union(
                &shapes::icosphere(3, 0.05, 17),
                &shapes::patch(4, 3, 0.05, 18),
                [3.0, 0.0, 0.0],
            ),
        ),
    ]
}

fn all_meshes() -> Vec<(String, Mesh)> {
    generated().into_iter().chain(shared_meshes()).collect()
}

/// How many of the largest shared meshes only the ignored sweep attacks (they
/// are three quarters of the vertices, and of the time).
const LARGEST_IN_SWEEP_ONLY: usize = 3;

/// The meshes the attack tests run on by default: the generated ones and
/// every shared mesh but the largest [`LARGEST_IN_SWEEP_ONLY`].
fn default_meshes() -> Vec<(String, Mesh)> {
    let files = shared_mesh_files();
    let cut = files.len().saturating_sub(LARGEST_IN_SWEEP_ONLY);
    generated()
        .into_iter()
        .chain(files[..cut].iter().map(|p| named_off(p)))
        .collect()
}

/// Over all combinations of alternatives, the one sharing the most edges with
/// the intact decomposition.
fn closest_alternative(d: &Decomposition, intact: &Decomposition, at: &Attack) -> Decomposition {
    let topo = Topology::build(at.mesh.vertex_count(), at.mesh.triangles()).unwrap();
    let key = |o: u32, a: u32, b: u32| (o, a.min(b), a.max(b));
    let want: HashSet<(u32, u32, u32)> =
        intact.edges.iter().map(|e| key(e.odd, e.a, e.b)).collect();
    let counts = d.alternative_counts();
    let mut choice = vec![0usize; counts.len()];
    let mut best = (0, d.clone());
    loop {
        let c = d
            .alternative(at.mesh.positions(), at.mesh.triangles(), &topo, &choice)
            .unwrap();
        let same = c
            .edges
            .iter()
            .filter(|e| {
                let m = |v: u32| at.old_of[v as usize];
                want.contains(&key(m(e.odd), m(e.a), m(e.b)))
            })
            .count();
        if same > best.0 {
            best = (same, c);
        }
        // Next combination.
        let mut i = 0;
        while i < counts.len() {
            choice[i] += 1;
            if choice[i] < counts[i] {
                break;
            }
            choice[i] = 0;
            i += 1;
        }
        if i == counts.len() {
            return best.1;
        }
    }
}

/// The structural guarantees of any partial decomposition.
fn check_invariants(name: &str, mesh: &Mesh, d: &Decomposition) {
    let n = mesh.vertex_count();
    let mut in_damage = vec![0u32; n];
    for r in &d.damage {
        for &v in &r.vertices {
            in_damage[v as usize] += 1;
        }
        assert!(!r.vertices.is_empty(), "{name}: empty damage region");
    }
    assert!(
        in_damage.iter().all(|&c| c <= 1),
        "{name}: vertex in two regions"
    );
    let mut odd_of = vec![0u32; n];
    let faces_of = {
        let mut c = vec![0usize; n];
        for t in mesh.triangles() {
            for &v in t {
                c[v as usize] += 1;
            }
        }
        c
    };
    let border = border_vertices(n, mesh.triangles());
    for e in &d.edges {
        odd_of[e.odd as usize] += 1;
        assert_eq!(
            in_damage[e.odd as usize], 0,
            "{name}: edge of a damaged odd vertex"
        );
        assert!(e.tris[0] != NONE && (e.tris[0] as usize) < d.coarse_triangles.len());
        if e.tris[1] == NONE {
            assert!(border[e.odd as usize] && faces_of[e.odd as usize] == 3);
        } else {
            assert_eq!(faces_of[e.odd as usize], 6, "{name}: interior odd vertex");
        }
        assert!(d.is_even[e.a as usize] && d.is_even[e.b as usize]);
    }
    for v in 0..n {
        if in_damage[v] == 0 {
            assert!(
                (d.is_even[v] && odd_of[v] == 0) || (!d.is_even[v] && odd_of[v] == 1),
                "{name}: vertex {v} neither explained nor damaged"
            );
        }
    }
}

struct Figures {
    changed: usize,
    covered: usize,
    damaged: usize,
    max_ring: u32,
    beyond_2: usize,
    kept_edges: usize,
    expected_edges: usize,
    /// Edges that are not edges of the intact mesh.
    wrong: usize,
}

/// Measure one attack against the intact decomposition; asserts that no wrong
/// edge appears, that every intact edge outside the damage is kept, and the
/// structural invariants.
fn measure(name: &str, intact: &Decomposition, at: &Attack) -> (Figures, Decomposition) {
    let mut d = partial(&at.mesh);
    if intact.tie_broken_components > 0 {
        // Ambiguous: verification picks the labeling with the key; here, the
        // alternative closest to the intact one.
        d = closest_alternative(&d, intact, at);
    }
    check_invariants(name, &at.mesh, &d);
    let damaged = d.damaged_vertices();
    let covered = at.changed.iter().filter(|&&v| damaged[v as usize]).count();
    let dist = ring_distance(&at.mesh, &at.changed);
    let far: Vec<u32> = (0..at.mesh.vertex_count())
        .filter(|&v| damaged[v])
        .map(|v| dist[v])
        .collect();
    let key = |o: u32, a: u32, b: u32| (o, a.min(b), a.max(b));
    let want: HashSet<(u32, u32, u32)> =
        intact.edges.iter().map(|e| key(e.odd, e.a, e.b)).collect();
    let mut new_of = vec![NONE; intact.is_even.len()];
    for (v, &o) in at.old_of.iter().enumerate() {
        if o != NONE {
            new_of[o as usize] = v as u32;
        }
    }
    let mut got = HashSet::new();
    let mut wrong = 0;
    for e in &d.edges {
        let (o, a, b) = (
            at.old_of[e.odd as usize],
            at.old_of[e.a as usize],
            at.old_of[e.b as usize],
        );
        if o != NONE && a != NONE && b != NONE && want.contains(&key(o, a, b)) {
            got.insert(key(o, a, b));
        } else {
            wrong += 1;
        }
    }

    for v in 0..at.mesh.vertex_count() {
        if !damaged[v] && at.old_of[v] != NONE {
            assert_eq!(
                d.is_even[v], intact.is_even[at.old_of[v] as usize],
                "{name}: explained vertex {v} changed parity"
            );
        }
    }
    let mut expected = 0;
    for e in &intact.edges {
        let [o, a, b] = [e.odd, e.a, e.b].map(|v| new_of[v as usize]);
        if [o, a, b].iter().all(|&v| v != NONE && !damaged[v as usize]) {
            expected += 1;
            assert!(
                got.contains(&key(e.odd, e.a, e.b)),
                "{name}: intact edge of odd vertex {} lost outside the damage",
                e.odd
            );
        }
    }
    let f = Figures {
        changed: at.changed.len(),
        covered,
        damaged: far.len(),
        max_ring: far.iter().copied().max().unwrap_or(0),
        beyond_2: far.iter().filter(|&&x| x > 2).count(),
        kept_edges: d.edges.len(),
        expected_edges: expected,
        wrong,
    };
    (f, d)
}

fn report(mesh: &str, case: &str, f: &Figures, d: &Decomposition) {
    let mut reasons: Vec<String> = d.damage.iter().map(|r| format!("{:?}", r.reason)).collect();
    reasons.sort();
    reasons.dedup();
    eprintln!(
        "{mesh:>32} {case:<12} changed {:>4} covered {:>4} ({:>5.1}%) damaged {:>5} max ring {} beyond 2: {:>3} regions {} [{}] edges {} (outside damage {}, wrong {})",
        f.changed,
        f.covered,
        100.0 * f.covered as f64 / f.changed.max(1) as f64,
        f.damaged,
        f.max_ring,
        f.beyond_2,
        d.damage.len(),
        reasons.join(","),
        f.kept_edges,
        f.expected_edges,
        f.wrong,
    );
}

#[test]
fn intact_meshes_give_no_damage_and_the_strict_decomposition() {
    for (name, mesh) in all_meshes() {
        let s = strict(&mesh);
        let p = partial(&mesh);
        assert!(p.damage.is_empty(), "{name}");
        assert_eq!(p.is_even, s.is_even, "{name}");
        assert_eq!(p.edges, s.edges, "{name}");
        assert_eq!(p.coarse_triangles, s.coarse_triangles, "{name}");
        assert_eq!(p.alternative_counts(), s.alternative_counts(), "{name}");
        assert_eq!(p.tie_broken_components, s.tie_broken_components, "{name}");
    }
}

/// Runs `attack` on every mesh and checks coverage and localisation: each
/// trial covers at least `min_cover` of the changed vertices, all trials
/// together at least 95%, each trial has at most `max_wrong` edges that are
/// not intact edges, and over all
/// trials at most `max_beyond` of the damaged vertices lie beyond 2 rings of
/// the change (printed per trial: where the damage cuts a part off the rest,
/// that part has no labeling tied to the rest and is damaged too).
fn run_case(
    case: &str,
    meshes: &[(String, Mesh)],
    trials: u64,
    min_cover: f64,
    max_beyond: f64,
    max_wrong: usize,
    attack: impl Fn(&Mesh, u64) -> Attack,
) {
    let mut worst_cover: f64 = 1.0;
    let mut total_beyond = 0;
    let mut total_damaged = 0;
    let mut failures = Vec::new();
    let mut undetectable = 0;
    let mut runs = 0;
    let (mut all_covered, mut all_changed) = (0, 0);
    for (name, mesh) in meshes {
        runs += trials;
        let intact = strict(mesh);
        for seed in 0..trials {
            let at = attack(mesh, seed);
            let topo = Topology::build(at.mesh.vertex_count(), at.mesh.triangles()).unwrap();
            if decompose_parts(at.mesh.positions(), at.mesh.triangles(), &topo).is_ok() {
                // The change left a valid semi-regular mesh (e.g. a hole that
                // is exactly a coarse vertex's star under another labeling of
                // a regular torus): connectivity cannot show it, only the seal.
                eprintln!("{name:>32} {case:<12} seed {seed}: still semi-regular, undetectable by connectivity");
                undetectable += 1;
                continue;
            }
            let (f, d) = measure(&format!("{name} {case} {seed}"), &intact, &at);
            report(name, case, &f, &d);
            let cover = f.covered as f64 / f.changed.max(1) as f64;
            all_covered += f.covered;
            all_changed += f.changed;
            worst_cover = worst_cover.min(cover);
            total_beyond += f.beyond_2;
            total_damaged += f.damaged;
            if f.wrong > max_wrong {
                failures.push(format!(
                    "{name} {case} {seed}: {} edges that are not intact edges",
                    f.wrong
                ));
            }
            if d.damage.is_empty() {
                failures.push(format!("{name} {case} {seed}: no damage found"));
            }
            if cover < min_cover {
                failures.push(format!(
                    "{name} {case} {seed}: {} of {} changed vertices damaged",
                    f.covered, f.changed
                ));
            }
        }
    }
    eprintln!(
        "{case}: worst coverage {:.1}%, {total_beyond} of {total_damaged} damaged vertices beyond 2 rings, {undetectable} of {runs} still semi-regular",
        100.0 * worst_cover
    );
    let overall = all_covered as f64 / all_changed.max(1) as f64;
    eprintln!(
        "{case}: {all_covered} of {all_changed} changed vertices damaged ({:.1}%)",
        100.0 * overall
    );
    if overall < 0.95 {
        failures.push(format!("{case}: overall coverage {:.1}%", 100.0 * overall));
    }
    if undetectable * 10 > runs {
        failures.push(format!(
            "{case}: {undetectable} of {runs} changes left a semi-regular mesh"
        ));
    }
    if total_beyond as f64 > max_beyond * total_damaged as f64 {
        failures.push(format!(
            "{case}: {total_beyond} of {total_damaged} damaged vertices beyond 2 rings"
        ));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn one_flipped_edge_is_located_within_two_rings() {
    run_case("flip", &default_meshes(), 4, 1.0, 0.01, 0, flip);
}

#[test]
fn one_deleted_face_is_located_within_two_rings() {
    run_case(
        "delete face",
        &default_meshes(),
        4,
        1.0,
        0.01,
        0,
        delete_face,
    );
}

fn holes(meshes: &[(String, Mesh)]) {
    run_case("hole", meshes, 3, 0.8, 0.05, 0, |m, s| {
        hole(m, 2 + s as usize, s)
    });
}

fn remeshed_patches(meshes: &[(String, Mesh)]) {
    run_case("remesh", meshes, 3, 0.8, 0.05, 0, |m, s| {
        remesh(m, 2 + s as usize, s)
    });
}

fn stitched_patches(meshes: &[(String, Mesh)]) {
    let other = shapes::icosphere(4, 0.05, 99);
    run_case("stitch", meshes, 3, 0.8, 0.05, 8, |m, s| {
        stitch(m, &other, 2 + s as usize, s)
    });
}

/// On every mesh: the share of holes that leave a semi-regular mesh (on the
/// regular tori, where a hole can be exactly a coarse vertex's star) is
/// bounded over the whole set, which the smaller default set would change.
#[test]
fn a_hole_is_located() {
    holes(&all_meshes());
}

#[test]
fn a_remeshed_patch_is_located() {
    remeshed_patches(&default_meshes());
}

#[test]
fn a_patch_from_another_mesh_is_located() {
    stitched_patches(&default_meshes());
}

/// Every attack on every mesh, the largest shared ones too (about 30 s):
/// `cargo test --release --test partial -- --ignored --nocapture`.
#[test]
#[ignore]
fn sweep_every_case_on_every_mesh() {
    let meshes = all_meshes();
    run_case("flip", &meshes, 4, 1.0, 0.01, 0, flip);
    run_case("delete face", &meshes, 4, 1.0, 0.01, 0, delete_face);
    holes(&meshes);
    remeshed_patches(&meshes);
    stitched_patches(&meshes);
}

/// The partial result as a set, in the original vertex numbering.
type Canon = (Vec<bool>, Vec<(u32, u32, u32)>, Vec<(Vec<u32>, String)>);

fn canonical(d: &Decomposition, inv: &[u32]) -> Canon {
    let n = d.is_even.len();
    let damaged = d.damaged_vertices();
    let mut even = vec![false; n];
    for v in 0..n {
        even[inv[v] as usize] = d.is_even[v] && !damaged[v];
    }
    let mut edges: Vec<(u32, u32, u32)> = d
        .edges
        .iter()
        .map(|e| {
            let (a, b) = (inv[e.a as usize], inv[e.b as usize]);
            (inv[e.odd as usize], a.min(b), a.max(b))
        })
        .collect();
    edges.sort_unstable();
    let mut regions: Vec<(Vec<u32>, String)> = d
        .damage
        .iter()
        .map(|r| {
            let mut v: Vec<u32> = r.vertices.iter().map(|&v| inv[v as usize]).collect();
            v.sort_unstable();
            (v, format!("{:?}", r.reason))
        })
        .collect();
    regions.sort();
    (even, edges, regions)
}

#[test]
fn damaged_decomposition_is_order_invariant() {
    let other = shapes::icosphere(4, 0.05, 99);
    let mut meshes = generated();
    for name in [
        "wtt_cut_ico_645.off",
        "wtt_bunny_16386.off",
        "elephant_holes_butterfly_22k.off",
    ] {
        if let Some(m) = shared_mesh(name) {
            meshes.push((name.into(), m));
        }
    }
    for (name, mesh) in meshes {
        let attacks = [
            ("flip", flip(&mesh, 1)),
            ("delete face", delete_face(&mesh, 1)),
            ("hole", hole(&mesh, 3, 1)),
            ("remesh", remesh(&mesh, 3, 1)),
            ("stitch", stitch(&mesh, &other, 3, 1)),
        ];
        for (case, at) in attacks {
            let base = partial(&at.mesh);
            let id: Vec<u32> = (0..at.mesh.vertex_count() as u32).collect();
            let want = canonical(&base, &id);
            for seed in 0..2 {
                let (s, perm) = shuffle(&at.mesh, 40 + seed);
                let mut inv = vec![0u32; perm.len()];
                for (v, &p) in perm.iter().enumerate() {
                    inv[p as usize] = v as u32;
                }
                assert!(
                    canonical(&partial(&s), &inv) == want,
                    "{name} {case}: shuffle {seed} changes the result"
                );
            }
        }
    }
}

#[test]
fn ambiguous_torus_keeps_its_alternatives_when_damaged() {
    let mesh = shapes::torus(8, 6, 3, 0.05, 16, false);
    let s = strict(&mesh);
    assert_eq!(s.tie_broken_components, 1);
    let at = flip(&mesh, 3);
    let d = partial(&at.mesh);
    check_invariants("regular torus flip", &at.mesh, &d);
    eprintln!(
        "regular torus with a flipped edge: {} damaged vertices, alternatives {:?}",
        d.damaged_vertices().iter().filter(|&&x| x).count(),
        d.alternative_counts()
    );
    assert_eq!(d.tie_broken_components, 1);
    assert!(d.alternative_counts()[0] >= 2);
}

#[test]
fn every_face_of_a_non_subdivided_mesh_is_damaged() {
    // The base icosahedron: no 1-to-4 structure anywhere.
    let ico = shapes::icosphere(1, 0.0, 1);
    let base = Mesh::new(
        ico.positions()[..12].to_vec(),
        shapes::icosahedron_faces().to_vec(),
        Precision::F64,
    )
    .unwrap();
    let d = partial(&base);
    check_invariants("icosahedron", &base, &d);
    assert!(d.edges.is_empty());
    assert_eq!(d.damage.len(), 1);
    assert_eq!(d.damage[0].vertices.len(), 12);
    assert_eq!(d.damage[0].faces.len(), 20);
}

/// Best of `runs` wall times of `f`, in ms.
fn best_ms(runs: usize, mut f: impl FnMut()) -> f64 {
    (0..runs)
        .map(|_| {
            let t = std::time::Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e3
        })
        .fold(f64::INFINITY, f64::min)
}

/// Many meshes side by side (one mesh, several components), by concatenation.
fn concat(parts: &[Mesh]) -> Mesh {
    let (mut pos, mut tris) = (Vec::new(), Vec::new());
    for (i, m) in parts.iter().enumerate() {
        let base = pos.len() as u32;
        pos.extend(
            m.positions()
                .iter()
                .map(|p| [p[0] + 3.0 * i as f64, p[1], p[2]]),
        );
        tris.extend(m.triangles().iter().map(|t| t.map(|v| v + base)));
    }
    Mesh::new(pos, tris, Precision::F64).unwrap()
}

/// A fan of `n` coarse triangles around one vertex, subdivided once (4n
/// faces, a vertex of valence n).
fn fan(n: usize) -> Mesh {
    let mut pos = vec![[0.0, 0.0, 0.0]];
    let mut tris = Vec::new();
    for i in 0..n {
        let a = std::f64::consts::TAU * i as f64 / n as f64;
        pos.push([a.cos(), a.sin(), 0.0]);
        tris.push([0, 1 + i as u32, 1 + ((i + 1) % n) as u32]);
    }
    let (p, t) = shapes::subdivide(&pos, &tris, |a, b| {
        [
            (a[0] + b[0]) / 2.0,
            (a[1] + b[1]) / 2.0,
            (a[2] + b[2]) / 2.0,
        ]
    });
    Mesh::new(p, t, Precision::F64).unwrap()
}

/// Linear time, measured by doubling the input twice (a quadratic term would
/// multiply the time by 16 from the smallest to the largest input, a linear
/// one by 4), and by the cost per face against one big damaged mesh. About
/// 10 s in --release.
#[test]
fn partial_decomposition_is_linear_and_costs_nothing_on_intact_meshes() {
    let time = |m: &Mesh, partial_path: bool| {
        let topo = Topology::build(m.vertex_count(), m.triangles()).unwrap();
        best_ms(3, || {
            if partial_path {
                std::hint::black_box(decompose_partial(m.positions(), m.triangles(), &topo));
            } else {
                std::hint::black_box(decompose_parts(m.positions(), m.triangles(), &topo).unwrap());
            }
        })
    };
    let per = |ms: f64, m: &Mesh| 1e6 * ms / m.face_count() as f64;
    // One mesh: intact (strict and partial path), with a flipped edge, with a hole.
    let big = shapes::icosphere(7, 0.05, 5); // 163842 vertices, 327680 faces
                                             // The two paths on the intact mesh in turns, best of 7 each (a burst of
                                             // load on the shared machine then hits both).
    let (strict_ms, intact_ms) = {
        let topo = Topology::build(big.vertex_count(), big.triangles()).unwrap();
        (0..7).fold((f64::INFINITY, f64::INFINITY), |(s, p), _| {
            let strict = best_ms(1, || {
                std::hint::black_box(
                    decompose_parts(big.positions(), big.triangles(), &topo).unwrap(),
                );
            });
            let partial = best_ms(1, || {
                std::hint::black_box(decompose_partial(big.positions(), big.triangles(), &topo));
            });
            (s.min(strict), p.min(partial))
        })
    };
    let flipped = flip(&big, 1).mesh;
    let damaged_ms = time(&flipped, true);
    let hole_ms = time(&hole(&big, 4, 2).mesh, true);
    eprintln!(
        "icosphere 7 ({} faces): strict {strict_ms:.1} ms, partial intact {intact_ms:.1} ms, one flip {damaged_ms:.1} ms, a hole {hole_ms:.1} ms",
        big.face_count()
    );
    // Many damaged components: 64, 128 and 256 small tori, each with a flipped edge.
    let torus = shapes::torus(10, 6, 2, 0.05, 15, true);
    let tori: Vec<Mesh> = (0..256).map(|i| flip(&torus, i).mesh).collect();
    let many: Vec<(Mesh, f64)> = [64, 128, 256]
        .iter()
        .map(|&k| {
            let m = concat(&tori[..k]);
            let ms = time(&m, true);
            (m, ms)
        })
        .collect();
    // One vertex of high valence: fans of 20000, 40000 and 80000 coarse
    // triangles, each with a flipped edge (at the hub: no other edge of a fan
    // can be flipped). Smaller fans fit in the caches, which skews the growth.
    let fans: Vec<(Mesh, f64, f64)> = [20000, 40000, 80000]
        .iter()
        .map(|&n| {
            let f = fan(n);
            let strict = time(&f, false);
            let flipped = flip(&f, 3).mesh;
            let ms = time(&flipped, true);
            (flipped, strict, ms)
        })
        .collect();
    for (m, ms) in &many {
        eprintln!(
            "{} damaged tori ({} faces): {ms:.1} ms ({:.0} ns/face against {:.0} for one big damaged mesh)",
            m.face_count() / torus.face_count(),
            m.face_count(),
            per(*ms, m),
            per(damaged_ms, &flipped)
        );
    }
    for (m, strict, ms) in &fans {
        eprintln!(
            "fan ({} faces, valence {}): strict intact {strict:.1} ms, partial with a flip {ms:.1} ms ({:.0} ns/face)",
            m.face_count(),
            m.face_count() / 4,
            per(*ms, m)
        );
    }
    let growth = |small: f64, large: f64| large / small.max(0.05);
    let tori_growth = growth(many[0].1, many[2].1);
    let fan_growth = growth(fans[0].2, fans[2].2);
    eprintln!(
        "time x4 input: tori x{tori_growth:.1}, fans x{fan_growth:.1} (linear 4, quadratic 16)"
    );
    // Loose bounds (a shared machine): the partial path on an intact mesh is
    // the strict one; a damaged component costs ten to twenty strict passes
    // (masks, fan holonomies, block clusters, peeling; the strict labelling
    // became a single union-find pass in issue 14's second round, which
    // raised the ratio from about 10 to about 18 at the same ns per face),
    // never a quadratic term: four times the input costs at most about four
    // times the time.
    assert!(intact_ms <= 1.5 * strict_ms + 5.0);
    assert!(damaged_ms <= 30.0 * strict_ms + 20.0);
    assert!(per(many[2].1, &many[2].0) <= 6.0 * per(damaged_ms, &flipped) + 200.0);
    assert!(per(fans[2].2, &fans[2].0) <= 6.0 * per(damaged_ms, &flipped) + 200.0);
    assert!(tori_growth <= 9.0, "tori: x{tori_growth:.1} for x4 input");
    assert!(fan_growth <= 9.0, "fans: x{fan_growth:.1} for x4 input");
}
