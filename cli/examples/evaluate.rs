//! Tamper evaluation (issue 6): distortion, content-preserving operations and
//! attacks on every shared mesh plus two generated ones.
//!
//! cargo run --release -p meshseal-cli --example evaluate -- [--quick] [--out DIR]
//!
//! Full run: tables to EVALUATION.md (repo root), pictures to DIR
//! (default docs/evaluation/). --quick: two small meshes, few trials, report
//! into DIR only, exit status 1 when a content-preserving row (calibrated
//! parameters) flags a vertex or fails, so CI catches regressions.

#![allow(clippy::needless_range_loop)]

use meshseal::{shapes, Error, KeySet, Mesh, Params, Precision, Primitives, Report};
use meshseal_cli::commands::{map_colors, mesh_from_raw};
use meshseal_cli::io::{self, Format, MeshOut, Stored, WriteOptions};
use meshseal_cli::render;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

// ---------------------------------------------------------------- random

/// SplitMix64: small, seedable, no dependency.
struct Rng(u64);
impl Rng {
    fn new(seed: u64) -> Rng {
        Rng(seed ^ 0x9E37_79B9_7F4A_7C15)
    }
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn sym(&mut self) -> f64 {
        2.0 * self.unit() - 1.0
    }
    fn below(&mut self, n: usize) -> usize {
        ((self.unit() * n as f64) as usize).min(n.saturating_sub(1))
    }
    fn perm(&mut self, n: usize) -> Vec<u32> {
        let mut p: Vec<u32> = (0..n as u32).collect();
        for i in (1..n).rev() {
            p.swap(i, self.below(i + 1));
        }
        p
    }
    fn dir(&mut self) -> [f64; 3] {
        loop {
            let d = [self.sym(), self.sym(), self.sym()];
            let n = dot(d, d).sqrt();
            if n > 0.1 && n <= 1.0 {
                return scale(d, 1.0 / n);
            }
        }
    }
}

// ---------------------------------------------------------------- vectors

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

// ---------------------------------------------------------------- mesh helpers

fn with_positions(m: &Mesh, pos: Vec<[f64; 3]>, prec: Precision) -> Mesh {
    let pos = pos.into_iter().map(|p| p.map(|x| prec.round(x))).collect();
    let mut out = m.clone();
    out.set_positions(pos, prec).expect("finite positions");
    out
}

fn adjacency(n: usize, tris: &[[u32; 3]]) -> Vec<Vec<u32>> {
    let mut adj: Vec<Vec<u32>> = vec![Vec::new(); n];
    for t in tris {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            adj[a as usize].push(b);
            adj[b as usize].push(a);
        }
    }
    for a in adj.iter_mut() {
        a.sort_unstable();
        a.dedup();
    }
    adj
}

/// About `fraction` of the vertices, breadth-first around a random vertex.
fn patch(adj: &[Vec<u32>], fraction: f64, rng: &mut Rng) -> Vec<u32> {
    let n = adj.len();
    let want = ((n as f64 * fraction).ceil() as usize).clamp(1, n);
    let start = rng.below(n) as u32;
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
    out
}

fn centroid_and_radius(pos: &[[f64; 3]]) -> ([f64; 3], f64) {
    let mut c = [0.0; 3];
    for p in pos {
        c = add(c, *p);
    }
    c = scale(c, 1.0 / pos.len() as f64);
    let r = pos.iter().map(|p| norm(sub(*p, c))).sum::<f64>() / pos.len() as f64;
    (c, r)
}

fn vertex_normals(pos: &[[f64; 3]], tris: &[[u32; 3]]) -> Vec<[f64; 3]> {
    let mut n = vec![[0.0; 3]; pos.len()];
    for t in tris {
        let [a, b, c] = t.map(|i| pos[i as usize]);
        let f = cross(sub(b, a), sub(c, a));
        for &i in t {
            n[i as usize] = add(n[i as usize], f);
        }
    }
    n.into_iter()
        .map(|v| {
            let l = norm(v);
            if l > 0.0 {
                scale(v, 1.0 / l)
            } else {
                v
            }
        })
        .collect()
}

fn rotation(rng: &mut Rng) -> [[f64; 3]; 3] {
    meshseal::shapes::uniform_rotation([rng.unit(), rng.unit(), rng.unit()])
}

/// p -> s R p + t in f64, stored f32.
fn similarity(m: &Mesh, rot: [[f64; 3]; 3], s: f64, t: [f64; 3]) -> Mesh {
    let pos = m
        .positions()
        .iter()
        .map(|p| {
            let mut q = [0.0; 3];
            for i in 0..3 {
                q[i] = s * dot(rot[i], *p) + t[i];
            }
            q
        })
        .collect();
    with_positions(m, pos, Precision::F32)
}

const IDENTITY: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// Vertex permutation (new index of old v is perm[v]), face permutation,
/// rotation of each face's indices; each optional.
fn reorder(m: &Mesh, verts: bool, faces: bool, rotate: bool, rng: &mut Rng) -> Mesh {
    let n = m.vertex_count();
    let perm: Vec<u32> = if verts {
        rng.perm(n)
    } else {
        (0..n as u32).collect()
    };
    let mut pos = vec![[0.0; 3]; n];
    for (v, p) in m.positions().iter().enumerate() {
        pos[perm[v] as usize] = *p;
    }
    let nf = m.face_count();
    let fperm: Vec<u32> = if faces {
        rng.perm(nf)
    } else {
        (0..nf as u32).collect()
    };
    let mut tris = vec![[0u32; 3]; nf];
    for (f, t) in m.triangles().iter().enumerate() {
        let k = if rotate { 1 + rng.below(2) } else { 0 };
        let t = t.map(|i| perm[i as usize]);
        tris[fperm[f] as usize] = [t[k], t[(k + 1) % 3], t[(k + 2) % 3]];
    }
    Mesh::new(pos, tris, m.precision()).expect("reordered mesh is valid")
}

// ---------------------------------------------------------------- surface distance

fn closest_on_triangle(p: [f64; 3], a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f64; 3] {
    // Ericson, Real-Time Collision Detection, 5.1.5.
    let ab = sub(b, a);
    let ac = sub(c, a);
    let ap = sub(p, a);
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = sub(p, b);
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return add(a, scale(ab, d1 / (d1 - d3)));
    }
    let cp = sub(p, c);
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return add(a, scale(ac, d2 / (d2 - d6)));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return add(b, scale(sub(c, b), (d4 - d3) / ((d4 - d3) + (d5 - d6))));
    }
    let denom = 1.0 / (va + vb + vc);
    add(a, add(scale(ab, vb * denom), scale(ac, vc * denom)))
}

/// Uniform grid of the triangles of a mesh (each in every cell its bbox meets).
struct Grid<'a> {
    pos: &'a [[f64; 3]],
    tris: &'a [[u32; 3]],
    lo: [f64; 3],
    cell: f64,
    dims: [usize; 3],
    cells: Vec<Vec<u32>>,
}

impl<'a> Grid<'a> {
    fn new(pos: &'a [[f64; 3]], tris: &'a [[u32; 3]]) -> Grid<'a> {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in pos {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let mut edge = 0.0;
        for t in tris {
            edge += norm(sub(pos[t[0] as usize], pos[t[1] as usize]));
        }
        let cell = (2.0 * edge / tris.len() as f64).max(1e-12);
        let dims = [0, 1, 2].map(|k| (((hi[k] - lo[k]) / cell) as usize + 1).min(512));
        let mut g = Grid {
            pos,
            tris,
            lo,
            cell,
            dims,
            cells: vec![Vec::new(); dims[0] * dims[1] * dims[2]],
        };
        for (f, t) in tris.iter().enumerate() {
            let mut a = [usize::MAX; 3];
            let mut b = [0; 3];
            for &i in t {
                let c = g.coord(pos[i as usize]);
                for k in 0..3 {
                    a[k] = a[k].min(c[k]);
                    b[k] = b[k].max(c[k]);
                }
            }
            for x in a[0]..=b[0] {
                for y in a[1]..=b[1] {
                    for z in a[2]..=b[2] {
                        let i = g.index([x, y, z]);
                        g.cells[i].push(f as u32);
                    }
                }
            }
        }
        g
    }
    fn coord(&self, p: [f64; 3]) -> [usize; 3] {
        [0, 1, 2]
            .map(|k| (((p[k] - self.lo[k]) / self.cell).max(0.0) as usize).min(self.dims[k] - 1))
    }
    fn index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }
    /// Distance to the nearest triangle, searching rings of cells until the
    /// best distance found is within the searched radius.
    fn distance(&self, p: [f64; 3]) -> f64 {
        let c = self.coord(p);
        let mut best = f64::INFINITY;
        let max_ring = *self.dims.iter().max().unwrap();
        for ring in 0..=max_ring {
            for x in c[0].saturating_sub(ring)..=(c[0] + ring).min(self.dims[0] - 1) {
                for y in c[1].saturating_sub(ring)..=(c[1] + ring).min(self.dims[1] - 1) {
                    for z in c[2].saturating_sub(ring)..=(c[2] + ring).min(self.dims[2] - 1) {
                        let on_shell = x.abs_diff(c[0]) == ring
                            || y.abs_diff(c[1]) == ring
                            || z.abs_diff(c[2]) == ring;
                        if !on_shell {
                            continue;
                        }
                        for &f in &self.cells[self.index([x, y, z])] {
                            let t = self.tris[f as usize];
                            let q = closest_on_triangle(
                                p,
                                self.pos[t[0] as usize],
                                self.pos[t[1] as usize],
                                self.pos[t[2] as usize],
                            );
                            best = best.min(norm(sub(p, q)));
                        }
                    }
                }
            }
            if best <= ring as f64 * self.cell {
                break;
            }
        }
        best
    }
}

/// Mean distance of `samples` area-uniform points of `sealed` to the surface
/// of `original`, over the original's bbox diagonal.
fn surface_distance(original: &Mesh, sealed: &Mesh, samples: usize, seed: u64) -> f64 {
    let grid = Grid::new(original.positions(), original.triangles());
    let pos = sealed.positions();
    let tris = sealed.triangles();
    let mut cum = Vec::with_capacity(tris.len());
    let mut total = 0.0;
    for t in tris {
        let [a, b, c] = t.map(|i| pos[i as usize]);
        total += 0.5 * norm(cross(sub(b, a), sub(c, a)));
        cum.push(total);
    }
    let mut rng = Rng::new(seed);
    let mut sum = 0.0;
    for _ in 0..samples {
        let u = rng.unit() * total;
        let f = cum.partition_point(|&x| x < u).min(tris.len() - 1);
        let [a, b, c] = tris[f].map(|i| pos[i as usize]);
        let (mut r1, mut r2) = (rng.unit(), rng.unit());
        if r1 + r2 > 1.0 {
            r1 = 1.0 - r1;
            r2 = 1.0 - r2;
        }
        let p = add(a, add(scale(sub(b, a), r1), scale(sub(c, a), r2)));
        sum += grid.distance(p);
    }
    sum / samples as f64 / original.diagonal()
}

// ---------------------------------------------------------------- outcomes

/// What verification said about an attacked mesh.
struct Outcome {
    text_authentic: String,
    modified: usize,
    flagged_modified: usize,
    untouched: usize,
    flagged_untouched: usize,
    near: usize,
}

fn error_text(e: &Error) -> String {
    match e {
        Error::NotSemiRegular(_) => "error: not semi-regular".into(),
        other => format!("error: {}", other.code().name()),
    }
}

/// Compare the verdict with the set of modified vertices (indices of `attacked`).
fn judge(r: &Report, modified: &[bool], adj: &[Vec<u32>]) -> Outcome {
    let mut o = Outcome {
        text_authentic: if r.authentic {
            "yes".into()
        } else {
            "no".into()
        },
        modified: 0,
        flagged_modified: 0,
        untouched: 0,
        flagged_untouched: 0,
        near: 0,
    };
    for (v, &m) in modified.iter().enumerate() {
        let bad = !r.vertex_valid[v];
        if m {
            o.modified += 1;
            o.flagged_modified += bad as usize;
        } else {
            o.untouched += 1;
            if bad {
                o.flagged_untouched += 1;
                if adj[v].iter().any(|&w| modified[w as usize]) {
                    o.near += 1;
                }
            }
        }
    }
    o
}

fn pct(a: usize, b: usize) -> String {
    if b == 0 {
        "-".into()
    } else {
        format!("{:.1}%", 100.0 * a as f64 / b as f64)
    }
}

fn modified_mask(a: &Mesh, b: &Mesh) -> Vec<bool> {
    a.positions()
        .iter()
        .zip(b.positions())
        .map(|(p, q)| p != q)
        .collect()
}

// ---------------------------------------------------------------- the run

struct Config {
    quick: bool,
    content_trials: usize,
    vertex_trials_budget: usize,
    samples: usize,
}

struct Tables {
    distortion: String,
    content: String,
    attacks: String,
    single: String,
    pictures: Vec<(String, String)>,
    /// Content-preserving rows (calibrated) that flagged a vertex or failed.
    content_failures: Vec<String>,
    /// Rows where meshseal falls short (of the paper or of "caught and located"),
    /// each with a sentence on why.
    shortfalls: Vec<String>,
    notes: Vec<String>,
}

fn key() -> KeySet {
    let mut s = [0u8; 32];
    for (i, b) in s.iter_mut().enumerate() {
        *b = (i as u8).wrapping_mul(37).wrapping_add(11);
    }
    KeySet::from_secret(s)
}

/// The default seal for float64 storage (the paper's setting: issue 17 asks
/// for its Fig. 4 rows).
fn calibrated_f64() -> Params {
    Params {
        target_precision: Precision::F64,
        ..Params::calibrated()
    }
}

fn paper_f32() -> Params {
    Params {
        target_precision: Precision::F32,
        ..Params::paper()
    }
}

fn load_meshes(quick: bool) -> Vec<(String, Mesh)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/meshes");
    let mut out = Vec::new();
    if dir.is_dir() {
        let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
            .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).collect())
            .unwrap_or_default();
        files.retain(|p| Format::from_path(p).is_some());
        files.sort_by_key(|p| std::fs::metadata(p).map(|m| m.len()).unwrap_or(0));
        for p in files {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            if quick && name != "wtt_cut_ico_645.off" && name != "wtt_bunny_16386.off" {
                continue;
            }
            match io::read_mesh(&p)
                .map_err(|e| e.to_string())
                .and_then(|raw| mesh_from_raw(raw, &name).map_err(|e| e.to_string()))
            {
                Ok(m) => out.push((name, m)),
                Err(e) => println!("skipping {name}: {e}"),
            }
        }
    } else {
        println!("skipping the shared meshes: {} not found", dir.display());
    }
    if !quick || out.len() < 2 {
        out.push((
            "icosphere(5, 0.05, 1)".into(),
            shapes::icosphere(5, 0.05, 1),
        ));
        out.push((
            "torus(24, 12, 2, 0.05, 3)".into(),
            shapes::torus(24, 12, 2, 0.05, 3, false),
        ));
    }
    if quick {
        out.truncate(2);
    }
    out
}

fn run_mesh(
    name: &str,
    original: &Mesh,
    cfg: &Config,
    keys: &KeySet,
    t: &mut Tables,
    out_dir: &Path,
) {
    let started = Instant::now();
    let n = original.vertex_count();
    let mut sealed_cal = None;
    let mut sealed_f64 = None;
    let presets: Vec<(&str, Params)> = if cfg.quick {
        vec![("calibrated", Params::calibrated())]
    } else {
        vec![
            ("calibrated", Params::calibrated()),
            ("calibrated (f64)", calibrated_f64()),
            ("paper (f32)", paper_f32()),
        ]
    };
    for (pname, params) in &presets {
        let mut m = original.clone();
        let stats = match meshseal::seal(&mut m, keys, params) {
            Ok(s) => s,
            Err(e) => {
                let _ = writeln!(
                    t.distortion,
                    "| {name} | {n} | {pname} | {} | | | |",
                    error_text(&e)
                );
                t.notes
                    .push(format!("{name}, {pname}: sealing failed: {e}"));
                if *pname == "calibrated" {
                    t.content_failures
                        .push(format!("{name}: calibrated seal failed: {e}"));
                }
                continue;
            }
        };
        let sd = surface_distance(original, &m, cfg.samples, 17);
        if *pname == "calibrated" && stats.rms_displacement > 1.1e-4 {
            t.shortfalls.push(format!(
                "{name}: RMS displacement {:.2e} of the diagonal is above the paper's 1.1e-4: steps are \
                 relative to the local coarse edge length, and this mesh's coarse edges are long against \
                 its diagonal (the step ladder stops where the float32 budget does).",
                stats.rms_displacement
            ));
        }
        let _ = writeln!(
            t.distortion,
            "| {name} | {n} | {pname} | {} | {:.2e} | {:.2e} | {:.2e} |",
            stats.edges_sealed, stats.max_displacement, stats.rms_displacement, sd
        );
        // An f64 seal is for float64 storage: its rows here are distortion
        // and the attacks below (the content trials store float32).
        if *pname != "calibrated (f64)" {
            content_rows(name, pname, &m, params, keys, cfg, t);
        }
        if *pname == "calibrated" {
            sealed_cal = Some(m);
        } else if *pname == "calibrated (f64)" {
            sealed_f64 = Some(m);
        }
    }
    if let Some(m) = sealed_cal {
        let f32 = Precision::F32;
        attack_rows(name, &m, &Params::calibrated(), f32, keys, cfg, t, out_dir);
        single_vertex_rows(name, original, &m, keys, cfg, t);
    }
    if let Some(m) = sealed_f64 {
        // Stored as float64 (an f64 seal is not meant to survive float32).
        let label = format!("{name} (f64 seal)");
        let f64 = Precision::F64;
        attack_rows(&label, &m, &calibrated_f64(), f64, keys, cfg, t, out_dir);
    }
    println!("{name}: {:.1} s", started.elapsed().as_secs_f64());
}

fn content_rows(
    name: &str,
    pname: &str,
    sealed: &Mesh,
    params: &Params,
    keys: &KeySet,
    cfg: &Config,
    t: &mut Tables,
) {
    let diag = sealed.diagonal();
    // The default translation budget, in diagonals of the (scaled) mesh.
    let budget = Params::default().translation_budget;
    let mut rng = Rng::new(0xC0FFEE);
    type Op<'a> = Box<dyn Fn(&mut Rng) -> Result<Mesh, String> + 'a>;
    let mut ops: Vec<(String, usize, Op)> = vec![
        (
            "identity".into(),
            1,
            Box::new(|_r: &mut Rng| Ok(sealed.clone())),
        ),
        (
            "vertex shuffle".into(),
            cfg.content_trials,
            Box::new(|r: &mut Rng| Ok(reorder(sealed, true, false, false, r))),
        ),
        (
            "face shuffle".into(),
            cfg.content_trials,
            Box::new(|r: &mut Rng| Ok(reorder(sealed, false, true, false, r))),
        ),
        (
            "face index rotation".into(),
            cfg.content_trials,
            Box::new(|r: &mut Rng| Ok(reorder(sealed, false, false, true, r))),
        ),
        (
            "random rotation (f32)".into(),
            cfg.content_trials,
            Box::new(|r: &mut Rng| Ok(similarity(sealed, rotation(r), 1.0, [0.0; 3]))),
        ),
        (
            // The keyed seal's default translation budget (beyond it a copy
            // may be indeterminate, by design).
            format!("translation up to {budget} diagonals (f32)"),
            cfg.content_trials,
            Box::new(move |r: &mut Rng| {
                let d = r.dir();
                Ok(similarity(
                    sealed,
                    IDENTITY,
                    1.0,
                    scale(d, budget * diag * r.unit()),
                ))
            }),
        ),
        (
            "uniform scaling 1e-3..1e3 (f32)".into(),
            cfg.content_trials,
            Box::new(|r: &mut Rng| {
                let s = (1e-3f64.ln() + r.unit() * (1e6f64.ln())).exp();
                Ok(similarity(sealed, IDENTITY, s, [0.0; 3]))
            }),
        ),
        (
            "shuffles + rotation + scaling + translation (f32)".into(),
            cfg.content_trials,
            Box::new(move |r: &mut Rng| {
                let s = (1e-2f64.ln() + r.unit() * (1e4f64.ln())).exp();
                let rot = rotation(r);
                let d = r.dir();
                // Within the budget too: beyond it a copy may read indeterminate.
                let m = similarity(sealed, rot, s, scale(d, budget * diag * s * r.unit()));
                Ok(reorder(&m, true, true, true, r))
            }),
        ),
    ];
    for (fmt, fname) in [
        (Format::Off, "OFF"),
        (Format::Ply, "PLY"),
        (Format::Obj, "OBJ"),
    ] {
        for (stored, sname) in [(Stored::F32, "f32"), (Stored::F64, "f64")] {
            ops.push((
                format!("file round trip {fname} {sname}"),
                1,
                Box::new(move |_r: &mut Rng| {
                    let out = MeshOut {
                        positions: sealed.positions(),
                        triangles: sealed.triangles(),
                        stored,
                        colors: None,
                    };
                    let bytes = io::encode_mesh(&out, fmt, WriteOptions::default());
                    let raw = io::parse_mesh(&bytes, fmt, "round-trip")?;
                    mesh_from_raw(raw, "round-trip").map_err(|e| e.to_string())
                }),
            ));
        }
    }
    for (label, trials, op) in ops {
        let mut authentic = 0;
        let mut flagged = 0;
        let mut tol = 0;
        let mut err = None;
        for _ in 0..trials {
            match op(&mut rng)
                .and_then(|m| meshseal::verify(&m, keys, params).map_err(|e| error_text(&e)))
            {
                Ok(r) => {
                    authentic += r.authentic as usize;
                    flagged = flagged.max(r.invalid_vertex_count());
                    tol = tol.max(r.edges_needing_tolerance);
                }
                Err(e) => err = Some(e),
            }
        }
        let verdict = match &err {
            Some(e) => e.clone(),
            None => format!("{authentic}/{trials}"),
        };
        let _ = writeln!(
            t.content,
            "| {name} | {pname} | {label} | {verdict} | {flagged} ({}) | {tol} |",
            pct(flagged, sealed.vertex_count())
        );
        if pname == "calibrated" && (err.is_some() || authentic < trials) {
            t.content_failures.push(format!(
                "{name}: {label}: {verdict}, up to {flagged} vertices flagged"
            ));
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn attack_row(
    t: &mut Tables,
    name: &str,
    label: &str,
    sealed: &Mesh,
    attacked: &Mesh,
    params: &Params,
    keys: &KeySet,
    adj: &[Vec<u32>],
) -> Option<Report> {
    let modified = modified_mask(sealed, attacked);
    match meshseal::verify(attacked, keys, params) {
        Ok(r) => {
            let o = judge(&r, &modified, adj);
            push_outcome(t, name, label, &o);
            Some(r)
        }
        Err(e) => {
            let _ = writeln!(
                t.attacks,
                "| {name} | {label} | {} (caught) | {} | | | |",
                error_text(&e),
                modified.iter().filter(|&&m| m).count()
            );
            None
        }
    }
}

fn push_outcome(t: &mut Tables, name: &str, label: &str, o: &Outcome) {
    let share = o.flagged_modified as f64 / o.modified.max(1) as f64;
    if o.modified > 0 && (o.text_authentic == "yes" || share < 0.9) {
        let why = if label.contains("3e-6") || label.contains("1e-5") {
            "the move is below the sensitivity floor: it stays inside most edges' keyed cells, \
             which are sized to survive float32 storage anywhere within the translation budget \
             (the f64 seal's rows catch it)"
        } else if label.contains("pull") || label.contains("smoothing") {
            "a smooth change moves neighbouring vertices together, and a wavelet coefficient only \
             measures an odd vertex's deviation from its coarse edge's midpoint: where that barely \
             changes, the edge stays valid"
        } else {
            "the change is small against this mesh's keyed cells"
        };
        t.shortfalls.push(format!(
            "{name}, {label}: {}, {} of the modified vertices flagged; {why}.",
            if o.text_authentic == "yes" {
                "verified authentic"
            } else {
                "caught"
            },
            pct(o.flagged_modified, o.modified)
        ));
    }
    let _ = writeln!(
        t.attacks,
        "| {name} | {label} | {} | {} | {} | {} | {} |",
        o.text_authentic,
        o.modified,
        pct(o.flagged_modified, o.modified),
        pct(o.flagged_untouched, o.untouched),
        if o.flagged_untouched == 0 {
            "-".into()
        } else {
            format!("{}/{}", o.near, o.flagged_untouched)
        }
    );
}

fn picture(t: &mut Tables, out_dir: &Path, file: &str, caption: String, mesh: &Mesh, r: &Report) {
    let colors = map_colors(r);
    let img = render::render_views(mesh.positions(), mesh.triangles(), &colors, 200);
    let path = out_dir.join(file);
    match render::write_png(&path, &img) {
        Ok(()) => t.pictures.push((file.to_string(), caption)),
        Err(e) => t.notes.push(format!("picture {file}: {e}")),
    }
}

// One table's rows, its inputs are the rows' own.
#[allow(clippy::too_many_arguments)]
fn attack_rows(
    name: &str,
    sealed: &Mesh,
    params: &Params,
    store: Precision,
    keys: &KeySet,
    cfg: &Config,
    t: &mut Tables,
    out_dir: &Path,
) {
    let pos = sealed.positions();
    let tris = sealed.triangles();
    let n = pos.len();
    let adj = adjacency(n, tris);
    let (_, radius) = centroid_and_radius(pos);
    let draw =
        !name.contains("f64") && name.contains("bunny") && (cfg.quick || name.contains("remesh"));
    let mut rng = Rng::new(0xA77AC);
    let amps: &[f64] = &[3e-6, 1e-5, 1e-4, 1e-3];

    // Uniform noise on a patch and on the whole mesh.
    for (frac, what) in [(0.01, "patch 1%"), (0.10, "patch 10%"), (1.0, "whole mesh")] {
        let verts = if frac < 1.0 {
            patch(&adj, frac, &mut rng)
        } else {
            (0..n as u32).collect()
        };
        for &a in amps {
            let mut p = pos.to_vec();
            for &v in &verts {
                for k in 0..3 {
                    p[v as usize][k] += a * radius * rng.sym();
                }
            }
            let m = with_positions(sealed, p, store);
            let label = format!("noise {a:.0e} on {what}");
            let r = attack_row(t, name, &label, sealed, &m, params, keys, &adj);
            if draw && frac == 0.10 && a == 1e-4 {
                if let Some(r) = r {
                    picture(
                        t,
                        out_dir,
                        "noise_patch.png",
                        format!("{name}: uniform noise 1e-4 R on a 10% patch"),
                        &m,
                        &r,
                    );
                }
            }
        }
    }

    // Smooth local deformation: pull a 5% patch along the normal of its centre.
    {
        let verts = patch(&adj, 0.05, &mut rng);
        let c = pos[verts[0] as usize];
        let normal = vertex_normals(pos, tris)[verts[0] as usize];
        let rho = verts
            .iter()
            .map(|&v| norm(sub(pos[v as usize], c)))
            .fold(0.0, f64::max)
            .max(1e-12);
        let h = 1e-3 * radius;
        let mut p = pos.to_vec();
        for &v in &verts {
            let d = norm(sub(pos[v as usize], c)) / rho;
            let w = (1.0 - d * d).max(0.0).powi(2);
            p[v as usize] = add(p[v as usize], scale(normal, h * w));
        }
        let m = with_positions(sealed, p, store);
        attack_row(
            t,
            name,
            "smooth pull of a 5% patch, 1e-3 R along the normal",
            sealed,
            &m,
            params,
            keys,
            &adj,
        );
    }

    // Laplacian smoothing.
    for iters in [1, 5, 10] {
        let mut p = pos.to_vec();
        for _ in 0..iters {
            let q = p.clone();
            for v in 0..n {
                if adj[v].is_empty() {
                    continue;
                }
                let mut avg = [0.0; 3];
                for &w in &adj[v] {
                    avg = add(avg, q[w as usize]);
                }
                avg = scale(avg, 1.0 / adj[v].len() as f64);
                p[v] = add(q[v], scale(sub(avg, q[v]), 0.03));
            }
        }
        let m = with_positions(sealed, p, store);
        let label = format!("Laplacian smoothing lambda 0.03, {iters} iteration(s)");
        let r = attack_row(t, name, &label, sealed, &m, params, keys, &adj);
        if draw && iters == 1 {
            if let Some(r) = r {
                picture(
                    t,
                    out_dir,
                    "smoothing.png",
                    format!("{name}: one Laplacian smoothing step, lambda 0.03"),
                    &m,
                    &r,
                );
            }
        }
    }

    // Quantization over the bounding box.
    let (lo, hi) = sealed.bbox();
    for bits in [8, 10, 12, 14] {
        let levels = ((1u64 << bits) - 1) as f64;
        let p = pos
            .iter()
            .map(|q| {
                [0, 1, 2].map(|k| {
                    let ext = (hi[k] - lo[k]).max(1e-30);
                    lo[k] + ((q[k] - lo[k]) / ext * levels).round() * ext / levels
                })
            })
            .collect();
        let m = with_positions(sealed, p, store);
        attack_row(
            t,
            name,
            &format!("quantization to {bits} bits"),
            sealed,
            &m,
            params,
            keys,
            &adj,
        );
    }

    // One edge flipped.
    {
        let mut done = false;
        let mut edge_faces: std::collections::HashMap<(u32, u32), usize> = Default::default();
        for (f, tr) in tris.iter().enumerate() {
            for k in 0..3 {
                edge_faces.insert((tr[k], tr[(k + 1) % 3]), f);
            }
        }
        for _ in 0..100 {
            let f1 = rng.below(tris.len());
            let k = rng.below(3);
            let tr = tris[f1];
            let (a, b, c) = (tr[k], tr[(k + 1) % 3], tr[(k + 2) % 3]);
            let Some(&f2) = edge_faces.get(&(b, a)) else {
                continue;
            };
            let t2 = tris[f2];
            let d = *t2.iter().find(|&&x| x != a && x != b).unwrap();
            if adj[c as usize].contains(&d) {
                continue;
            }
            let mut nt = tris.to_vec();
            nt[f1] = [c, a, d];
            nt[f2] = [d, b, c];
            let Ok(m) = Mesh::new(pos.to_vec(), nt, sealed.precision()) else {
                continue;
            };
            let mut modified = vec![false; n];
            for v in [a, b, c, d] {
                modified[v as usize] = true;
            }
            match meshseal::verify(&m, keys, params) {
                Ok(r) => {
                    let o = judge(&r, &modified, &adj);
                    push_outcome(t, name, "one edge flipped", &o);
                }
                Err(e) => {
                    let _ = writeln!(
                        t.attacks,
                        "| {name} | one edge flipped | {} (caught) | 4 | | | |",
                        error_text(&e)
                    );
                }
            }
            done = true;
            break;
        }
        if !done {
            t.notes.push(format!("{name}: no flippable edge found"));
        }
    }

    // Cropping: remove the faces touching a 10% patch.
    {
        let verts = patch(&adj, 0.10, &mut rng);
        let mut gone = vec![false; n];
        for &v in &verts {
            gone[v as usize] = true;
        }
        let kept: Vec<[u32; 3]> = tris
            .iter()
            .copied()
            .filter(|tr| !tr.iter().any(|&v| gone[v as usize]))
            .collect();
        let mut map = vec![u32::MAX; n];
        let mut newpos = Vec::new();
        let mut lost_face = vec![false; n];
        for tr in tris {
            if tr.iter().any(|&v| gone[v as usize]) {
                for &v in tr {
                    lost_face[v as usize] = true;
                }
            }
        }
        for tr in &kept {
            for &v in tr {
                if map[v as usize] == u32::MAX {
                    map[v as usize] = newpos.len() as u32;
                    newpos.push(pos[v as usize]);
                }
            }
        }
        let nt: Vec<[u32; 3]> = kept.iter().map(|tr| tr.map(|v| map[v as usize])).collect();
        let mut modified = vec![false; newpos.len()];
        for v in 0..n {
            if map[v] != u32::MAX && lost_face[v] {
                modified[map[v] as usize] = true;
            }
        }
        let label = format!(
            "cropping: {} of {} faces removed",
            tris.len() - nt.len(),
            tris.len()
        );
        match Mesh::new(newpos, nt, sealed.precision())
            .and_then(|m| meshseal::verify(&m, keys, params).map(|r| (m, r)))
        {
            Ok((m, r)) => {
                let adj2 = adjacency(m.vertex_count(), m.triangles());
                let o = judge(&r, &modified, &adj2);
                push_outcome(t, name, &format!("{label} (modified = new boundary)"), &o);
            }
            Err(e) => {
                let _ = writeln!(
                    t.attacks,
                    "| {name} | {label} | {} (caught) | | | | |",
                    error_text(&e)
                );
            }
        }
    }
}

/// One vertex moved, odd and even, many trials; three primitives (the sealed
/// mesh) and two primitives (sealed again from the original).
fn single_vertex_rows(
    name: &str,
    original: &Mesh,
    sealed3: &Mesh,
    keys: &KeySet,
    cfg: &Config,
    t: &mut Tables,
) {
    let n = original.vertex_count();
    let trials = (cfg.vertex_trials_budget / n).clamp(20, if cfg.quick { 150 } else { 1500 });
    let p3 = Params::calibrated();
    let p2 = Params {
        primitives: Primitives::Two,
        ..Params::calibrated()
    };
    let mut sealed2 = original.clone();
    if let Err(e) = meshseal::seal(&mut sealed2, keys, &p2) {
        t.notes
            .push(format!("{name}: two-primitive seal failed: {e}"));
        return;
    }
    let adj = adjacency(n, original.triangles());
    let m_sym = p3.symbols as f64;
    for (prim, sealed, params, expect) in [
        ("three", sealed3, &p3, 1.0 / (m_sym * m_sym)),
        ("two", &sealed2, &p2, 1.0 / m_sym),
    ] {
        // Odd and even as the verifier sees this sealed mesh: on an ambiguous
        // mesh (a regular torus) the keyless decomposition may be another one.
        let Ok(home) = meshseal::verify(sealed, keys, params) else {
            return;
        };
        let mut is_odd = vec![false; n];
        for e in &home.edges {
            is_odd[e.odd as usize] = true;
        }
        for odd in [true, false] {
            let mut rng = Rng::new(0x5EED + odd as u64);
            let candidates: Vec<u32> = (0..n as u32)
                .filter(|&v| is_odd[v as usize] == odd)
                .collect();
            let mut missed = 0;
            let mut located = 0;
            for _ in 0..trials {
                let v = candidates[rng.below(candidates.len())] as usize;
                let p = sealed.positions();
                let edge = adj[v]
                    .iter()
                    .map(|&w| norm(sub(p[w as usize], p[v])))
                    .sum::<f64>()
                    / adj[v].len() as f64;
                // A displacement of a tenth of the local edge length, random direction.
                let d = scale(rng.dir(), 0.1 * edge);
                let mut q = p.to_vec();
                q[v] = add(q[v], d);
                let m = with_positions(sealed, q, Precision::F32);
                match meshseal::verify(&m, keys, params) {
                    Ok(r) => {
                        if r.authentic {
                            missed += 1;
                        } else if !r.vertex_valid[v]
                            || adj[v].iter().any(|&w| !r.vertex_valid[w as usize])
                        {
                            located += 1;
                        }
                    }
                    Err(_) => located += 1,
                }
            }
            if trials >= 100 && missed as f64 > 3.0 * expect * trials as f64 + 3.0 {
                t.shortfalls.push(format!(
                    "{name}, one {} vertex, {prim} primitives: {missed} of {trials} changes escaped \
                     against an estimate of {:.2}%: on this mesh some edges carry fewer informative \
                     primitives (phi skipped, or tolerance intervals wider than a cell).",
                    if odd { "odd" } else { "even" },
                    100.0 * expect
                ));
            }
            let _ = writeln!(
                t.single,
                "| {name} | {prim} | {} | {trials} | {missed} ({}) | {}{:.2}% | {} |",
                if odd { "odd" } else { "even" },
                pct(missed, trials),
                if odd { "" } else { "< " },
                100.0 * expect,
                pct(located, trials - missed)
            );
        }
    }
}

fn main() {
    let mut quick = false;
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut out_dir = root.join("docs/evaluation");
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--quick" => quick = true,
            "--out" => out_dir = PathBuf::from(args.next().expect("--out needs a directory")),
            s if s.starts_with("--out=") => out_dir = PathBuf::from(&s[6..]),
            "-h" | "--help" => {
                println!("usage: evaluate [--quick] [--out DIR]");
                return;
            }
            other => {
                eprintln!("evaluate: unknown argument {other}");
                std::process::exit(2);
            }
        }
    }
    std::fs::create_dir_all(&out_dir).expect("cannot create the output directory");
    let cfg = Config {
        quick,
        content_trials: if quick { 2 } else { 3 },
        vertex_trials_budget: if quick { 1_500_000 } else { 2_500_000 },
        samples: if quick { 20_000 } else { 100_000 },
    };
    let started = Instant::now();
    let keys = key();
    let mut t = Tables {
        distortion: String::new(),
        content: String::new(),
        attacks: String::new(),
        single: String::new(),
        pictures: Vec::new(),
        content_failures: Vec::new(),
        shortfalls: Vec::new(),
        notes: Vec::new(),
    };
    let meshes = load_meshes(quick);
    for (name, mesh) in &meshes {
        run_mesh(name, mesh, &cfg, &keys, &mut t, &out_dir);
    }
    let secs = started.elapsed().as_secs_f64();
    let md = report(&t, &cfg, secs, &out_dir, &root);
    let target = if quick {
        out_dir.join("EVALUATION.md")
    } else {
        root.join("EVALUATION.md")
    };
    // Sections measured elsewhere (by tests) follow a marker and are kept.
    const KEPT: &str = "<!-- measured by tests, kept by evaluate -->";
    let kept = std::fs::read_to_string(&target)
        .ok()
        .and_then(|old| old.find(KEPT).map(|i| old[i..].to_string()));
    let md = match kept {
        Some(tail) => format!("{md}{tail}"),
        None => md,
    };
    std::fs::write(&target, md).expect("cannot write the report");
    println!("wrote {} in {secs:.1} s", target.display());
    if !t.content_failures.is_empty() {
        eprintln!("content-preserving rows that failed:");
        for f in &t.content_failures {
            eprintln!("  {f}");
        }
        std::process::exit(1);
    }
}

fn report(t: &Tables, cfg: &Config, secs: f64, out_dir: &Path, root: &Path) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# meshseal tamper evaluation\n\n\
         Generated by `cargo run --release -p meshseal-cli --example evaluate{}` \
         in {secs:.0} s (fixed key and seeds; each seal draws its identity at random, so a \
         rerun moves the figures: between two runs the RMS changed by at most 1% on most \
         meshes, the largest displacement by up to a half, and on a mesh whose seal moves \
         many twins apart the RMS depends on how many rounds the identity takes: \
         fandisk_remesh_51k 6.4e-5 to 6.6e-5 with this key in seven seals, level 13, since \
         the seal's extra twins' rounds spend distortion on its twins (4.6e-5 to 6.3e-5 \
         before them, 7.5e-5 to 7.7e-5 while odd vertices followed the twins' moves; \
         SECURITY.md). \
         Every mesh is sealed at float32 with `Params::calibrated()` (the keyed code book), \
         for the first two tables also with `Params::paper()` retargeted to float32, and \
         for the distortion and attack tables with `Params::calibrated()` sealed for float64 \
         (\"calibrated (f64)\"; rows \"(f64 seal)\", stored float64: the paper's setting). \
         R is the mean vertex distance to the centroid; the other attacked meshes are stored float32.\n",
        if cfg.quick { " -- --quick" } else { "" }
    );
    let _ = writeln!(
        s,
        "## Distortion\n\n\
         Max and RMS vertex displacement over the bounding-box diagonal (from `SealStats`) and \
         the mean distance of {} area-uniform samples of the sealed surface to the original \
         surface (uniform grid, exact point-triangle distance), over the diagonal. The paper \
         (Fig. 3) reports 1.1e-4 on a 70K rabbit; `bunny_remesh_70k.off` is our counterpart.\n\n\
         | mesh | vertices | params | edges sealed | max disp | RMS disp | mean surface dist |\n\
         |---|---|---|---|---|---|---|\n{}",
        cfg.samples, t.distortion
    );
    let _ = writeln!(
        s,
        "## Content-preserving operations (must stay 100% authentic)\n\n\
         \"authentic\" counts trials that verified authentic; \"flagged\" is the largest number \
         of vertices flagged in any trial; \"tolerance\" the largest number of coarse edges \
         that were valid only thanks to the precision tolerance.\n\n\
         | mesh | params | operation | authentic | flagged | tolerance |\n\
         |---|---|---|---|---|---|\n{}",
        t.content
    );
    if t.content_failures.is_empty() {
        let _ = writeln!(s, "Every calibrated row is 100% authentic.\n");
    } else {
        let _ = writeln!(s, "Calibrated rows that fell short:\n");
        for f in &t.content_failures {
            let _ = writeln!(s, "- {f}");
        }
        s.push('\n');
    }
    let _ = writeln!(
        s,
        "## Attacks: caught and located (calibrated: the keyed code book)\n\n\
         \"modified\" is the number of vertices whose stored position changed (noise below \
         half a float32 ulp rounds away); \"flagged mod.\" the share of them flagged invalid; \
         \"flagged untouched\" the share of the other vertices flagged, and how many of those \
         are within one ring of a modified vertex (the seal of an odd vertex depends on its \
         coarse edge's neighbourhood, so flags next to a change are expected).\n\n\
         | mesh | attack | authentic | modified | flagged mod. | flagged untouched | within 1 ring |\n\
         |---|---|---|---|---|---|---|\n{}",
        t.attacks
    );
    let _ = writeln!(
        s,
        "## One vertex moved\n\n\
         One random odd (or even) vertex moved by a tenth of its mean incident edge length \
         in a random direction, per trial. A miss is a trial that verified authentic. The \
         paper's estimate for two primitives is 1/M (M = 32) for an odd vertex; three \
         primitives aim at 1/M^2. An even vertex moves the frames of several coarse edges at once, \
         so it should escape less often than an odd one (shown as \"< odd estimate\"). \"located\" is the share of caught trials \
         that flagged the moved vertex or a neighbour.\n\n\
         | mesh | primitives | vertex | trials | missed | estimate | located |\n\
         |---|---|---|---|---|---|---|\n{}",
        t.single
    );
    if !t.pictures.is_empty() {
        let _ = writeln!(
            s,
            "## Validity maps\n\nWhite: valid, red: invalid; four views.\n"
        );
        let rel = out_dir.strip_prefix(root).unwrap_or(out_dir);
        for (file, caption) in &t.pictures {
            let link = if cfg.quick {
                file.clone()
            } else {
                format!("{}/{file}", rel.display())
            };
            let _ = writeln!(s, "{caption}:\n\n![{caption}]({link})\n");
        }
    }
    let _ = writeln!(s, "## Where meshseal falls short\n");
    if t.shortfalls.is_empty() {
        let _ = writeln!(s, "No row of this run falls short.\n");
    } else {
        for f in &t.shortfalls {
            let _ = writeln!(s, "- {f}");
        }
        s.push('\n');
    }
    if !t.notes.is_empty() {
        let _ = writeln!(s, "## Notes\n");
        for n in &t.notes {
            let _ = writeln!(s, "- {n}");
        }
        s.push('\n');
    }
    s
}
