//! Measures how often a random modification escapes detection (SECURITY.md).
//!
//! ```sh
//! cargo run --release --example escape_rates -- [--trials N] [--threads T] [mesh.off]
//! ```
//!
//! Without a mesh file it uses `shapes::icosphere(4, 0.05, 7)` (2562 vertices).
//! For each parameter set (Params::calibrated(), three primitives; and the same
//! with two primitives) the mesh is sealed once and each trial applies one
//! modification to the sealed mesh and runs a full blind verification:
//!
//! * odd: one odd vertex moved in a uniformly random direction by a distance
//!   log-uniform in [lo, hi] times its coarse edge's length;
//! * even: one even vertex moved likewise, relative to the mean length of its
//!   incident coarse edges;
//! * patch: uniform noise of +-1% of the mean coarse edge length on every
//!   coordinate of a breadth-first patch of 1% of the vertices;
//! * far: one odd vertex moved to a random point 10^3..10^6 from the origin
//!   (a gross move the precision tolerance grows with);
//!
//! "escaped" means the report says authentic. The collage experiment stitches
//! two meshes sealed with the same key and reports what the seam shows.

use meshseal::*;
use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;

fn unit(r: &mut ChaCha8Rng) -> f64 {
    (r.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

fn direction(r: &mut ChaCha8Rng) -> [f64; 3] {
    loop {
        let d = [
            2.0 * unit(r) - 1.0,
            2.0 * unit(r) - 1.0,
            2.0 * unit(r) - 1.0,
        ];
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        if n > 0.1 && n <= 1.0 {
            return [d[0] / n, d[1] / n, d[2] / n];
        }
    }
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn read_off(path: &Path) -> Mesh {
    let text = std::fs::read_to_string(path).expect("read mesh");
    let mut tok = text
        .lines()
        .map(|l| l.split('#').next().unwrap())
        .flat_map(|l| l.split_whitespace())
        .skip(1);
    let mut next = || tok.next().expect("truncated OFF");
    let nv: usize = next().parse().unwrap();
    let nf: usize = next().parse().unwrap();
    next();
    let pos = (0..nv)
        .map(|_| {
            [
                next().parse().unwrap(),
                next().parse().unwrap(),
                next().parse().unwrap(),
            ]
        })
        .collect();
    let tris = (0..nf)
        .map(|_| {
            assert_eq!(next(), "3", "triangles only");
            [
                next().parse().unwrap(),
                next().parse().unwrap(),
                next().parse().unwrap(),
            ]
        })
        .collect();
    Mesh::new(pos, tris, Precision::F64).expect("valid mesh")
}

/// What the sealed mesh's decomposition tells each experiment.
struct Layout {
    odd: Vec<(u32, f64)>,  // odd vertex, its coarse edge length
    even: Vec<(u32, f64)>, // even vertex, mean incident coarse edge length
    mean_edge: f64,
    adjacency: Vec<Vec<u32>>,
}

fn layout(mesh: &Mesh) -> Layout {
    let d = decompose(mesh).unwrap();
    let p = mesh.positions();
    let mut sum = vec![(0.0f64, 0usize); mesh.vertex_count()];
    let mut odd = Vec::new();
    let mut total = 0.0;
    for e in &d.edges {
        let len = dist(p[e.a as usize], p[e.b as usize]);
        odd.push((e.odd, len));
        total += len;
        for v in [e.a, e.b] {
            sum[v as usize].0 += len;
            sum[v as usize].1 += 1;
        }
    }
    let even = (0..mesh.vertex_count())
        .filter(|&v| d.is_even[v])
        .map(|v| (v as u32, sum[v].0 / sum[v].1.max(1) as f64))
        .collect();
    let mut adjacency = vec![Vec::new(); mesh.vertex_count()];
    for t in mesh.triangles() {
        for k in 0..3 {
            adjacency[t[k] as usize].push(t[(k + 1) % 3]);
            adjacency[t[(k + 1) % 3] as usize].push(t[k]);
        }
    }
    Layout {
        mean_edge: total / d.edges.len() as f64,
        odd,
        even,
        adjacency,
    }
}

#[derive(Clone, Copy)]
enum Attack {
    Odd(f64, f64),
    Even(f64, f64),
    Patch(f64, f64),
    Far,
}

impl Attack {
    fn name(self) -> String {
        match self {
            Attack::Odd(lo, hi) => format!("one odd vertex, {lo:e}..{hi:e} x edge"),
            Attack::Even(lo, hi) => format!("one even vertex, {lo:e}..{hi:e} x edge"),
            Attack::Patch(f, a) => format!(
                "patch of {}% vertices, noise {}% edge",
                f * 100.0,
                a * 100.0
            ),
            Attack::Far => "one odd vertex moved 1e3..1e6 away".into(),
        }
    }
}

/// Positions after one random modification (and the vertices it touched).
fn modify(sealed: &Mesh, lay: &Layout, a: Attack, r: &mut ChaCha8Rng) -> (Vec<[f64; 3]>, Vec<u32>) {
    let mut pos = sealed.positions().to_vec();
    let prec = sealed.precision();
    let mut moved = Vec::new();
    let shift = |v: u32, amount: f64, r: &mut ChaCha8Rng, pos: &mut Vec<[f64; 3]>| {
        let d = direction(r);
        for k in 0..3 {
            pos[v as usize][k] = prec.round(pos[v as usize][k] + amount * d[k]);
        }
    };
    let log_uniform =
        |lo: f64, hi: f64, r: &mut ChaCha8Rng| (lo.ln() + unit(r) * (hi.ln() - lo.ln())).exp();
    match a {
        Attack::Odd(lo, hi) => {
            let (v, len) = lay.odd[(unit(r) * lay.odd.len() as f64) as usize];
            let amount = log_uniform(lo, hi, r) * len;
            shift(v, amount, r, &mut pos);
            moved.push(v);
        }
        Attack::Even(lo, hi) => {
            let (v, len) = lay.even[(unit(r) * lay.even.len() as f64) as usize];
            let amount = log_uniform(lo, hi, r) * len;
            shift(v, amount, r, &mut pos);
            moved.push(v);
        }
        Attack::Patch(fraction, amp) => {
            let n = sealed.vertex_count();
            let want = ((n as f64 * fraction).ceil() as usize).max(1);
            let start = (unit(r) * n as f64) as u32;
            let mut seen = vec![false; n];
            seen[start as usize] = true;
            moved.push(start);
            let mut i = 0;
            while moved.len() < want && i < moved.len() {
                let v = moved[i];
                i += 1;
                for &w in &lay.adjacency[v as usize] {
                    if !seen[w as usize] && moved.len() < want {
                        seen[w as usize] = true;
                        moved.push(w);
                    }
                }
            }
            let a = amp * lay.mean_edge;
            for &v in &moved {
                for c in pos[v as usize].iter_mut() {
                    *c = prec.round(*c + a * (2.0 * unit(r) - 1.0));
                }
            }
        }
        Attack::Far => {
            let (v, _) = lay.odd[(unit(r) * lay.odd.len() as f64) as usize];
            let d = direction(r);
            let reach = log_uniform(1e3, 1e6, r);
            pos[v as usize] = [
                prec.round(reach * d[0]),
                prec.round(reach * d[1]),
                prec.round(reach * d[2]),
            ];
            moved.push(v);
        }
    }
    (pos, moved)
}

struct Tally {
    trials: usize,
    escaped: usize,
    /// Modified vertices flagged, over modified vertices (localisation).
    flagged: usize,
    touched: usize,
}

#[allow(clippy::too_many_arguments)]
fn run(
    sealed: &Mesh,
    keys: &KeySet,
    p: &Params,
    lay: &Layout,
    a: Attack,
    trials: usize,
    threads: usize,
    seed: u64,
) -> Tally {
    let per = trials.div_ceil(threads);
    let parts: Vec<Tally> = std::thread::scope(|s| {
        (0..threads)
            .map(|t| {
                s.spawn(move || {
                    let mut r = ChaCha8Rng::seed_from_u64(seed ^ (t as u64) << 32);
                    let mut m = sealed.clone();
                    let mut tally = Tally {
                        trials: 0,
                        escaped: 0,
                        flagged: 0,
                        touched: 0,
                    };
                    for _ in 0..per.min(trials - (t * per).min(trials)) {
                        let (pos, moved) = modify(sealed, lay, a, &mut r);
                        m.set_positions(pos, sealed.precision()).unwrap();
                        let rep = verify(&m, keys, p).unwrap();
                        tally.trials += 1;
                        tally.escaped += rep.authentic as usize;
                        tally.touched += moved.len();
                        tally.flagged += moved
                            .iter()
                            .filter(|&&v| !rep.vertex_valid[v as usize])
                            .count();
                    }
                    tally
                })
            })
            .collect::<Vec<_>>()
            .into_iter()
            .map(|h| h.join().unwrap())
            .collect()
    });
    parts.into_iter().fold(
        Tally {
            trials: 0,
            escaped: 0,
            flagged: 0,
            touched: 0,
        },
        |a, b| Tally {
            trials: a.trials + b.trials,
            escaped: a.escaped + b.escaped,
            flagged: a.flagged + b.flagged,
            touched: a.touched + b.touched,
        },
    )
}

/// Wilson 95% interval of a proportion.
fn wilson(k: usize, n: usize) -> (f64, f64) {
    if k == 0 {
        return (
            0.0,
            (1.96f64 * 1.96 / n as f64).min(1.0) / (1.0 + 1.96 * 1.96 / n as f64),
        );
    }
    let (k, n, z) = (k as f64, n as f64, 1.96f64);
    let p = k / n;
    let c = (p + z * z / (2.0 * n)) / (1.0 + z * z / n);
    let h = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / (1.0 + z * z / n);
    ((c - h).max(0.0), (c + h).min(1.0))
}

/// Collage of `a` and `b` (same connectivity, both sealed with `keys`): vertex v
/// takes b's position where `from_b[v]`. Prints seam statistics.
fn collage(label: &str, a: &Mesh, b: &Mesh, from_b: &[bool], keys: &KeySet, p: &Params) {
    let pos: Vec<[f64; 3]> = (0..a.vertex_count())
        .map(|v| {
            if from_b[v] {
                b.positions()[v]
            } else {
                a.positions()[v]
            }
        })
        .collect();
    let mut m = a.clone();
    m.set_positions(pos, a.precision()).unwrap();
    let rep = verify(&m, keys, p).unwrap();
    let (mut mixed, mut mixed_bad, mut pure, mut pure_bad, mut same, mut same_bad) =
        (0, 0, 0, 0, 0, 0);
    for (e, &ok) in rep.edges.iter().zip(&rep.edge_valid) {
        let vs: Vec<u32> = [e.a, e.b, e.odd]
            .into_iter()
            .chain(e.opp.into_iter().filter(|&o| o != u32::MAX))
            .collect();
        let src: Vec<bool> = vs.iter().map(|&v| from_b[v as usize]).collect();
        // Edges whose defining vertices are identical in a and b.
        let identical = vs
            .iter()
            .all(|&v| a.positions()[v as usize] == b.positions()[v as usize]);
        if src.iter().all(|&s| s == src[0]) {
            pure += 1;
            pure_bad += !ok as usize;
        } else if identical {
            same += 1;
            same_bad += !ok as usize;
        } else {
            mixed += 1;
            mixed_bad += !ok as usize;
        }
    }
    println!(
        "collage {label}: authentic = {}; seam edges (sources mixed, positions differ) {mixed_bad}/{mixed} flagged; \
         seam edges through identical parts {same_bad}/{same} flagged; edges from one source {pure_bad}/{pure} flagged; \
         {} invalid vertices in {} regions",
        rep.authentic,
        rep.invalid_vertex_count(),
        rep.regions.len()
    );
}

fn main() {
    let mut trials = 4000usize;
    let mut threads = 2usize;
    let mut path = None;
    let mut collage_only = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--trials" => {
                trials = args
                    .next()
                    .and_then(|s| s.parse().ok())
                    .expect("--trials N")
            }
            "--threads" => {
                threads = args
                    .next()
                    .and_then(|s| s.parse().ok())
                    .expect("--threads T")
            }
            "--collage-only" => collage_only = true,
            _ => path = Some(a),
        }
    }
    let (name, base) = match &path {
        Some(p) => (p.clone(), read_off(Path::new(p))),
        None => (
            "icosphere(4, 0.05, 7)".to_string(),
            shapes::icosphere(4, 0.05, 7),
        ),
    };
    println!(
        "mesh {name}: {} vertices, {} faces; {trials} trials per row",
        base.vertex_count(),
        base.face_count()
    );
    let keys = KeySet::from_secret([0x5e; 32]);
    let attacks = [
        Attack::Odd(1e-2, 1e-1),
        Attack::Odd(1e-3, 1e-2),
        Attack::Odd(1e-4, 1e-3),
        Attack::Even(1e-2, 1e-1),
        Attack::Patch(0.01, 0.01),
        Attack::Far,
    ];
    for (label, p) in [
        ("calibrated (three primitives)", Params::calibrated()),
        (
            "calibrated, two primitives",
            Params {
                primitives: Primitives::Two,
                ..Params::calibrated()
            },
        ),
    ] {
        if collage_only {
            break;
        }
        let mut sealed = base.clone();
        let stats = seal(&mut sealed, &keys, &p).unwrap();
        assert!(verify(&sealed, &keys, &p).unwrap().authentic);
        let lay = layout(&sealed);
        println!(
            "\n{label}: step level {} (D_theta {:.4} deg, D_r {:.5}), {} edges, {} with phi",
            stats.step_level,
            stats.steps.theta_deg,
            stats.steps.r,
            stats.edges_sealed,
            stats.edges_with_phi
        );
        println!(
            "| modification | trials | escaped | rate | 95% interval | modified vertices flagged |"
        );
        println!("|---|---|---|---|---|---|");
        for (i, &a) in attacks.iter().enumerate() {
            let n = if matches!(a, Attack::Patch(..)) {
                trials / 4
            } else {
                trials
            };
            let t = run(&sealed, &keys, &p, &lay, a, n, threads, 1000 + i as u64);
            let (lo, hi) = wilson(t.escaped, t.trials);
            println!(
                "| {} | {} | {} | {:.2e} | [{:.1e}, {:.1e}] | {:.1}% |",
                a.name(),
                t.trials,
                t.escaped,
                t.escaped as f64 / t.trials as f64,
                lo,
                hi,
                100.0 * t.flagged as f64 / t.touched.max(1) as f64
            );
        }
    }

    // --- collages ---
    println!();
    for (label, p) in [
        ("three primitives", Params::calibrated()),
        (
            "two primitives",
            Params {
                primitives: Primitives::Two,
                ..Params::calibrated()
            },
        ),
    ] {
        // (1) Two different meshes of the same connectivity, cut at x = 0.
        let a0 = shapes::icosphere(4, 0.05, 1);
        let b0 = shapes::icosphere(4, 0.05, 2);
        let (mut a, mut b) = (a0.clone(), b0.clone());
        seal(&mut a, &keys, &p).unwrap();
        seal(&mut b, &keys, &p).unwrap();
        let from_b: Vec<bool> = a0.positions().iter().map(|q| q[0] > 0.0).collect();
        collage(
            &format!("[{label}] two different meshes, cut at x = 0"),
            &a,
            &b,
            &from_b,
            &keys,
            &p,
        );

        // (2) Version mixing: b = a with two local edits (around vertex 0 and
        // around the vertex farthest from it), and the key holder seals both.
        // The attacker takes b's second edit only: a mesh nobody sealed.
        let c1 = a0.positions()[0];
        let c2 = *a0
            .positions()
            .iter()
            .max_by(|p, q| dist(**p, c1).total_cmp(&dist(**q, c1)))
            .unwrap();
        let edit_radius = 0.3;
        let bump = |q: [f64; 3], c: [f64; 3]| {
            let d = dist(q, c);
            if d < edit_radius {
                1.0 + 0.1 * (1.0 - d / edit_radius).powi(2)
            } else {
                1.0
            }
        };
        let pos_b: Vec<[f64; 3]> = a0
            .positions()
            .iter()
            .map(|&q| {
                let f = bump(q, c1) * bump(q, c2);
                [q[0] * f, q[1] * f, q[2] * f]
            })
            .collect();
        let mut b = a0.clone();
        b.set_positions(pos_b, Precision::F64).unwrap();
        let mut a = a0.clone();
        seal(&mut a, &keys, &p).unwrap();
        seal(&mut b, &keys, &p).unwrap();
        let from_b: Vec<bool> = a0
            .positions()
            .iter()
            .map(|&q| dist(q, c2) < 2.0 * edit_radius)
            .collect();
        let mixed: Vec<[f64; 3]> = (0..a.vertex_count())
            .map(|v| {
                if from_b[v] {
                    b.positions()[v]
                } else {
                    a.positions()[v]
                }
            })
            .collect();
        let differ = |m: &Mesh| {
            (0..m.vertex_count())
                .filter(|&v| m.positions()[v] != mixed[v])
                .count()
        };
        println!(
            "collage [{label}] version mixing: the result differs from sealed a at {} and from sealed b at {} of {} vertices",
            differ(&a),
            differ(&b),
            a.vertex_count()
        );
        collage(
            &format!("[{label}] second edit of b pasted into a (version mixing)"),
            &a,
            &b,
            &from_b,
            &keys,
            &p,
        );
    }
}
