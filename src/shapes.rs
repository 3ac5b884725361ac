//! Deterministic semi-regular meshes made in memory: for the demo, tests,
//! benchmarks and fuzzing. Each is a coarse mesh refined by 1-to-4 subdivision,
//! so its last level has exact subdivision connectivity.

use crate::mesh::Mesh;
use crate::params::Precision;
use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One level of 1-to-4 midpoint subdivision. Vertex order: the old vertices,
/// then one new vertex per edge in order of first appearance; `place` maps the
/// midpoint of (a, b) to the new vertex's position.
pub fn subdivide(
    positions: &[[f64; 3]],
    tris: &[[u32; 3]],
    mut place: impl FnMut([f64; 3], [f64; 3]) -> [f64; 3],
) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let mut pos = positions.to_vec();
    // Edge -> new vertex, by sorting (a, b, face, corner) records.
    let mut recs: Vec<(u32, u32, u32)> = Vec::with_capacity(tris.len() * 3);
    for (f, t) in tris.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            recs.push((a.min(b), a.max(b), (f * 3 + k) as u32));
        }
    }
    recs.sort_unstable_by_key(|r| (r.0, r.1, r.2));
    let mut mid = vec![0u32; tris.len() * 3];
    let mut order: Vec<(u32, u32, u32)> = Vec::new(); // (first slot, a, b)
    let mut i = 0;
    while i < recs.len() {
        let mut j = i;
        while j < recs.len() && recs[j].0 == recs[i].0 && recs[j].1 == recs[i].1 {
            j += 1;
        }
        order.push((recs[i].2, recs[i].0, recs[i].1));
        i = j;
    }
    order.sort_unstable();
    let mut id_of = std::collections::BTreeMap::new();
    for &(_, a, b) in &order {
        id_of.insert((a, b), pos.len() as u32);
        pos.push(place(positions[a as usize], positions[b as usize]));
    }
    for (slot, r) in recs.iter().enumerate() {
        let _ = slot;
        mid[r.2 as usize] = id_of[&(r.0, r.1)];
    }
    let mut out = Vec::with_capacity(tris.len() * 4);
    for (f, t) in tris.iter().enumerate() {
        let (ab, bc, ca) = (mid[f * 3], mid[f * 3 + 1], mid[f * 3 + 2]);
        out.push([t[0], ab, ca]);
        out.push([ab, t[1], bc]);
        out.push([ca, bc, t[2]]);
        out.push([ab, bc, ca]);
    }
    (pos, out)
}

/// Midpoint plus a smooth, deterministic offset of 4% of the edge length (a
/// displaced subdivision: non-zero wavelet coefficients of varied direction,
/// like real detail), for [`subdivide`]: the benchmarks' large meshes.
pub fn displaced_midpoint(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    let m = midpoint(a, b);
    let l = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2) + (b[2] - a[2]).powi(2)).sqrt();
    let s = 0.04 * l;
    [
        m[0] + s * (37.0 * m[1] + 11.0 * m[2] + 0.3).sin(),
        m[1] + s * (41.0 * m[2] + 13.0 * m[0] + 1.1).sin(),
        m[2] + s * (43.0 * m[0] + 17.0 * m[1] + 2.3).sin(),
    ]
}

fn midpoint(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        (a[0] + b[0]) / 2.0,
        (a[1] + b[1]) / 2.0,
        (a[2] + b[2]) / 2.0,
    ]
}

fn normalize(p: [f64; 3]) -> [f64; 3] {
    let n = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
    [p[0] / n, p[1] / n, p[2] / n]
}

/// A smooth random bump field on the unit sphere: sum of a few seeded waves.
fn bumps(seed: u64, amplitude: f64) -> impl Fn([f64; 3]) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut unit = move || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    let waves: Vec<([f64; 3], f64, f64)> = (0..6)
        .map(|i| {
            let d = normalize([unit() - 0.5, unit() - 0.5, unit() - 0.5]);
            let freq = 2.0 + 2.0 * i as f64 * unit();
            (d, freq, unit() * std::f64::consts::TAU)
        })
        .collect();
    move |p| {
        let s: f64 = waves
            .iter()
            .map(|(d, f, ph)| (f * (p[0] * d[0] + p[1] * d[1] + p[2] * d[2]) + ph).sin())
            .sum();
        amplitude * s / waves.len() as f64
    }
}

const ICO_T: [[u32; 3]; 20] = [
    [0, 11, 5],
    [0, 5, 1],
    [0, 1, 7],
    [0, 7, 10],
    [0, 10, 11],
    [1, 5, 9],
    [5, 11, 4],
    [11, 10, 2],
    [10, 7, 6],
    [7, 1, 8],
    [3, 9, 4],
    [3, 4, 2],
    [3, 2, 6],
    [3, 6, 8],
    [3, 8, 9],
    [4, 9, 5],
    [2, 4, 11],
    [6, 2, 10],
    [8, 6, 7],
    [9, 8, 1],
];

/// The 20 faces of [`icosphere`]'s base icosahedron (12 vertices).
pub fn icosahedron_faces() -> [[u32; 3]; 20] {
    ICO_T
}

fn icosahedron() -> Vec<[f64; 3]> {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|&p| normalize(p))
    .collect()
}

/// A bumpy sphere: icosahedron, `levels` subdivisions (each new vertex projected
/// onto the bumpy surface), radius 1 with relative bumps of `amplitude`.
/// 10 * 4^levels + 2 vertices; `levels` >= 1.
pub fn icosphere(levels: u32, amplitude: f64, seed: u64) -> Mesh {
    sphere_from(&icosahedron(), &ICO_T, levels, amplitude, seed)
}

/// Subdivided tetrahedron (4 vertices of valence 3), bumpy.
pub fn tetrasphere(levels: u32, amplitude: f64, seed: u64) -> Mesh {
    let base = [
        [1.0, 1.0, 1.0],
        [1.0, -1.0, -1.0],
        [-1.0, 1.0, -1.0],
        [-1.0, -1.0, 1.0],
    ];
    sphere_from(
        &base,
        &[[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]],
        levels,
        amplitude,
        seed,
    )
}

fn sphere_from(
    base: &[[f64; 3]],
    faces: &[[u32; 3]],
    levels: u32,
    amplitude: f64,
    seed: u64,
) -> Mesh {
    let f = bumps(seed, amplitude);
    let surface = |p: [f64; 3]| {
        let n = normalize(p);
        let r = 1.0 + f(n);
        [n[0] * r, n[1] * r, n[2] * r]
    };
    let mut pos: Vec<[f64; 3]> = base.iter().map(|&p| surface(p)).collect();
    let mut tris = faces.to_vec();
    for _ in 0..levels.max(1) {
        let (p, t) = subdivide(&pos, &tris, |a, b| surface(midpoint(a, b)));
        pos = p;
        tris = t;
    }
    Mesh::new(pos, tris, Precision::F64).expect("generated mesh is valid")
}

/// Subdivided octahedron (6 vertices of valence 4, all others 6), bumpy.
pub fn octasphere(levels: u32, amplitude: f64, seed: u64) -> Mesh {
    let base = [
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ];
    let faces = [
        [0, 2, 4],
        [2, 1, 4],
        [1, 3, 4],
        [3, 0, 4],
        [2, 0, 5],
        [1, 2, 5],
        [3, 1, 5],
        [0, 3, 5],
    ];
    sphere_from(&base, &faces, levels, amplitude, seed)
}

/// An open, wavy square patch: a coarse n x n grid (with alternating diagonals,
/// so it has irregular vertices) subdivided `levels` times.
pub fn patch(n: u32, levels: u32, amplitude: f64, seed: u64) -> Mesh {
    let f = bumps(seed, amplitude);
    let height = |x: f64, y: f64| f(normalize([x, y, 1.0])) * 1.0;
    let mut pos = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (i as f64 / n as f64, j as f64 / n as f64);
            pos.push([x, y, height(x, y)]);
        }
    }
    let id = |i: u32, j: u32| j * (n + 1) + i;
    let mut tris = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if (i + j) % 2 == 0 {
                tris.push([a, b, c]);
                tris.push([a, c, d]);
            } else {
                tris.push([a, b, d]);
                tris.push([b, c, d]);
            }
        }
    }
    for _ in 0..levels.max(1) {
        let (p, t) = subdivide(&pos, &tris, |a, b| {
            let m = midpoint(a, b);
            [m[0], m[1], height(m[0], m[1])]
        });
        pos = p;
        tris = t;
    }
    Mesh::new(pos, tris, Precision::F64).expect("generated mesh is valid")
}

/// A torus (genus 1) from a coarse nu x nv grid, subdivided `levels` times,
/// new vertices on the exact torus surface (radii 1 and 0.35) with bumps.
/// With `skew` the coarse grid's diagonals alternate, giving irregular vertices;
/// without, every vertex has valence 6 (an ambiguous decomposition).
pub fn torus(nu: u32, nv: u32, levels: u32, amplitude: f64, seed: u64, skew: bool) -> Mesh {
    let f = bumps(seed, amplitude);
    let (big, small) = (1.0, 0.35);
    let at = |u: f64, v: f64| {
        let r = small * (1.0 + f(normalize([u.cos(), u.sin(), v.sin() + 0.1])));
        [
            (big + r * v.cos()) * u.cos(),
            (big + r * v.cos()) * u.sin(),
            r * v.sin(),
        ]
    };
    // Parameters carried in a side table so midpoints are taken in (u, v).
    let mut uv = Vec::new();
    for j in 0..nv {
        for i in 0..nu {
            uv.push([
                std::f64::consts::TAU * i as f64 / nu as f64,
                std::f64::consts::TAU * j as f64 / nv as f64,
                0.0,
            ]);
        }
    }
    let id = |i: u32, j: u32| (j % nv) * nu + (i % nu);
    let mut tris = Vec::new();
    for j in 0..nv {
        for i in 0..nu {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if skew && (i + j) % 2 == 1 {
                tris.push([a, b, d]);
                tris.push([b, c, d]);
            } else {
                tris.push([a, b, c]);
                tris.push([a, c, d]);
            }
        }
    }
    let wrap_mid = |a: [f64; 3], b: [f64; 3]| {
        let tau = std::f64::consts::TAU;
        let mut m = [0.0; 3];
        for k in 0..2 {
            let mut d = b[k] - a[k];
            if d > tau / 2.0 {
                d -= tau;
            } else if d < -tau / 2.0 {
                d += tau;
            }
            m[k] = a[k] + d / 2.0;
        }
        m
    };
    for _ in 0..levels.max(1) {
        let (p, t) = subdivide(&uv, &tris, wrap_mid);
        uv = p;
        tris = t;
    }
    let pos = uv.iter().map(|p| at(p[0], p[1])).collect();
    Mesh::new(pos, tris, Precision::F64).expect("generated mesh is valid")
}

/// Two meshes side by side in one (two components).
pub fn union(a: &Mesh, b: &Mesh, offset: [f64; 3]) -> Mesh {
    let mut pos = a.positions().to_vec();
    let n = pos.len() as u32;
    pos.extend(
        b.positions()
            .iter()
            .map(|p| [p[0] + offset[0], p[1] + offset[1], p[2] + offset[2]]),
    );
    let mut tris = a.triangles().to_vec();
    tris.extend(b.triangles().iter().map(|t| [t[0] + n, t[1] + n, t[2] + n]));
    Mesh::new(pos, tris, Precision::F64).expect("union of valid meshes is valid")
}

/// The rotation matrix of a unit quaternion (x, y, z, w).
pub fn rotation_from_quaternion(q: [f64; 4]) -> [[f64; 3]; 3] {
    let [x, y, z, w] = q;
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - z * w),
            2.0 * (x * z + y * w),
        ],
        [
            2.0 * (x * y + z * w),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - x * w),
        ],
        [
            2.0 * (x * z - y * w),
            2.0 * (y * z + x * w),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

/// A rotation drawn uniformly from SO(3), given three uniforms in [0, 1)
/// (Shoemake's method), for tests and evaluations of rotation invariance.
pub fn uniform_rotation(u: [f64; 3]) -> [[f64; 3]; 3] {
    let tau = std::f64::consts::TAU;
    let (a, b) = ((1.0 - u[0]).sqrt(), u[0].sqrt());
    rotation_from_quaternion([
        a * (tau * u[1]).sin(),
        a * (tau * u[1]).cos(),
        b * (tau * u[2]).sin(),
        b * (tau * u[2]).cos(),
    ])
}
