//! Issue 13 at the verification level: a sealed mesh whose connectivity was
//! changed (a flipped edge, a deleted face, a hole, a remeshed patch, a patch
//! stitched in from another mesh) gets a Tampered report, never an error, with
//! a region around the change that says why; a wrong key and a wrong preset
//! are named in the report, a correct key never is.
//!
//! Two generated meshes and every shared mesh but the three largest are
//! sealed once (default parameters, a fixed identity) and attacked with one
//! seed per case; the ignored sweep (see its doc) runs every case on every
//! mesh, the three largest too, over six seeds (the decomposition-level
//! sweep is tests/partial.rs). About 20 s in --release. Figures per
//! mesh and case are printed: the share of the changed vertices flagged, and
//! the flagged vertices beyond 2 fine rings of the change, split into those the
//! subdivision structure cannot explain (damage regions) and those judged.

mod common;
use common::attacks::*;
use common::*;
use meshseal::{
    seal, seal_with, shapes, verify, EdgeState, KeySet, Mesh, Params, Precision, Primitives,
    Report, SealOptions, SettingsMismatch, Verdict,
};
use std::sync::OnceLock;

const KEY: &str = "6d657368736561742069737375652031332c2061206669786564207465737420";
const OTHER_KEY: &str = "ffeeddccbbaa99887766554433221100ffeeddccbbaa99887766554433221100";

fn keys() -> KeySet {
    KeySet::from_hex(KEY).unwrap()
}

/// How many of the largest shared meshes only the ignored sweep attacks (they
/// are three quarters of the vertices, and of the time).
const LARGEST_IN_SWEEP_ONLY: usize = 3;

type Named = (String, Mesh);

/// Seal each mesh with the default parameters and a fixed identity.
fn seal_each(mut all: Vec<Named>, what: &str) -> Vec<Named> {
    let t = std::time::Instant::now();
    let options = SealOptions {
        identity: Some(0x1313_1313_1313_1313),
        ..SealOptions::default()
    };
    for (name, m) in all.iter_mut() {
        let s = seal_with(m, &keys(), &Params::default(), &options).unwrap();
        if s.anonymous {
            eprintln!("{name}: anonymous seal (too small or too symmetric for an identity)");
        }
    }
    eprintln!(
        "sealed {} {what} meshes in {:.1} s",
        all.len(),
        t.elapsed().as_secs_f64()
    );
    all
}

/// The two generated meshes and every shared mesh but the largest
/// [`LARGEST_IN_SWEEP_ONLY`], each sealed once (shared by the tests).
fn sealed() -> &'static [Named] {
    static SEALED: OnceLock<Vec<Named>> = OnceLock::new();
    SEALED.get_or_init(|| {
        let files = shared_mesh_files();
        let cut = files.len().saturating_sub(LARGEST_IN_SWEEP_ONLY);
        let mut all: Vec<Named> = vec![
            ("icosphere 4".into(), shapes::icosphere(4, 0.05, 13)),
            ("torus".into(), shapes::torus(10, 6, 3, 0.05, 15, true)),
        ];
        all.extend(files[..cut].iter().map(|p| named_off(p)));
        seal_each(all, "generated and smaller shared")
    })
}

/// The largest [`LARGEST_IN_SWEEP_ONLY`] shared meshes, sealed once (the
/// ignored sweep only).
fn sealed_largest() -> &'static [Named] {
    static SEALED: OnceLock<Vec<Named>> = OnceLock::new();
    SEALED.get_or_init(|| {
        let files = shared_mesh_files();
        let cut = files.len().saturating_sub(LARGEST_IN_SWEEP_ONLY);
        seal_each(
            files[cut..].iter().map(|p| named_off(p)).collect(),
            "largest shared",
        )
    })
}

/// The meshes of the default tests.
fn default_meshes() -> Vec<&'static Named> {
    sealed().iter().collect()
}

/// Every mesh: the default ones and the largest shared ones.
fn every_mesh() -> Vec<&'static Named> {
    sealed().iter().chain(sealed_largest()).collect()
}

fn flagged(r: &Report) -> Vec<bool> {
    r.vertex_state
        .iter()
        .map(|&s| s != EdgeState::Valid)
        .collect()
}

/// Vertices in a region that carries a connectivity reason.
fn in_damage_region(r: &Report) -> Vec<bool> {
    let mut out = vec![false; r.vertex_count()];
    for g in r.regions.iter().filter(|g| g.damage.is_some()) {
        for &v in &g.vertices {
            out[v as usize] = true;
        }
    }
    out
}

struct Figures {
    changed: usize,
    covered: usize,
    flagged: usize,
    /// Flagged beyond 2 rings, in a damage region (structure not recovered).
    beyond_unrecovered: usize,
    /// Flagged beyond 2 rings where the structure was recovered (judged edges).
    beyond_judged: usize,
    max_ring: u32,
}

fn figures(at: &Attack, r: &Report) -> Figures {
    let f = flagged(r);
    let damage = in_damage_region(r);
    let dist = ring_distance(&at.mesh, &at.changed);
    let beyond = |d: bool| {
        (0..f.len())
            .filter(|&v| f[v] && dist[v] > 2 && damage[v] == d)
            .count()
    };
    Figures {
        changed: at.changed.len(),
        covered: at.changed.iter().filter(|&&v| f[v as usize]).count(),
        flagged: f.iter().filter(|&&x| x).count(),
        beyond_unrecovered: beyond(true),
        beyond_judged: beyond(false),
        max_ring: (0..f.len())
            .filter(|&v| f[v])
            .map(|v| dist[v])
            .max()
            .unwrap_or(0),
    }
}

/// One case on every mesh: Tampered, the change covered (each trial at least
/// `min_cover`, all together 95%), a region with a reason at the change, no
/// wrong key or settings named, and nothing flagged beyond 2 rings outside
/// the damage regions (those are printed).
fn run_case(
    case: &str,
    meshes: &[&Named],
    seeds: &[u64],
    attack: impl Fn(&Mesh, u64) -> Attack,
    min_cover: f64,
) {
    let t = std::time::Instant::now();
    let mut failures = Vec::new();
    let (mut covered, mut changed, mut beyond_u, mut beyond_j, mut flagged_all) = (0, 0, 0, 0, 0);
    for (name, mesh) in meshes.iter().copied() {
        for &seed in seeds {
            let at = attack(mesh, seed);
            let r = match verify(&at.mesh, &keys(), &Params::default()) {
                Ok(r) => r,
                Err(e) => {
                    failures.push(format!("{name} {case}: an error, not a report: {e}"));
                    continue;
                }
            };
            let f = figures(&at, &r);
            let share = f.covered as f64 / f.changed.max(1) as f64;
            let reasons: Vec<String> = {
                let mut v: Vec<String> = r
                    .regions
                    .iter()
                    .filter_map(|g| g.damage.map(|d| format!("{d:?}")))
                    .collect();
                v.sort();
                v.dedup();
                v
            };
            eprintln!(
            "{name:>32} {case:<12} seed {seed} {:?} changed {:>4} flagged {:>4} ({:>5.1}%) all flagged {:>5} max ring {:>2} beyond 2 rings: {:>3} unrecovered, {:>3} judged; regions {} [{}]",
            r.verdict,
            f.changed,
            f.covered,
            100.0 * share,
            f.flagged,
            f.max_ring,
            f.beyond_unrecovered,
            f.beyond_judged,
            r.regions.len(),
            reasons.join(",")
        );
            covered += f.covered;
            changed += f.changed;
            beyond_u += f.beyond_unrecovered;
            beyond_j += f.beyond_judged;
            flagged_all += f.flagged;
            if r.verdict != Verdict::Tampered {
                failures.push(format!("{name} {case}: {:?}", r.verdict));
            }
            if share < min_cover {
                failures.push(format!(
                    "{name} {case}: {} of {} changed vertices flagged",
                    f.covered, f.changed
                ));
            }
            let damage = in_damage_region(&r);
            if !at.changed.iter().any(|&v| damage[v as usize]) {
                failures.push(format!(
                    "{name} {case}: no region with a reason at the change"
                ));
            }
            if r.likely_wrong_key || r.settings_mismatch.is_some() {
                failures.push(format!(
                    "{name} {case}: the right key and settings named as wrong: {:?}",
                    r.reason
                ));
            }
            if f.beyond_judged > 0 {
                let dist = ring_distance(&at.mesh, &at.changed);
                let damage = in_damage_region(&r);
                let far: Vec<(u32, u32, EdgeState)> = (0..r.vertex_count())
                    .filter(|&v| r.vertex_state[v] != EdgeState::Valid && dist[v] > 2 && !damage[v])
                    .map(|v| (v as u32, dist[v], r.vertex_state[v]))
                    .collect();
                failures.push(format!(
                "{name} {case} {seed}: {} judged vertices flagged beyond 2 rings (vertex, ring, state): {far:?}; {:?}",
                f.beyond_judged, r.reason
            ));
            }
        }
    }
    let share = covered as f64 / changed.max(1) as f64;
    eprintln!(
        "{case}: {covered} of {changed} changed vertices flagged ({:.1}%); of {flagged_all} flagged, beyond 2 rings {beyond_u} unrecovered and {beyond_j} judged; {:.1} s",
        100.0 * share,
        t.elapsed().as_secs_f64()
    );
    if share < 0.95 {
        failures.push(format!("{case}: {:.1}% flagged overall", 100.0 * share));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_flipped_edge_is_tampered_and_located() {
    run_case("flip", &default_meshes(), &[1], flip, 1.0);
}

#[test]
fn a_deleted_face_is_tampered_and_located() {
    run_case("delete face", &default_meshes(), &[1], delete_face, 1.0);
}

#[test]
fn a_hole_is_tampered_and_located() {
    run_case("hole", &default_meshes(), &[1], |m, s| hole(m, 3, s), 0.8);
}

/// Foreign patches of five rings stitched in, on every seed of the sweep: a
/// patch with irregular vertices of its own can be a bridge of consistent
/// blocks from the sealed labeling to the wrong ones (seed 3 on
/// wtt_dragon_32000 and elephant_holes_butterfly_22k made the whole mesh
/// one damage region, and the right key was named as wrong, before the
/// partial labeler eroded clusters that join two labelings).
#[test]
fn large_stitched_patches_stay_local() {
    let other = shapes::icosphere(4, 0.05, 99);
    let seeds: Vec<u64> = (0..6).collect();
    // A patch of five rings holds 100-130 vertices: most of wtt_torus_192
    // (then even the right key reads too little to tell it) and a fifth of
    // wtt_cut_ico_645; the sweep stitches smaller patches into those.
    let meshes: Vec<&Named> = default_meshes()
        .into_iter()
        .filter(|(_, m)| m.vertex_count() >= 2000)
        .collect();
    run_case(
        "stitch of 5 rings",
        &meshes,
        &seeds,
        |m, s| stitch(m, &other, 5, s),
        0.8,
    );
}

/// A small hole in a regular region (every vertex of valence 6: a torus)
/// can leave a rim that a wrong labeling takes for a coarse boundary, the
/// only labeling that explains every face. The verifier then read no seal:
/// it named the right key as wrong, did not locate the hole, and on the
/// 768-vertex torus said indeterminate instead of tampered (holes of two
/// rings, seeds 0-4 on the regular tori, before the labelings that explain
/// most of a bordered component were judged too). A remeshed patch of five
/// rings on a 192-vertex torus left a wrong labeling explaining the most,
/// with less than half of the torus explained, and the right key was named
/// as wrong too (the ignored sweep, seed 3).
#[test]
fn small_holes_and_large_remeshes_of_a_regular_torus_are_located_with_the_right_key() {
    // Regular tori of 192 and 768 vertices (48 coarse, one and two levels),
    // and the test meshes' tori (the generated one is skewed: irregular).
    let regular = seal_each(
        vec![
            (
                "regular torus 192".into(),
                shapes::torus(8, 6, 1, 0.05, 3, false),
            ),
            (
                "regular torus 768".into(),
                shapes::torus(8, 6, 2, 0.05, 5, false),
            ),
        ],
        "regular tori",
    );
    let tori: Vec<&Named> = regular
        .iter()
        .chain(sealed().iter().filter(|(name, _)| name.contains("torus")))
        .collect();
    type Case = fn(&Mesh, u64) -> Attack;
    let cases: [(&str, Case); 2] = [
        ("hole of 2 rings", |m, s| hole(m, 2, s)),
        ("remeshed patch of 2-5 rings", |m, s| {
            remesh(m, 2 + (s % 4) as usize, s)
        }),
    ];
    let mut failures = Vec::new();
    let mut trials = 0;
    for (name, mesh) in tori {
        for (case, attack) in cases {
            for seed in 0..6 {
                let at = attack(mesh, seed);
                let r = verify(&at.mesh, &keys(), &Params::default()).unwrap();
                let f = figures(&at, &r);
                let damage = in_damage_region(&r);
                let at_damage = at.changed.iter().any(|&v| damage[v as usize]);
                eprintln!(
                    "{name}, {case}, seed {seed}: {:?}, {} of {} changed vertices flagged, damage region at the change: {at_damage}, wrong key named: {}",
                    r.verdict, f.covered, f.changed, r.likely_wrong_key
                );
                // Where a hole follows coarse edges its rim is a coarse
                // boundary of the sealed labeling: no structural damage, the
                // rim's edges are invalid instead (every rim vertex flagged).
                if r.verdict != Verdict::Tampered
                    || r.likely_wrong_key
                    || r.settings_mismatch.is_some()
                    || !(at_damage || f.covered == f.changed)
                    || (f.covered as f64) < 0.8 * f.changed as f64
                {
                    failures.push(format!("{name}, {case}, seed {seed}: {:?}", r.reason));
                }
                trials += 1;
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {trials}:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// The keyless attacker's use of the second look: a hole of two rings cut
/// into a sealed regular torus (so that, on some seeds, no seal reads under
/// the first labeling and the verifier tries the others), and sparse moves
/// of 1e-2..1e-1 of the mean edge length elsewhere, each at least three
/// rings from the rim and from each other. The second look picks a labeling
/// by the key; it must not let a moved vertex pass more often than 2 / M^2,
/// and the mesh is never authentic.
#[test]
fn moves_beside_a_hole_that_brings_the_second_look_stay_caught() {
    let tori = seal_each(
        vec![
            (
                "regular torus 768".into(),
                shapes::torus(8, 6, 2, 0.05, 5, false),
            ),
            (
                "regular torus 3072".into(),
                shapes::torus(16, 12, 2, 0.05, 6, false),
            ),
        ],
        "regular tori",
    );
    let (mut moved, mut escaped, mut second_looks, mut trials) = (0usize, 0usize, 0, 0);
    for (name, mesh) in &tori {
        for seed in 0..24u64 {
            let at = hole(mesh, 2, seed);
            let m = &at.mesh;
            let tris = m.triangles();
            let mean_edge = tris
                .iter()
                .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
                .map(|(a, b)| {
                    let (p, q) = (m.positions()[a as usize], m.positions()[b as usize]);
                    ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
                })
                .sum::<f64>()
                / (3 * tris.len()) as f64;
            let mut blocked: Vec<bool> = ring_distance(m, &at.changed)
                .iter()
                .map(|&d| d <= 3)
                .collect();
            let mut r = rng(4100 + seed);
            let mut pos = m.positions().to_vec();
            let mut chosen = Vec::new();
            for v in 0..m.vertex_count() {
                if blocked[v] || unit(&mut r) > 0.2 {
                    continue;
                }
                for (w, &d) in ring_distance(m, &[v as u32]).iter().enumerate() {
                    blocked[w] |= d <= 3;
                }
                let dir = [unit(&mut r) - 0.5, unit(&mut r) - 0.5, unit(&mut r) - 0.5];
                let len = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
                let amount = mean_edge * 10f64.powf(-2.0 + unit(&mut r));
                for k in 0..3 {
                    pos[v][k] += dir[k] / len * amount;
                }
                chosen.push(v);
            }
            let mut attacked = m.clone();
            let stored = pos.iter().map(|p| p.map(|x| x as f32 as f64)).collect();
            attacked.set_positions(stored, Precision::F32).unwrap();
            let r = verify(&attacked, &keys(), &Params::default()).unwrap();
            assert!(!r.authentic, "{name} seed {seed}: authentic");
            let topo = meshseal::topology::Topology::build(m.vertex_count(), tris).unwrap();
            let first = meshseal::decompose_partial(m.positions(), tris, &topo);
            if first.damage.is_empty() && r.regions.iter().any(|g| g.damage.is_some()) {
                second_looks += 1;
            }
            moved += chosen.len();
            escaped += chosen
                .iter()
                .filter(|&&v| r.vertex_state[v] == EdgeState::Valid)
                .count();
            trials += 1;
        }
    }
    let rate = escaped as f64 / moved.max(1) as f64;
    eprintln!(
        "moves beside a hole in a regular torus: {escaped} of {moved} moved vertices unflagged ({:.2} / M^2); the second look located the hole in {second_looks} of {trials} trials",
        rate * 1024.0
    );
    assert!(second_looks > 0, "no trial took the second look");
    assert!(moved >= 3000, "only {moved} moves");
    assert!(rate <= 2.0 / 1024.0, "{escaped} of {moved} moves unflagged");
}

#[test]
fn a_remeshed_patch_is_tampered_and_located() {
    run_case(
        "remesh",
        &default_meshes(),
        &[1],
        |m, s| remesh(m, 3, s),
        0.8,
    );
}

#[test]
fn a_patch_from_another_mesh_is_tampered_and_located() {
    let other = shapes::icosphere(4, 0.05, 99);
    run_case(
        "stitch",
        &default_meshes(),
        &[1],
        |m, s| stitch(m, &other, 3, s),
        0.8,
    );
}

/// The sweep behind the figures in the docs: every case on every mesh (the
/// largest shared ones too) on seeds 0..6, holes, remeshed and stitched
/// patches of 2 to 5 rings; the flip with a noise patch and the wrong key and
/// preset on every mesh. About 35-65 s on 2 cores:
/// `cargo test --release --test connectivity_damage -- --ignored --nocapture`.
#[test]
#[ignore]
fn sweep_every_case_on_every_mesh_and_more_seeds() {
    let meshes = every_mesh();
    let seeds: Vec<u64> = (0..6).collect();
    let other = shapes::icosphere(4, 0.05, 99);
    let rings = |s: u64| 2 + (s % 4) as usize;
    run_case("flip", &meshes, &seeds, flip, 1.0);
    run_case("delete face", &meshes, &seeds, delete_face, 1.0);
    run_case("hole", &meshes, &seeds, |m, s| hole(m, rings(s), s), 0.8);
    run_case(
        "remesh",
        &meshes,
        &seeds,
        |m, s| remesh(m, rings(s), s),
        0.8,
    );
    run_case(
        "stitch",
        &meshes,
        &seeds,
        |m, s| stitch(m, &other, rings(s), s),
        0.8,
    );
    flip_and_noise_are_two_regions(&meshes);
    wrong_key_and_preset_are_named(&meshes);
}

/// Noise on the vertices within 2 rings of `centre` (2e-3 of the diagonal):
/// the moved vertices.
fn noise_patch(mesh: &Mesh, centre: u32, seed: u64) -> (Mesh, Vec<u32>) {
    let dist = ring_distance(mesh, &[centre]);
    let (lo, hi) = mesh.positions().iter().fold(
        ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]),
        |(lo, hi), p| {
            (
                [lo[0].min(p[0]), lo[1].min(p[1]), lo[2].min(p[2])],
                [hi[0].max(p[0]), hi[1].max(p[1]), hi[2].max(p[2])],
            )
        },
    );
    let diag = ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2) + (hi[2] - lo[2]).powi(2)).sqrt();
    let mut r = rng(seed);
    let mut pos = mesh.positions().to_vec();
    let mut moved = Vec::new();
    for v in 0..pos.len() {
        if dist[v] <= 2 {
            for c in pos[v].iter_mut() {
                *c += 2e-3 * diag * (2.0 * unit(&mut r) - 1.0);
            }
            moved.push(v as u32);
        }
    }
    (
        Mesh::new(pos, mesh.triangles().to_vec(), mesh.precision()).unwrap(),
        moved,
    )
}

#[test]
fn a_flipped_edge_and_a_noise_patch_elsewhere_are_two_regions() {
    flip_and_noise_are_two_regions(&default_meshes());
}

fn flip_and_noise_are_two_regions(meshes: &[&Named]) {
    let mut failures = Vec::new();
    for (name, mesh) in meshes.iter().copied() {
        let at = flip(mesh, 2);
        // The noise patch: the vertex farthest (in rings) from the flip.
        let dist = ring_distance(&at.mesh, &at.changed);
        let far = (0..dist.len())
            .filter(|&v| dist[v] != u32::MAX)
            .max_by_key(|&v| (dist[v], std::cmp::Reverse(v)))
            .unwrap() as u32;
        let (m, moved) = noise_patch(&at.mesh, far, 5);
        let r = verify(&m, &keys(), &Params::default()).unwrap();
        let region_of = |vs: &[u32]| -> Vec<usize> {
            let mut out: Vec<usize> = r
                .regions
                .iter()
                .enumerate()
                .filter(|(_, g)| vs.iter().any(|v| g.vertices.binary_search(v).is_ok()))
                .map(|(i, _)| i)
                .collect();
            out.dedup();
            out
        };
        let (at_flip, at_noise) = (region_of(&at.changed), region_of(&moved));
        let f = flagged(&r);
        let noise_found = moved.iter().filter(|&&v| f[v as usize]).count();
        eprintln!(
            "{name:>32} flip + noise: {:?}, {} regions; flip in regions {at_flip:?} (reason {:?}), noise ({} of {} moved vertices flagged, {} rings away) in regions {at_noise:?}",
            r.verdict,
            r.regions.len(),
            at_flip.first().and_then(|&i| r.regions[i].damage),
            noise_found,
            moved.len(),
            dist[far as usize],
        );
        let ok = r.verdict == Verdict::Tampered
            && !at_flip.is_empty()
            && !at_noise.is_empty()
            && at_flip.iter().all(|i| !at_noise.contains(i))
            && at_flip.iter().any(|&i| r.regions[i].damage.is_some());
        if !ok {
            failures.push(format!("{name}: both changes not reported as two regions"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_wrong_key_and_a_wrong_preset_are_named_a_correct_key_never() {
    wrong_key_and_preset_are_named(&default_meshes());
}

fn wrong_key_and_preset_are_named(meshes: &[&Named]) {
    let t = std::time::Instant::now();
    let other = KeySet::from_hex(OTHER_KEY).unwrap();
    let mut failures = Vec::new();
    for (name, mesh) in meshes.iter().copied() {
        let right = verify(mesh, &keys(), &Params::default()).unwrap();
        let wrong = verify(mesh, &other, &Params::default()).unwrap();
        let preset = verify(mesh, &keys(), &Params::paper()).unwrap();
        eprintln!(
            "{name:>32} right key {:?} (wrong key named: {}); other key {:?} (named: {}, {} of {} edges invalid); paper preset {:?} (named: {:?})",
            right.verdict,
            right.likely_wrong_key,
            wrong.verdict,
            wrong.likely_wrong_key,
            wrong.invalid_edge_count(),
            wrong.coarse_edge_count(),
            preset.verdict,
            preset.settings_mismatch,
        );
        if right.verdict != Verdict::Authentic
            || right.likely_wrong_key
            || right.settings_mismatch.is_some()
        {
            failures.push(format!("{name}: the right key: {:?}", right.reason));
        }
        let says = |r: &Report, what: &str| r.reason.as_deref().is_some_and(|s| s.contains(what));
        // Required on the shared meshes; on the generated torus no level
        // tried reads most boxes, so a wrong key is only indeterminate there
        // (printed above).
        let named = wrong.likely_wrong_key
            && says(
                &wrong,
                "not sealed with this key, or sealed with other settings",
            );
        if wrong.authentic || (name.ends_with(".off") && !named) {
            failures.push(format!("{name}: another key not named: {:?}", wrong.reason));
        }
        // The paper preset on a keyed seal: named, and judged by the keyed
        // scheme (never the weaker paper check).
        if preset.settings_mismatch != Some(SettingsMismatch::SealedKeyed)
            || !says(&preset, "sealed with the keyed scheme")
            || preset.verdict != Verdict::Authentic
            || preset.scheme != meshseal::Scheme::Keyed
        {
            failures.push(format!(
                "{name}: the paper preset not named: {:?}",
                preset.reason
            ));
        }
    }
    eprintln!("wrong key and preset: {:.1} s", t.elapsed().as_secs_f64());
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A paper seal verified with the keyed defaults, and the paper's two and
/// three primitives swapped: each mismatch named, none a weaker check.
#[test]
fn paper_seals_name_the_settings_they_were_sealed_with() {
    let mut meshes: Vec<(String, Mesh)> = vec![
        ("icosphere 4".into(), shapes::icosphere(4, 0.05, 21)),
        ("patch".into(), shapes::patch(6, 3, 0.08, 22)),
    ];
    meshes.extend(shared_mesh_files().iter().take(2).map(|p| named_off(p)));
    let paper = |p| Params {
        primitives: p,
        ..Params::paper()
    };
    for (name, mesh) in &meshes {
        for sealed_with in [Primitives::Two, Primitives::Three] {
            let mut m = mesh.clone();
            seal(&mut m, &keys(), &paper(sealed_with)).unwrap();
            let same = verify(&m, &keys(), &paper(sealed_with)).unwrap();
            let keyed = verify(&m, &keys(), &Params::default()).unwrap();
            let other = match sealed_with {
                Primitives::Two => Primitives::Three,
                Primitives::Three => Primitives::Two,
            };
            let swapped = verify(&m, &keys(), &paper(other)).unwrap();
            eprintln!(
                "{name:>32} paper seal, {sealed_with:?} primitives: as sealed {:?} ({:?}); keyed defaults {:?} ({:?}); {other:?} primitives {:?} ({:?}, judged with {:?})",
                same.verdict,
                same.settings_mismatch,
                keyed.verdict,
                keyed.settings_mismatch,
                swapped.verdict,
                swapped.settings_mismatch,
                swapped.primitives,
            );
            // The paper preset is strict: edges without phi (a border) can be
            // undecidable, never invalid.
            assert_ne!(same.verdict, Verdict::Tampered, "{name}");
            assert_eq!(same.settings_mismatch, None, "{name}");
            assert!(
                !keyed.authentic,
                "{name}: a paper seal authentic under keyed settings"
            );
            assert_eq!(
                keyed.settings_mismatch,
                Some(SettingsMismatch::SealedPaper(sealed_with)),
                "{name}"
            );
            match sealed_with {
                // Asked for two on a three-primitive seal: judged with three.
                Primitives::Three => {
                    assert_eq!(
                        swapped.settings_mismatch,
                        Some(SettingsMismatch::SealedThreePrimitives),
                        "{name}"
                    );
                    assert_eq!(swapped.primitives, Primitives::Three, "{name}");
                    assert_eq!(swapped.verdict, same.verdict, "{name}");
                }
                // Asked for three on a two-primitive seal: not authentic.
                Primitives::Two => {
                    assert_eq!(
                        swapped.settings_mismatch,
                        Some(SettingsMismatch::SealedTwoPrimitives),
                        "{name}"
                    );
                    assert!(!swapped.authentic, "{name}");
                }
            }
            // A tampered paper seal (a flipped edge) is a report, not an error.
            let r = verify(&flip(&m, 3).mesh, &keys(), &paper(sealed_with)).unwrap();
            assert_eq!(r.verdict, Verdict::Tampered, "{name}");
            assert!(r.regions.iter().any(|g| g.damage.is_some()), "{name}");
        }
    }
}

/// A two-primitive paper seal with few symbols (M = 2) is judged with the
/// primitives asked for: its phi agrees with the edge's symbol one time in M by
/// chance, which made most of a small mesh's edges "carry" a three-primitive
/// reading, and the settings search judged the seal with three primitives and
/// read its own unchanged output tampered (found by the params fuzz target).
#[test]
fn few_symbol_two_primitive_paper_seal_is_not_judged_with_three() {
    let params = Params {
        primitives: Primitives::Two,
        symbols: 2,
        target_precision: Precision::F64,
        ..Params::paper()
    };
    let mut switched = 0;
    for seed in 0..24 {
        let mesh = shapes::icosphere(1, 0.1, seed);
        let mut m = mesh.clone();
        seal(&mut m, &keys(), &params).unwrap();
        let r = verify(&m, &keys(), &params).unwrap();
        assert_ne!(
            r.verdict,
            Verdict::Tampered,
            "seed {seed}: {:?}",
            r.settings_mismatch
        );
        switched += (r.settings_mismatch == Some(SettingsMismatch::SealedThreePrimitives)) as usize;
    }
    assert_eq!(switched, 0, "two-primitive seals judged with three");
}

/// A paper seal whose own level leaves every edge undecidable under the
/// verifier's tolerance (fine phi cells against float32 at 64 roundings), one
/// ladder level from a boundary: the neighbouring level, tried too, agreed on
/// 2 edges by chance (M = 2) and was kept for its "more valid edges", so the
/// unchanged seal read tampered (found by the params fuzz target). Judged on
/// the level with fewer invalid edges first, it is never tampered.
#[test]
fn paper_ladder_neighbour_never_makes_an_unchanged_seal_tampered() {
    let params = Params {
        symbols: 2,
        step_theta_deg: 88.9398193359375,
        step_r: 0.015533447265625,
        step_phi_deg: 2.1368408203125,
        alpha_theta: 0.5061264038085938,
        alpha_r: 0.5058822631835938,
        alpha_phi: 0.5058822631835938,
        bins: 26738,
        gr_min: 2.0,
        gr_max: 4.0,
        r_floor: 0.5,
        step_levels: 16,
        primitives: Primitives::Three,
        target_precision: Precision::F32,
        precision_aware: true,
        tolerance_factor: 64.0,
        ..Params::paper()
    };
    let mut tampered = Vec::new();
    for seed in 0..40 {
        let mesh = shapes::icosphere(1, 0.1, seed);
        let mut m = mesh.clone();
        if seal(&mut m, &keys(), &params).is_err() {
            continue;
        }
        let r = verify(&m, &keys(), &params).unwrap();
        if r.verdict == Verdict::Tampered {
            tampered.push(seed);
        }
    }
    assert!(
        tampered.is_empty(),
        "unchanged paper seals read tampered: seeds {tampered:?}"
    );
}

/// A two-primitive paper seal whose edges all share one symbol (a theta step
/// of 79 degrees: every odd vertex near perpendicular to its edge) and one phi
/// cell (phi near 0 everywhere, a phi step of 157 degrees): its phi agrees
/// with the symbol on every edge by construction, so the settings search took
/// it for a three-primitive seal, and the one edge phi rejected read
/// tampered (params fuzz target). An edge only the third primitive rejects is
/// now undecidable: never tampered.
#[test]
fn two_primitive_paper_seal_with_one_symbol_everywhere_is_never_tampered() {
    let params = Params {
        symbols: 9,
        step_theta_deg: 78.70468139648438,
        step_r: 0.8744964599609375,
        step_phi_deg: 157.40936279296875,
        alpha_theta: 0.9372482299804688,
        alpha_r: 0.9372482299804688,
        alpha_phi: 0.9372482299804688,
        bins: 24575,
        gr_min: 1.999969482421875,
        gr_max: 3.49993896484375,
        normalization: meshseal::Normalization::EdgeLength,
        r_floor: 0.43724822998046875,
        step_levels: 1,
        primitives: Primitives::Two,
        target_precision: Precision::F64,
        ..Params::paper()
    };
    // The fuzzer's mesh seed and key first, then more of both.
    let found = KeySet::from_secret([
        33, 31, 223, 223, 223, 223, 223, 223, 223, 223, 3, 3, 3, 3, 3, 0, 0, 0, 0, 0, 0, 0, 0, 0,
        0, 0, 0, 0, 0, 0, 0, 0,
    ]);
    let cases = std::iter::once((16131858542891098079u64, found))
        .chain((0..40).map(|s| (s, KeySet::from_secret([s as u8; 32]))));
    let mut tampered = Vec::new();
    for (seed, key) in cases {
        let mut m = shapes::icosphere(1, 0.1, seed);
        if seal(&mut m, &key, &params).is_err() {
            continue;
        }
        let r = verify(&m, &key, &params).unwrap();
        if r.verdict == Verdict::Tampered {
            tampered.push(seed);
        }
    }
    assert!(
        tampered.is_empty(),
        "unchanged paper seals read tampered: seeds {tampered:?}"
    );
}
