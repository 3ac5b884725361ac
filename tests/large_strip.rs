//! A mesh with one long strip component: a coarse ribbon of quads (two rows of
//! vertices, alternating diagonals) wound on a helix and refined once by 1-to-4
//! subdivision. Decomposition, sealing and verification must work on a thread
//! with a 1 MiB stack (no recursion that grows with the mesh) and finish in
//! reasonable time. The default test has 1M vertices (a recursion one frame
//! deep per vertex, or per coarse edge, would need far more than 1 MiB); the
//! 4M-vertex one is ignored (about 80 s, most of it the seal's twins' rounds:
//! the strip is full of twins).
//!
//! Release only (debug builds take minutes):
//! `cargo test --release --test large_strip` (add `-- --ignored` for 4M).

use meshseal::*;
use std::time::Instant;

/// Coarse quads along the strip: 2 Q + 2 coarse vertices and 4 Q + 1 coarse
/// edges, so 6 Q + 3 fine vertices.
const QUADS_1M: u32 = 166_667;
const QUADS_4M: u32 = 666_667;

fn strip(quads: u32) -> Mesh {
    // Coarse vertices in (u, v) parameter space: bottom row v = 0, top row v = 1.
    let mut uv = Vec::with_capacity(2 * (quads as usize + 1));
    for i in 0..=quads {
        uv.push([i as f64, 0.0, 0.0]);
        uv.push([i as f64, 1.0, 0.0]);
    }
    let (b, t) = (|i: u32| 2 * i, |i: u32| 2 * i + 1);
    let mut tris = Vec::with_capacity(2 * quads as usize);
    for i in 0..quads {
        // Alternating diagonals: coarse vertices of valence 2 and 4 only, so
        // the decomposition is unique.
        if i % 2 == 0 {
            tris.push([b(i), b(i + 1), t(i + 1)]);
            tris.push([b(i), t(i + 1), t(i)]);
        } else {
            tris.push([b(i), b(i + 1), t(i)]);
            tris.push([b(i + 1), t(i + 1), t(i)]);
        }
    }
    let (uv, tris) = shapes::subdivide(&uv, &tris, |p, q| {
        [(p[0] + q[0]) / 2.0, (p[1] + q[1]) / 2.0, 0.0]
    });
    // Wind onto a helix of radius 500 and pitch 3 with a gentle radial wave,
    // so coordinates stay below 10^4 (float32 keeps about 1e-3 of an edge).
    let (radius, pitch) = (500.0f64, 3.0f64);
    let pos: Vec<[f64; 3]> = uv
        .iter()
        .map(|&[u, v, _]| {
            let a = u / radius;
            let rr = radius + 0.04 * (0.7 * u).sin() * (3.0 * v + 0.3 * u).cos();
            [
                rr * a.cos(),
                rr * a.sin(),
                pitch * a / std::f64::consts::TAU + v,
            ]
        })
        .collect();
    Mesh::new(pos, tris, Precision::F64).expect("the strip is a valid mesh")
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "1M vertices: run with `cargo test --release --test large_strip`"
)]
fn million_vertex_strip_on_a_small_stack() {
    on_a_small_stack(QUADS_1M, 1_000_000);
}

#[test]
#[ignore = "4M vertices, about 80 s: `cargo test --release --test large_strip -- --ignored`"]
fn four_million_vertex_strip_on_a_small_stack() {
    on_a_small_stack(QUADS_4M, 4_000_000);
}

fn on_a_small_stack(quads: u32, at_least: usize) {
    std::thread::Builder::new()
        .name("large_strip".into())
        .stack_size(1 << 20)
        .spawn(move || run(quads, at_least))
        .unwrap()
        .join()
        .unwrap();
}

fn run(quads: u32, at_least: usize) {
    let t0 = Instant::now();
    let mesh = strip(quads);
    assert_eq!(mesh.vertex_count(), 6 * quads as usize + 3);
    assert!(mesh.vertex_count() >= at_least);
    let t_build = t0.elapsed();

    let t = Instant::now();
    let info = info(&mesh).unwrap();
    assert_eq!(info.shape.components, 1);
    assert_eq!(info.shape.boundary_loops, 1);
    let d = info.decomposition.unwrap();
    assert_eq!(d.coarse_faces, 2 * quads as usize);
    assert_eq!(d.odd_vertices, 4 * quads as usize + 1);
    assert_eq!(d.tie_broken_components, 0);
    let t_info = t.elapsed();

    let keys = KeySet::from_secret([3; 32]);
    // Both cores where there are two (results do not depend on the thread
    // count, tests/concurrency.rs): the library's workers are scoped threads
    // with the default 2 MiB stack, so no part runs on a larger one.
    let params = Params {
        threads: std::thread::available_parallelism().map_or(1, |n| n.get().min(2) as u32),
        ..Params::calibrated()
    };
    let mut sealed = mesh.clone();
    drop(mesh);
    let t = Instant::now();
    let stats = seal(&mut sealed, &keys, &params).unwrap();
    assert_eq!(stats.edges_sealed, 4 * quads as usize + 1);
    let t_seal = t.elapsed();

    let t = Instant::now();
    let report = verify(&sealed, &keys, &params).unwrap();
    assert!(
        report.authentic,
        "{} invalid edges",
        report.invalid_edge_count()
    );
    let t_verify = t.elapsed();
    eprintln!(
        "large strip: {} vertices; build {t_build:.1?}, info {t_info:.1?}, seal {t_seal:.1?} \
         (level {}), verify {t_verify:.1?}, {} threads",
        sealed.vertex_count(),
        stats.step_level,
        params.threads
    );
}
