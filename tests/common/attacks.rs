//! The connectivity attacks of the partial-decomposition tests (issue 13),
//! shared by tests/partial.rs (decomposition level) and
//! tests/connectivity_damage.rs (verification level): a flipped edge, a
//! deleted face, a hole, a remeshed patch, a patch stitched in from another
//! mesh. Each is chosen by a seed and reports which vertices it changed.
#![allow(clippy::needless_range_loop)]

use super::{below, rng};
use meshseal::{Mesh, Precision};
// Ordered maps and sets: the attacks must not depend on a per-process hash
// seed (a stitched patch once differed between runs).
use std::collections::{BTreeMap as HashMap, BTreeSet as HashSet};

/// No vertex (a new vertex's index in the intact mesh).
pub const NONE: u32 = u32::MAX;

/// A damaged mesh: which of its vertices were changed, and each vertex's index
/// in the intact mesh (NONE for new vertices).
pub struct Attack {
    pub mesh: Mesh,
    pub changed: Vec<u32>,
    pub old_of: Vec<u32>,
}

pub fn border_vertices(n: usize, tris: &[[u32; 3]]) -> Vec<bool> {
    let set: HashSet<(u32, u32)> = tris
        .iter()
        .flat_map(|t| (0..3).map(move |k| (t[k], t[(k + 1) % 3])))
        .collect();
    let mut b = vec![false; n];
    for &(u, v) in &set {
        if !set.contains(&(v, u)) {
            b[u as usize] = true;
            b[v as usize] = true;
        }
    }
    b
}

pub fn neighbours(n: usize, tris: &[[u32; 3]]) -> Vec<Vec<u32>> {
    let mut adj: Vec<Vec<u32>> = vec![Vec::new(); n];
    for t in tris {
        for k in 0..3 {
            adj[t[k] as usize].push(t[(k + 1) % 3]);
            adj[t[(k + 1) % 3] as usize].push(t[k]);
        }
    }
    for a in adj.iter_mut() {
        a.sort_unstable();
        a.dedup();
    }
    adj
}

/// Drop vertices without faces; `old_of` maps the kept ones back.
pub fn compact(pos: &[[f64; 3]], tris: &[[u32; 3]], old_of: &[u32]) -> (Mesh, Vec<u32>, Vec<u32>) {
    let mut used = vec![false; pos.len()];
    for t in tris {
        for &v in t {
            used[v as usize] = true;
        }
    }
    let mut new_of = vec![NONE; pos.len()];
    let mut p = Vec::new();
    let mut back = Vec::new();
    for v in 0..pos.len() {
        if used[v] {
            new_of[v] = p.len() as u32;
            p.push(pos[v]);
            back.push(old_of[v]);
        }
    }
    let t = tris.iter().map(|t| t.map(|v| new_of[v as usize])).collect();
    (Mesh::new(p, t, Precision::F64).unwrap(), back, new_of)
}

/// Flip one interior fine edge (no end on a border), chosen by `seed`.
pub fn flip(mesh: &Mesh, seed: u64) -> Attack {
    let tris = mesh.triangles();
    let n = mesh.vertex_count();
    let border = border_vertices(n, tris);
    let adj = neighbours(n, tris);
    let face_of: HashMap<(u32, u32), usize> = tris
        .iter()
        .enumerate()
        .flat_map(|(f, t)| (0..3).map(move |k| ((t[k], t[(k + 1) % 3]), f)))
        .collect();
    let mut r = rng(seed);
    loop {
        let f = below(&mut r, tris.len());
        let k = below(&mut r, 3);
        let t = tris[f];
        let (u, v, w) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
        let Some(&g) = face_of.get(&(v, u)) else {
            continue;
        };
        let x = *tris[g].iter().find(|&&x| x != u && x != v).unwrap();
        if [u, v, w, x].iter().any(|&y| border[y as usize])
            || adj[w as usize].contains(&x)
            || adj[u as usize].len() <= 3
            || adj[v as usize].len() <= 3
        {
            continue;
        }
        let mut out = tris.to_vec();
        out[f] = [w, u, x];
        out[g] = [x, v, w];
        return Attack {
            mesh: Mesh::new(mesh.positions().to_vec(), out, Precision::F64).unwrap(),
            changed: vec![u, v, w, x],
            old_of: (0..n as u32).collect(),
        };
    }
}

/// Delete one face whose vertices are all interior.
pub fn delete_face(mesh: &Mesh, seed: u64) -> Attack {
    let tris = mesh.triangles();
    let n = mesh.vertex_count();
    let border = border_vertices(n, tris);
    let mut r = rng(seed);
    loop {
        let f = below(&mut r, tris.len());
        if tris[f].iter().any(|&v| border[v as usize]) {
            continue;
        }
        let mut out = tris.to_vec();
        out.remove(f);
        return Attack {
            mesh: Mesh::new(mesh.positions().to_vec(), out, Precision::F64).unwrap(),
            changed: tris[f].to_vec(),
            old_of: (0..n as u32).collect(),
        };
    }
}

/// A disk of faces: the faces touching the vertices within `rings - 1` edges of
/// a random vertex, away from any border, whose rim is one simple loop.
/// Returns (patch faces, interior vertices, rim half-edges u -> v of patch faces).
pub fn disk(mesh: &Mesh, rings: usize, seed: u64) -> (Vec<usize>, Vec<u32>, Vec<(u32, u32)>) {
    let tris = mesh.triangles();
    let n = mesh.vertex_count();
    let border = border_vertices(n, tris);
    let adj = neighbours(n, tris);
    let mut r = rng(seed);
    'retry: loop {
        let s = below(&mut r, n) as u32;
        let mut dist = vec![usize::MAX; n];
        dist[s as usize] = 0;
        let mut q = vec![s];
        let mut i = 0;
        while i < q.len() {
            let v = q[i];
            i += 1;
            if dist[v as usize] + 1 < rings {
                for &w in &adj[v as usize] {
                    if dist[w as usize] == usize::MAX {
                        dist[w as usize] = dist[v as usize] + 1;
                        q.push(w);
                    }
                }
            }
        }
        let inner: HashSet<u32> = q.iter().copied().collect();
        let faces: Vec<usize> = (0..tris.len())
            .filter(|&f| tris[f].iter().any(|v| inner.contains(v)))
            .collect();
        let fset: HashSet<usize> = faces.iter().copied().collect();
        let half: HashSet<(u32, u32)> = faces
            .iter()
            .flat_map(|&f| (0..3).map(move |k| (tris[f][k], tris[f][(k + 1) % 3])))
            .collect();
        let rim: Vec<(u32, u32)> = half
            .iter()
            .copied()
            .filter(|&(u, v)| !half.contains(&(v, u)))
            .collect();
        for &f in &faces {
            if tris[f].iter().any(|&v| border[v as usize]) {
                continue 'retry;
            }
        }
        // One simple loop, and the interior is exactly the inner vertices.
        let mut next = HashMap::new();
        for &(u, v) in &rim {
            if next.insert(u, v).is_some() {
                continue 'retry;
            }
        }
        let mut u = rim[0].0;
        let mut len = 0;
        loop {
            u = next[&u];
            len += 1;
            if u == rim[0].0 {
                break;
            }
        }
        if len != rim.len() {
            continue 'retry;
        }
        // Vertices all of whose faces are in the patch (one pass over the faces).
        let mut outside = vec![false; n];
        let mut touches = vec![false; n];
        for (f, t) in tris.iter().enumerate() {
            for &v in t {
                touches[v as usize] = true;
                outside[v as usize] |= !fset.contains(&f);
            }
        }
        let interior: Vec<u32> = (0..n as u32)
            .filter(|&v| touches[v as usize] && !outside[v as usize])
            .collect();
        if interior.len() != inner.len() {
            continue 'retry;
        }
        return (faces, interior, rim);
    }
}

/// Follow rim half-edges into one loop.
pub fn rim_loop(rim: &[(u32, u32)]) -> Vec<u32> {
    let next: HashMap<u32, u32> = rim.iter().copied().collect();
    let mut out = vec![rim[0].0];
    loop {
        let v = next[out.last().unwrap()];
        if v == out[0] {
            return out;
        }
        out.push(v);
    }
}

/// Delete a disk of faces (and the vertices left without faces).
pub fn hole(mesh: &Mesh, rings: usize, seed: u64) -> Attack {
    let (faces, _, rim) = disk(mesh, rings, seed);
    let fset: HashSet<usize> = faces.into_iter().collect();
    let tris: Vec<[u32; 3]> = (0..mesh.face_count())
        .filter(|f| !fset.contains(f))
        .map(|f| mesh.triangles()[f])
        .collect();
    let id: Vec<u32> = (0..mesh.vertex_count() as u32).collect();
    let (m, old_of, new_of) = compact(mesh.positions(), &tris, &id);
    let changed = rim_loop(&rim).iter().map(|&v| new_of[v as usize]).collect();
    Attack {
        mesh: m,
        changed,
        old_of,
    }
}

/// Replace a disk by a fan around one new vertex (its interior vertices removed).
pub fn remesh(mesh: &Mesh, rings: usize, seed: u64) -> Attack {
    let (faces, interior, rim) = disk(mesh, rings, seed);
    let fset: HashSet<usize> = faces.into_iter().collect();
    let mut pos = mesh.positions().to_vec();
    let c = pos.len() as u32;
    let mut centre = [0.0; 3];
    for &v in &interior {
        for k in 0..3 {
            centre[k] += pos[v as usize][k] / interior.len() as f64;
        }
    }
    pos.push(centre);
    let mut tris: Vec<[u32; 3]> = (0..mesh.face_count())
        .filter(|f| !fset.contains(f))
        .map(|f| mesh.triangles()[f])
        .collect();
    tris.extend(rim.iter().map(|&(u, v)| [u, v, c]));
    let mut id: Vec<u32> = (0..mesh.vertex_count() as u32).collect();
    id.push(NONE);
    let (m, old_of, new_of) = compact(&pos, &tris, &id);
    let mut changed: Vec<u32> = rim_loop(&rim).iter().map(|&v| new_of[v as usize]).collect();
    changed.push(new_of[c as usize]);
    Attack {
        mesh: m,
        changed,
        old_of,
    }
}

/// Cut a disk out and stitch a disk of `other` into the hole with a band of
/// triangles between the two rims.
pub fn stitch(mesh: &Mesh, other: &Mesh, rings: usize, seed: u64) -> Attack {
    let (faces, _, rim) = disk(mesh, rings, seed);
    let fset: HashSet<usize> = faces.into_iter().collect();
    let host_loop: Vec<u32> = {
        // The hole's border half-edges run opposite to the rim half-edges.
        let rev: Vec<(u32, u32)> = rim.iter().map(|&(u, v)| (v, u)).collect();
        rim_loop(&rev)
    };
    let (ofaces, _, orim) = disk(other, rings, seed + 7);
    let mut pos = mesh.positions().to_vec();
    let base = pos.len() as u32;
    // Foreign vertices placed over the hole.
    let used: Vec<u32> = {
        let mut u: Vec<u32> = ofaces.iter().flat_map(|&f| other.triangles()[f]).collect();
        u.sort_unstable();
        u.dedup();
        u
    };
    let centroid = |vs: &[u32], p: &[[f64; 3]]| {
        let mut c = [0.0; 3];
        for &v in vs {
            for k in 0..3 {
                c[k] += p[v as usize][k] / vs.len() as f64;
            }
        }
        c
    };
    let radius = |vs: &[u32], p: &[[f64; 3]], c: [f64; 3]| {
        vs.iter()
            .map(|&v| {
                let q = p[v as usize];
                ((q[0] - c[0]).powi(2) + (q[1] - c[1]).powi(2) + (q[2] - c[2]).powi(2)).sqrt()
            })
            .sum::<f64>()
            / vs.len() as f64
    };
    let foreign_loop_old = rim_loop(&orim);
    let (ch, cf) = (
        centroid(&host_loop, mesh.positions()),
        centroid(&foreign_loop_old, other.positions()),
    );
    let scale = 0.8 * radius(&host_loop, mesh.positions(), ch)
        / radius(&foreign_loop_old, other.positions(), cf);
    let mut new_of = HashMap::new();
    for &v in &used {
        new_of.insert(v, pos.len() as u32);
        let p = other.positions()[v as usize];
        pos.push([
            ch[0] + scale * (p[0] - cf[0]),
            ch[1] + scale * (p[1] - cf[1]),
            ch[2] + scale * (p[2] - cf[2]),
        ]);
    }
    let mut tris: Vec<[u32; 3]> = (0..mesh.face_count())
        .filter(|f| !fset.contains(f))
        .map(|f| mesh.triangles()[f])
        .collect();
    tris.extend(
        ofaces
            .iter()
            .map(|&f| other.triangles()[f].map(|v| new_of[&v])),
    );
    // Zip host loop (forward) and foreign loop (backward).
    let h = &host_loop;
    let fl: Vec<u32> = foreign_loop_old.iter().map(|v| new_of[v]).collect();
    let (l1, l2) = (h.len(), fl.len());
    let (mut a, mut b) = (0usize, 0usize);
    let fj = |b: usize| fl[(l2 - b % l2) % l2];
    while a < l1 || b < l2 {
        let host = b == l2 || (a < l1 && (a + 1) * l2 <= (b + 1) * l1);
        if host {
            tris.push([h[(a + 1) % l1], h[a], fj(b)]);
            a += 1;
        } else {
            tris.push([h[a % l1], fj(b), fj(b + 1)]);
            b += 1;
        }
    }
    let mut id: Vec<u32> = (0..base).collect();
    id.extend(std::iter::repeat(NONE).take(pos.len() - base as usize));
    let (m, old_of, nw) = compact(&pos, &tris, &id);
    let mut changed: Vec<u32> = host_loop.iter().map(|&v| nw[v as usize]).collect();
    changed.extend(new_of.values().map(|&v| nw[v as usize]));
    changed.sort_unstable();
    Attack {
        mesh: m,
        changed,
        old_of,
    }
}

/// Ring distance (fine edges) of every vertex from a set.
pub fn ring_distance(mesh: &Mesh, from: &[u32]) -> Vec<u32> {
    let adj = neighbours(mesh.vertex_count(), mesh.triangles());
    let mut dist = vec![u32::MAX; mesh.vertex_count()];
    let mut q: Vec<u32> = from.to_vec();
    for &v in from {
        dist[v as usize] = 0;
    }
    let mut i = 0;
    while i < q.len() {
        let v = q[i];
        i += 1;
        for &w in &adj[v as usize] {
            if dist[w as usize] == u32::MAX {
                dist[w as usize] = dist[v as usize] + 1;
                q.push(w);
            }
        }
    }
    dist
}
