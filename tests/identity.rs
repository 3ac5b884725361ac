//! One seal, one identity (issue 12): collages, whole parts, the payload and
//! what they cost, with fixed keys, identities and seeds.
//!
//! `cargo test --release --test identity -- --nocapture` prints the figures of
//! the default subset (generated meshes, a few trials). The full sweep (every
//! shared mesh that carries a payload, 100 content-preserving trials each) is
//! ignored by default:
//!
//! `cargo test --release --test identity -- --ignored --nocapture`

mod common;
use common::*;
use meshseal::*;
use std::time::Instant;

fn keys() -> KeySet {
    KeySet::from_secret([0x1d; 32])
}

fn seal_as(mesh: &Mesh, id: u64, payload: &[u8]) -> (Mesh, SealStats) {
    let mut m = mesh.clone();
    let opts = SealOptions {
        payload: payload.to_vec(),
        identity: Some(id),
    };
    let s = seal_with(&mut m, &keys(), &Params::default(), &opts).unwrap();
    (m, s)
}

fn check(mesh: &Mesh) -> Report {
    verify(mesh, &keys(), &Params::default()).unwrap()
}

/// A fixed 256-byte payload.
fn payload_256() -> Vec<u8> {
    (0..256u32)
        .map(|i| (i.wrapping_mul(37) ^ 0x5a) as u8)
        .collect()
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn centroid(m: &Mesh) -> [f64; 3] {
    let mut c = [0.0; 3];
    for p in m.positions() {
        for k in 0..3 {
            c[k] += p[k];
        }
    }
    c.map(|x| x / m.vertex_count() as f64)
}

/// The odd vertices of a mesh (one per coarse edge).
fn odd_vertices(m: &Mesh) -> Vec<u32> {
    decompose(m).unwrap().edges.iter().map(|e| e.odd).collect()
}

/// `a` with the vertices where `take` holds copied from `b` (same connectivity).
fn paste(a: &Mesh, b: &Mesh, take: &[bool]) -> Mesh {
    let pos = (0..a.vertex_count())
        .map(|v| {
            if take[v] {
                b.positions()[v]
            } else {
                a.positions()[v]
            }
        })
        .collect();
    let mut m = a.clone();
    m.set_positions(pos, Precision::F32).unwrap();
    m
}

/// A local edit: vertices within `radius` of `c` pushed away from the
/// centroid by up to 5% of their distance (a smooth bump).
fn bump(m: &Mesh, c: [f64; 3], radius: f64) -> Vec<[f64; 3]> {
    let o = centroid(m);
    m.positions()
        .iter()
        .map(|&q| {
            let d = dist(q, c);
            let f = if d < radius {
                1.0 + 0.05 * (1.0 - d / radius).powi(2)
            } else {
                1.0
            };
            [0, 1, 2].map(|k| o[k] + (q[k] - o[k]) * f)
        })
        .collect()
}

struct Collage {
    authentic: bool,
    /// The pasted seal's identity is named in the provenance.
    foreign_named: bool,
    /// Odd vertices of the pasted part, how many of them are flagged invalid,
    /// and how many are undecidable (neither is accepted: the verdict fails
    /// closed; the map shows them in the third colour).
    odd: usize,
    flagged: usize,
    undecidable: usize,
    /// Odd vertices of edges with no defining vertex in the pasted part (away
    /// from the seam), and how many of them are flagged invalid.
    outside_flagged: usize,
    outside: usize,
    identity_kept: bool,
    report: Report,
}

fn collage_figures(mesh: &Mesh, a_id: u64, b_id: u64, take: &[bool]) -> Collage {
    let r = check(mesh);
    let (mut odd, mut flagged, mut undecidable, mut outside, mut outside_flagged) = (0, 0, 0, 0, 0);
    for (e, s) in r.edges.iter().zip(&r.edge_state) {
        if take[e.odd as usize] {
            odd += 1;
            flagged += (*s == EdgeState::Invalid) as usize;
            undecidable += (*s == EdgeState::Undecidable) as usize;
        } else if [e.a, e.b]
            .into_iter()
            .chain(e.opp.into_iter().filter(|&o| o != u32::MAX))
            .all(|v| !take[v as usize])
        {
            outside += 1;
            outside_flagged += (*s == EdgeState::Invalid) as usize;
        }
    }
    Collage {
        authentic: r.authentic,
        foreign_named: r.provenance.iter().any(|p| p.identity == b_id),
        odd,
        flagged,
        undecidable,
        outside,
        outside_flagged,
        identity_kept: r.identity == Some(a_id),
        report: r,
    }
}

fn print_collage(label: &str, c: &Collage) {
    eprintln!(
        "{label}: authentic {}; identity of a kept {}; pasted odd vertices flagged {}/{} ({:.1}%), \
         undecidable {}, still valid {}; odd vertices away from it flagged {}/{}; identities seen {:?}",
        c.authentic,
        c.identity_kept,
        c.flagged,
        c.odd,
        100.0 * c.flagged as f64 / c.odd.max(1) as f64,
        c.undecidable,
        c.odd - c.flagged - c.undecidable,
        c.outside_flagged,
        c.outside,
        c.report
            .provenance
            .iter()
            .map(|p| format!("{:016x}: {} edges", p.identity, p.edges))
            .collect::<Vec<_>>()
    );
}

/// Version mixing (SECURITY.md): b = a plus two local edits, both sealed with
/// one key (fresh identities); b's second edit pasted into a.
fn version_mixing(label: &str, a0: &Mesh, payload: &[u8]) -> Collage {
    let diag = a0.diagonal();
    let c1 = a0.positions()[0];
    let c2 = *a0
        .positions()
        .iter()
        .max_by(|p, q| dist(**p, c1).total_cmp(&dist(**q, c1)))
        .unwrap();
    let radius = 0.12 * diag;
    let mut b0 = a0.clone();
    b0.set_positions(bump(a0, c1, radius), Precision::F64)
        .unwrap();
    let edited = bump(&b0, c2, radius);
    b0.set_positions(edited, Precision::F64).unwrap();
    let (a, _) = seal_as(a0, 0xa11c_e000_0000_0001, payload);
    let (b, _) = seal_as(&b0, 0xb0b0_0000_0000_0002, payload);
    let take: Vec<bool> = a0
        .positions()
        .iter()
        .map(|&q| dist(q, c2) < 2.0 * radius)
        .collect();
    let c = collage_figures(
        &paste(&a, &b, &take),
        0xa11c_e000_0000_0001,
        0xb0b0_0000_0000_0002,
        &take,
    );
    print_collage(&format!("{label}: version mixing"), &c);
    c
}

/// Two different meshes of one connectivity sealed with one key, a patch of
/// `share` of b's vertices pasted over a.
fn two_meshes(label: &str, a0: &Mesh, b0: &Mesh, share: f64, payload: &[u8]) -> Collage {
    let (a, _) = seal_as(a0, 0xa11c_e000_0000_0003, payload);
    let (b, _) = seal_as(b0, 0xb0b0_0000_0000_0004, payload);
    let mut take = vec![false; a0.vertex_count()];
    for v in patch(a0, share, 5) {
        take[v as usize] = true;
    }
    let c = collage_figures(
        &paste(&a, &b, &take),
        0xa11c_e000_0000_0003,
        0xb0b0_0000_0000_0004,
        &take,
    );
    print_collage(
        &format!("{label}: two meshes, {:.0}% of b", share * 100.0),
        &c,
    );
    c
}

/// A different mesh of the same connectivity: a smooth deformation of `m`.
fn deformed(m: &Mesh) -> Mesh {
    let diag = m.diagonal();
    let o = centroid(m);
    let pos = m
        .positions()
        .iter()
        .map(|&q| {
            let w = (3.0 * (q[0] - o[0]) / diag).sin() * (2.0 * (q[1] - o[1]) / diag).cos();
            [q[0] * (1.0 + 0.02 * w), q[1], q[2] + 0.01 * diag * w]
        })
        .collect();
    let mut d = m.clone();
    d.set_positions(pos, Precision::F64).unwrap();
    d
}

fn assert_collage(label: &str, c: &Collage, share: f64) {
    assert!(!c.authentic, "{label}: a collage verified authentic");
    assert!(c.identity_kept, "{label}: the majority's identity was lost");
    assert!(
        c.foreign_named,
        "{label}: the pasted seal is not in the provenance"
    );
    // Not accepted: flagged invalid or undecidable.
    let got = (c.flagged + c.undecidable) as f64 / c.odd.max(1) as f64;
    assert!(
        got >= share,
        "{label}: {:.1}% of the pasted odd vertices flagged or undecidable (< {:.0}%)",
        100.0 * got,
        100.0 * share
    );
}

fn mixing_and_two_meshes(meshes: &[(String, Mesh)]) {
    for (name, m) in meshes {
        for payload in [vec![], payload_256()] {
            let label = format!("{name} (payload {} B)", payload.len());
            let c = version_mixing(&label, m, &payload);
            assert_collage(&format!("{label} version mixing"), &c, 0.95);
            let c = two_meshes(&label, m, &deformed(m), 0.3, &payload);
            assert_collage(&format!("{label} two meshes"), &c, 0.98);
        }
    }
}

#[test]
fn collages_are_tampered_and_the_pasted_part_is_flagged() {
    let t = Instant::now();
    let meshes = vec![("icosphere(5)".to_string(), shapes::icosphere(5, 0.05, 1))];
    mixing_and_two_meshes(&meshes);
    eprintln!("collages: {:.1} s", t.elapsed().as_secs_f64());
}

#[test]
#[ignore = "full sweep: every shared mesh that carries a payload (~8 min)"]
fn collages_on_every_shared_mesh() {
    let t = Instant::now();
    let mut meshes = payload_meshes();
    meshes.retain(|(n, _)| !n.starts_with("icosphere"));
    mixing_and_two_meshes(&meshes);
    eprintln!(
        "collages, every shared mesh: {:.1} s",
        t.elapsed().as_secs_f64()
    );
}

/// The shared meshes that carry a 256-byte payload (the others are too small
/// or too symmetric: their seal is anonymous), and a generated icosphere.
fn payload_meshes() -> Vec<(String, Mesh)> {
    let mut out = vec![("icosphere(5)".to_string(), shapes::icosphere(5, 0.05, 1))];
    for (name, m) in shared_meshes() {
        let mut s = m.clone();
        match seal_with_payload(&mut s, &keys(), &Params::default(), &payload_256()) {
            Ok(_) => out.push((name, m)),
            Err(e) => eprintln!("{name}: no payload ({e})"),
        }
    }
    out
}

// --- whole parts --------------------------------------------------------

fn translated(m: &Mesh, t: [f64; 3]) -> Mesh {
    let pos = m
        .positions()
        .iter()
        .map(|p| [p[0] + t[0], p[1] + t[1], p[2] + t[2]])
        .collect();
    let mut out = m.clone();
    out.set_positions(pos, Precision::F64).unwrap();
    out
}

/// `m` without the vertices (and faces) of `drop`, re-indexed.
fn without(m: &Mesh, drop: &dyn Fn(u32) -> bool) -> Mesh {
    let mut map = vec![u32::MAX; m.vertex_count()];
    let mut pos = Vec::new();
    for v in 0..m.vertex_count() as u32 {
        if !drop(v) {
            map[v as usize] = pos.len() as u32;
            pos.push(m.positions()[v as usize]);
        }
    }
    let tris = m
        .triangles()
        .iter()
        .filter(|t| t.iter().all(|&v| !drop(v)))
        .map(|t| t.map(|v| map[v as usize]))
        .collect();
    Mesh::new(pos, tris, m.precision()).unwrap()
}

/// The vertices of `m` from `start` to `start + n` copied (with their faces)
/// and moved by `t`, appended as a new component.
fn with_copy(m: &Mesh, start: u32, n: u32, t: [f64; 3]) -> Mesh {
    let mut pos = m.positions().to_vec();
    let base = pos.len() as u32;
    for v in start..start + n {
        let p = m.positions()[v as usize];
        pos.push([p[0] + t[0], p[1] + t[1], p[2] + t[2]]);
    }
    let mut tris = m.triangles().to_vec();
    for t in m.triangles() {
        if t.iter().all(|&v| v >= start && v < start + n) {
            tris.push(t.map(|v| v - start + base));
        }
    }
    Mesh::new(pos, tris, Precision::F64).unwrap()
}

#[test]
fn deleted_duplicated_and_added_parts_are_named() {
    let t = Instant::now();
    let a = shapes::icosphere(4, 0.05, 1);
    let b = translated(&shapes::icosphere(3, 0.05, 2), [3.0, 0.0, 0.0]);
    let c = translated(&shapes::icosphere(3, 0.05, 3), [0.0, 3.0, 0.0]);
    let whole = shapes::union(&shapes::union(&a, &b, [0.0; 3]), &c, [0.0; 3]);
    let (sealed, _) = seal_as(&whole, 0x5ea1_0000_0000_0005, &[]);
    let r = check(&sealed);
    assert!(r.authentic, "the sealed three-part mesh verifies");
    assert_eq!(r.sealed.unwrap().components, 3);
    // The parts' area shares survive content-preserving copies (reordered,
    // rotated, scaled, moved within the budget, stored as float32).
    for seed in 0..8 {
        let copy = common::anywhere::content_copy(
            &sealed,
            seed,
            Params::default().translation_budget,
            Precision::F32,
        );
        let r = check(&copy);
        assert!(
            r.authentic,
            "copy {seed} of the three-part mesh: {:?} {:?}",
            r.verdict, r.structure_changes
        );
    }
    let (na, nb, nc) = (
        a.vertex_count() as u32,
        b.vertex_count() as u32,
        c.vertex_count() as u32,
    );
    // A part sealed elsewhere under the same key (its own identity). A
    // 642-vertex part may get an anonymous seal (fewer than three distinct
    // carriers for a header chunk), which carries no identity to name: the
    // part is a 2562-vertex sphere.
    let d0 = translated(&shapes::icosphere(4, 0.05, 4), [0.0, 0.0, -3.0]);
    let (d, _) = seal_as(&d0, 0xd000_0000_0000_0006, &[]);
    eprintln!(
        "cell level of the three parts {}, of the part sealed elsewhere {}",
        r.sealed.unwrap().level,
        check(&d).sealed.unwrap().level
    );
    let cases: Vec<(&str, Mesh, StructureChange)> = vec![
        (
            "delete the third part",
            without(&sealed, &|v| v >= na + nb),
            StructureChange::ComponentsRemoved,
        ),
        (
            "delete the first part (re-indexed)",
            without(&sealed, &|v| v < na),
            StructureChange::ComponentsRemoved,
        ),
        (
            "duplicate the second part in place",
            with_copy(&sealed, na, nb, [0.0; 3]),
            StructureChange::ComponentsDuplicated,
        ),
        (
            "duplicate the second part, moved 3 units",
            with_copy(&sealed, na, nb, [0.0, 0.0, 3.0]),
            StructureChange::ComponentsDuplicated,
        ),
        (
            "add a part sealed elsewhere with the same key",
            shapes::union(&sealed, &d, [0.0; 3]),
            StructureChange::ComponentsAdded,
        ),
        (
            "add an unsealed part",
            shapes::union(&sealed, &d0, [0.0; 3]),
            StructureChange::ComponentsAdded,
        ),
        (
            "delete the first part, duplicate the second",
            with_copy(&without(&sealed, &|v| v < na), 0, nb, [0.0, 0.0, 3.0]),
            StructureChange::EdgesChanged,
        ),
    ];
    for (label, m, want) in cases {
        let r = check(&m);
        eprintln!(
            "{label}: verdict {:?}; changes {:?}; invalid edges {}; provenance {:?}; reason {:?}",
            r.verdict,
            r.structure_changes,
            r.invalid_edge_count(),
            r.provenance
                .iter()
                .map(|p| format!("{:016x}: {}", p.identity, p.edges))
                .collect::<Vec<_>>(),
            r.reason
        );
        assert!(!r.authentic, "{label}: authentic");
        assert_eq!(r.identity, Some(0x5ea1_0000_0000_0005), "{label}");
        if label.contains("sealed elsewhere") {
            let other = r
                .provenance
                .iter()
                .find(|p| p.identity == 0xd000_0000_0000_0006);
            assert!(
                other.is_some_and(|p| p.edges * 10 >= 9 * odd_vertices(&d).len()),
                "{label}: provenance {:?}",
                r.provenance
            );
        }
        assert!(
            r.structure_changes.contains(&want),
            "{label}: {:?} does not name {want:?}",
            r.structure_changes
        );
    }
    // Deleting a part and duplicating another of the same size keeps the
    // counts; the parts' shares of the coarse area tell them apart (the two
    // small spheres differ only in their noise).
    assert_eq!(nb, nc, "the case needs two parts of one size");
    let m = with_copy(
        &without(&sealed, &|v| v >= na + nb),
        na,
        nb,
        [0.0, 3.0, 0.0],
    );
    let r = check(&m);
    eprintln!(
        "delete the third part, duplicate the second (same size): verdict {:?}, changes {:?}",
        r.verdict, r.structure_changes
    );
    assert!(!r.authentic, "same-size replacement authentic");
    assert!(
        r.structure_changes
            .contains(&StructureChange::ComponentsReplaced),
        "same-size replacement: {:?}",
        r.structure_changes
    );
    let _ = nc;
    eprintln!("parts: {:.1} s", t.elapsed().as_secs_f64());
}

// --- payload and identity through content-preserving operations ----------

/// `trials` content-preserving copies (similarity within the translation
/// budget, scale 0.01..100, float32, vertex and face shuffles): identity and
/// payload must come back bit-exact, and the copy must verify authentic.
fn content_preserving(name: &str, m: &Mesh, trials: u64) {
    let id = 0xc0de_0000_0000_0007;
    let payload = payload_256();
    let (sealed, _) = seal_as(m, id, &payload);
    let budget = Params::default().translation_budget;
    let mut exact = 0;
    for t in 0..trials {
        let moved = random_similarity(&sealed, 100 + t, 0.01, 100.0, budget, Precision::F32);
        let (copy, _) = shuffle(&moved, 200 + t);
        let r = check(&copy);
        let ok = r.authentic && r.identity == Some(id) && r.payload.as_deref() == Some(&payload);
        assert!(
            ok,
            "{name} trial {t}: verdict {:?}, identity {:?}, payload {}, reason {:?}",
            r.verdict,
            r.identity,
            if r.payload_damaged { "damaged" } else { "?" },
            r.reason
        );
        exact += ok as usize;
    }
    eprintln!("{name}: identity and 256-byte payload exact and authentic in {exact}/{trials} content-preserving trials");
}

/// Patch noise over `share` of the vertices (amplitude 1e-3 of the diagonal):
/// the identity and payload exact (`must` is true), or at least never wrong.
fn damaged(name: &str, m: &Mesh, share: f64, seeds: u64, must: bool) -> (usize, usize) {
    let id = 0xc0de_0000_0000_0008;
    let payload = payload_256();
    let (sealed, _) = seal_as(m, id, &payload);
    let amp = 1e-3 * sealed.diagonal();
    let (mut exact, mut refused) = (0, 0);
    for s in 0..seeds {
        let verts = patch(&sealed, share, 300 + s);
        let r = check(&noise(&sealed, &verts, amp, 400 + s, Precision::F32));
        assert!(!r.authentic, "{name}: {share} patch noise authentic");
        assert!(
            r.identity.is_none() || r.identity == Some(id),
            "{name}: a wrong identity {:?}",
            r.identity
        );
        match &r.payload {
            Some(p) => {
                assert_eq!(p, &payload, "{name}: a wrong payload at {share}");
                assert!(!r.payload_damaged);
                exact += 1;
            }
            None => {
                assert!(
                    r.payload_damaged || r.identity.is_none(),
                    "{name}: payload missing but not reported damaged"
                );
                refused += 1;
            }
        }
        if must {
            assert_eq!(r.identity, Some(id), "{name}: identity lost at {share}");
            assert!(r.payload.is_some(), "{name}: payload lost at {share}");
        }
    }
    eprintln!(
        "{name}: patch noise over {:.0}% of the vertices, {seeds} seeds: payload exact {exact}, reported not recovered {refused}, wrong 0",
        share * 100.0
    );
    (exact, refused)
}

fn payload_sweep(meshes: &[(String, Mesh)], trials: u64, seeds: u64) {
    for (name, m) in meshes {
        content_preserving(name, m, trials);
        damaged(name, m, 0.01, seeds, true);
        damaged(name, m, 0.10, seeds, true);
        damaged(name, m, 0.30, seeds, false);
    }
}

#[test]
fn identity_and_payload_survive_content_preserving_operations_and_damage() {
    let t = Instant::now();
    let meshes = vec![("icosphere(5)".to_string(), shapes::icosphere(5, 0.05, 1))];
    payload_sweep(&meshes, 4, 2);
    eprintln!("payload: {:.1} s", t.elapsed().as_secs_f64());
}

#[test]
#[ignore = "full sweep: 100 trials on every shared mesh that carries a payload (~16 min)"]
fn identity_and_payload_on_every_shared_mesh() {
    let t = Instant::now();
    payload_sweep(&payload_meshes(), 100, 10);
    eprintln!(
        "payload, every shared mesh: {:.1} s",
        t.elapsed().as_secs_f64()
    );
}

// --- what the identity and the payload cost ------------------------------

/// Share of the odd vertices of `verts`' coarse edges flagged invalid, after
/// patch noise of amplitude `amp` (over the diagonal) on 1% of the vertices.
fn detection(sealed: &Mesh, amp: f64, seeds: u64) -> f64 {
    let odd: Vec<u32> = odd_vertices(sealed);
    let mut is_odd = vec![false; sealed.vertex_count()];
    for v in odd {
        is_odd[v as usize] = true;
    }
    let (mut n, mut hit) = (0, 0);
    for s in 0..seeds {
        let verts: Vec<u32> = patch(sealed, 0.01, 500 + s)
            .into_iter()
            .filter(|&v| is_odd[v as usize])
            .collect();
        let m = noise(
            sealed,
            &verts,
            amp * sealed.diagonal(),
            600 + s,
            Precision::F32,
        );
        let r = check(&m);
        n += verts.len();
        hit += verts
            .iter()
            .filter(|&&v| r.vertex_state[v as usize] == EdgeState::Invalid)
            .count();
    }
    hit as f64 / n.max(1) as f64
}

fn cost(meshes: &[(String, Mesh)], seeds: u64) {
    for (name, m) in meshes {
        let (plain, sp) = seal_as(m, 0xc057_0000_0000_0009, &[]);
        let (with, sw) = seal_as(m, 0xc057_0000_0000_0009, &payload_256());
        let growth = sw.rms_displacement / sp.rms_displacement - 1.0;
        eprintln!(
            "{name}: RMS displacement {:.3e} without payload, {:.3e} with 256 bytes ({:+.1}%); max {:.3e} / {:.3e}; \
             header on {} of {} edges, payload on {}",
            sp.rms_displacement,
            sw.rms_displacement,
            100.0 * growth,
            sp.max_displacement,
            sw.max_displacement,
            sw.header_edges,
            sw.edges_sealed,
            sw.payload_edges
        );
        assert!(
            growth <= 0.20,
            "{name}: the payload grows RMS by {growth:.3}"
        );
        assert_eq!(sp.payload_edges, 0);
        assert_eq!(sw.header_edges + sw.payload_edges, sw.edges_sealed);
        for amp in [1e-4, 1e-5] {
            let (dp, dw) = (detection(&plain, amp, seeds), detection(&with, amp, seeds));
            eprintln!(
                "{name}: patch noise {amp:.0e}: {:.1}% of the moved odd vertices flagged without payload, {:.1}% with",
                100.0 * dp,
                100.0 * dw
            );
            assert!(
                (dp - dw).abs() <= 0.03,
                "{name}: detection at {amp:.0e} changes with the payload ({dp:.3} vs {dw:.3})"
            );
        }
    }
}

#[test]
fn the_payload_costs_no_distortion_and_no_detection() {
    let t = Instant::now();
    let meshes = vec![("icosphere(5)".to_string(), shapes::icosphere(5, 0.05, 1))];
    cost(&meshes, 2);
    eprintln!("cost: {:.1} s", t.elapsed().as_secs_f64());
}

#[test]
#[ignore = "full sweep: every shared mesh that carries a payload (~7 min)"]
fn the_payload_costs_on_every_shared_mesh() {
    let t = Instant::now();
    cost(&payload_meshes(), 10);
    eprintln!(
        "cost, every shared mesh: {:.1} s",
        t.elapsed().as_secs_f64()
    );
}
