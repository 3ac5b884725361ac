//! Shared helpers of the integration tests: the shared meshes, a minimal OFF
//! reader (the CLI has the full one), shuffles and similarity transforms.
#![allow(dead_code, clippy::needless_range_loop)]

pub mod anywhere;

use meshseal::{Mesh, Precision};
use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub mod attacks;
use std::path::PathBuf;

/// ../shared/meshes, or None (with a printed reason) when it is absent.
pub fn meshes_dir() -> Option<PathBuf> {
    let dir = std::env::var_os("MESHSEAL_MESHES")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/meshes"));
    if dir.is_dir() {
        Some(dir)
    } else {
        eprintln!(
            "skipping: shared meshes not found at {} (set MESHSEAL_MESHES)",
            dir.display()
        );
        None
    }
}

/// Every .off file in the shared folder, smallest first.
pub fn shared_meshes() -> Vec<(String, Mesh)> {
    shared_mesh_files().iter().map(|p| named_off(p)).collect()
}

/// The paths of the .off files in the shared folder, smallest file first
/// (empty, with a printed reason, when the folder is absent).
pub fn shared_mesh_files() -> Vec<PathBuf> {
    let Some(dir) = meshes_dir() else {
        return Vec::new();
    };
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "off"))
        .collect();
    files.sort_by_key(|p| std::fs::metadata(p).map(|m| m.len()).unwrap_or(0));
    files
}

/// An .off file and its file name.
pub fn named_off(path: &std::path::Path) -> (String, Mesh) {
    (
        path.file_name().unwrap().to_string_lossy().into_owned(),
        read_off(path),
    )
}

pub fn shared_mesh(name: &str) -> Option<Mesh> {
    meshes_dir().map(|d| read_off(&d.join(name)))
}

/// The shared mesh `name` once subdivided with displaced midpoints (the
/// benchmarks' construction: a dense mesh whose siblings have near-equal
/// shapes), stored f32; None, with a printed reason, when it is absent.
pub fn subdivided_shared_mesh(name: &str) -> Option<Mesh> {
    let Some(base) = shared_mesh(name) else {
        println!("{name} not found (../shared/meshes): skipped");
        return None;
    };
    let (pos, tris) = meshseal::shapes::subdivide(
        base.positions(),
        base.triangles(),
        meshseal::shapes::displaced_midpoint,
    );
    Some(Mesh::new(pos, tris, Precision::F32).unwrap())
}

/// Minimal OFF reader: positions parsed as f64, precision F32 when every
/// coordinate is f32-exact.
pub fn read_off(path: &std::path::Path) -> Mesh {
    let text = std::fs::read_to_string(path).unwrap();
    let mut tok = text
        .lines()
        .map(|l| l.split('#').next().unwrap())
        .flat_map(|l| l.split_whitespace())
        .skip(1);
    let mut next = || tok.next().unwrap();
    let nv: usize = next().parse().unwrap();
    let nf: usize = next().parse().unwrap();
    let _: usize = next().parse().unwrap();
    let pos: Vec<[f64; 3]> = (0..nv)
        .map(|_| {
            [
                next().parse().unwrap(),
                next().parse().unwrap(),
                next().parse().unwrap(),
            ]
        })
        .collect();
    let tris: Vec<[u32; 3]> = (0..nf)
        .map(|_| {
            assert_eq!(next(), "3");
            [
                next().parse().unwrap(),
                next().parse().unwrap(),
                next().parse().unwrap(),
            ]
        })
        .collect();
    Mesh::new(pos, tris, Precision::F64).unwrap()
}

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

pub fn unit(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

pub fn below(rng: &mut ChaCha8Rng, n: usize) -> usize {
    (unit(rng) * n as f64) as usize % n.max(1)
}

/// Random permutation of 0..n.
pub fn permutation(rng: &mut ChaCha8Rng, n: usize) -> Vec<u32> {
    let mut p: Vec<u32> = (0..n as u32).collect();
    for i in (1..n).rev() {
        let j = below(rng, i + 1);
        p.swap(i, j);
    }
    p
}

/// Shuffle vertices (new index of old vertex v is perm[v]), faces, and rotate
/// each face's indices. Returns the mesh and the vertex permutation.
pub fn shuffle(mesh: &Mesh, seed: u64) -> (Mesh, Vec<u32>) {
    let mut r = rng(seed);
    let perm = permutation(&mut r, mesh.vertex_count());
    let mut pos = vec![[0.0; 3]; mesh.vertex_count()];
    for (v, p) in mesh.positions().iter().enumerate() {
        pos[perm[v] as usize] = *p;
    }
    let fperm = permutation(&mut r, mesh.face_count());
    let mut tris = vec![[0u32; 3]; mesh.face_count()];
    for (f, t) in mesh.triangles().iter().enumerate() {
        let k = below(&mut r, 3);
        let t = [
            perm[t[0] as usize],
            perm[t[1] as usize],
            perm[t[2] as usize],
        ];
        tris[fperm[f] as usize] = [t[k], t[(k + 1) % 3], t[(k + 2) % 3]];
    }
    (Mesh::new(pos, tris, mesh.precision()).unwrap(), perm)
}

/// A uniformly random rotation matrix (from a random unit quaternion).
pub fn random_rotation(r: &mut ChaCha8Rng) -> [[f64; 3]; 3] {
    meshseal::shapes::uniform_rotation([unit(r), unit(r), unit(r)])
}

/// p -> s * R p + t, computed in f64, stored at `prec`.
pub fn transform(mesh: &Mesh, rot: [[f64; 3]; 3], s: f64, t: [f64; 3], prec: Precision) -> Mesh {
    let pos = mesh
        .positions()
        .iter()
        .map(|p| {
            let mut q = [0.0; 3];
            for i in 0..3 {
                q[i] =
                    prec.round(s * (rot[i][0] * p[0] + rot[i][1] * p[1] + rot[i][2] * p[2]) + t[i]);
            }
            q
        })
        .collect();
    let mut m = mesh.clone();
    m.set_positions(pos, prec).unwrap();
    m
}

/// A random similarity: rotation, scale log-uniform in [smin, smax], translation
/// up to `reach` diagonals, stored at `prec`.
pub fn random_similarity(
    mesh: &Mesh,
    seed: u64,
    smin: f64,
    smax: f64,
    reach: f64,
    prec: Precision,
) -> Mesh {
    let mut r = rng(seed);
    let rot = random_rotation(&mut r);
    let s = (smin.ln() + unit(&mut r) * (smax.ln() - smin.ln())).exp();
    let d = mesh.diagonal() * s * reach * unit(&mut r);
    let dir = [unit(&mut r) - 0.5, unit(&mut r) - 0.5, unit(&mut r) - 0.5];
    let n = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
    transform(
        mesh,
        rot,
        s,
        [dir[0] / n * d, dir[1] / n * d, dir[2] / n * d],
        prec,
    )
}

/// About `fraction` of the vertices around a random seed vertex (breadth-first
/// over mesh edges), sorted.
pub fn patch(mesh: &Mesh, fraction: f64, seed: u64) -> Vec<u32> {
    let n = mesh.vertex_count();
    let want = ((n as f64 * fraction).ceil() as usize).clamp(1, n);
    let mut adj: Vec<Vec<u32>> = vec![Vec::new(); n];
    for t in mesh.triangles() {
        for k in 0..3 {
            adj[t[k] as usize].push(t[(k + 1) % 3]);
            adj[t[(k + 1) % 3] as usize].push(t[k]);
        }
    }
    let mut r = rng(seed);
    let start = below(&mut r, n) as u32;
    let mut seen = vec![false; n];
    let mut out = vec![start];
    seen[start as usize] = true;
    let mut i = 0;
    while out.len() < want && i < out.len() {
        let v = out[i];
        i += 1;
        for &w in &adj[v as usize] {
            if !seen[w as usize] && out.len() < want {
                seen[w as usize] = true;
                out.push(w);
            }
        }
    }
    out.sort_unstable();
    out
}

/// Uniform noise in [-amp, amp] per coordinate on the given vertices, stored at `prec`.
pub fn noise(mesh: &Mesh, verts: &[u32], amp: f64, seed: u64, prec: Precision) -> Mesh {
    let mut r = rng(seed);
    let mut pos = mesh.positions().to_vec();
    for &v in verts {
        for k in 0..3 {
            pos[v as usize][k] = prec.round(pos[v as usize][k] + amp * (2.0 * unit(&mut r) - 1.0));
        }
    }
    let mut m = mesh.clone();
    m.set_positions(pos, prec).unwrap();
    m
}

/// Share of `verts` flagged invalid by a report.
pub fn flagged_share(report: &meshseal::Report, verts: &[u32]) -> f64 {
    verts
        .iter()
        .filter(|&&v| !report.vertex_valid[v as usize])
        .count() as f64
        / verts.len().max(1) as f64
}

/// A number from the environment (an ignored sweep's size), or `default`.
pub fn env_u64(key: &str, default: u64) -> u64 {
    std::env::var(key)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}
