//! `meshseal demo`: the whole story without an input file. A bumpy subdivided
//! icosphere is sealed, then attacked in four ways; each attacked mesh goes
//! through a real file (PLY at float32) and back before it is verified, so the
//! demo also exercises the file code. One table row per case.

use crate::commands::{self, load_mesh, precision_name, write_map};
use crate::fail::Res;
use crate::io::{self, MeshOut, Stored, WriteOptions};
use meshseal::{KeySet, Mesh, Params, Report};
use std::collections::HashSet;
use std::path::Path;
use std::time::Instant;

/// The demo's key: fixed so runs are reproducible, and public, so never use it
/// for anything else.
const DEMO_KEY: &str = "6d65736873656164656d6f2d6b65792d7075626c69632d6e6f742d7365637265";
/// Seed of the icosphere's bumps.
const SHAPE_SEED: u64 = 2008;

/// (file stem, label, expected authentic, positions, triangles).
type Case = (
    &'static str,
    &'static str,
    Expect,
    Vec<[f64; 3]>,
    Vec<[u32; 3]>,
);

/// What a case must give.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Expect {
    Authentic,
    /// Tampered and located.
    Tampered,
    /// Anything but authentic (tampered or indeterminate), location not asked.
    NotAuthentic,
}

/// A case's expectation and what the verifier found.
struct Row {
    name: &'static str,
    expect: Expect,
    report: Report,
    /// Vertices whose stored position differs from the sealed one.
    modified: HashSet<u32>,
    /// Flagged vertices far from the attacked region (should be none).
    far: usize,
}

impl Row {
    fn flagged(&self) -> HashSet<u32> {
        self.report.invalid_vertices().into_iter().collect()
    }

    fn flagged_modified(&self) -> usize {
        self.flagged().intersection(&self.modified).count()
    }

    fn flagged_outside(&self) -> usize {
        self.flagged().difference(&self.modified).count()
    }

    /// Authentic cases: no vertex flagged. Tampered ones: detected, at least
    /// 90% of the modified vertices located (a random change of one edge
    /// escapes with probability about 1/M, so a few may be missed), and no
    /// flagged vertex far from the attack.
    fn as_expected(&self) -> bool {
        match self.expect {
            Expect::Authentic => self.report.authentic,
            Expect::NotAuthentic => !self.report.authentic,
            Expect::Tampered => {
                self.report.verdict == meshseal::Verdict::Tampered
                    && self.flagged_modified() * 10 >= self.modified.len() * 9
                    && self.far == 0
            }
        }
    }
}

pub fn run(dir: &Path, level: u32) -> Res<u8> {
    let start = Instant::now();
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: cannot create: {e}", dir.display()))?;
    let keys = KeySet::from_hex(DEMO_KEY).map_err(|e| format!("demo key: {e}"))?;
    let key_path = dir.join("demo.key");
    // Mode 0600 like any key file, so `meshseal verify --key` does not warn.
    commands::write_secret(&key_path, format!("{DEMO_KEY}\n").as_bytes(), true)?;
    let params = Params::default();
    let w = WriteOptions::default();

    let original = meshseal::shapes::icosphere(level, 0.05, SHAPE_SEED);
    let mut sealed = original.clone();
    let t = Instant::now();
    let stats = meshseal::seal(&mut sealed, &keys, &params)
        .map_err(|e| format!("demo: sealing failed: {e}"))?;
    let seal_time = t.elapsed();
    save(&dir.join("original.ply"), &original, Stored::F64)?;
    save(&dir.join("sealed.ply"), &sealed, Stored::F32)?;
    outln!(
        "meshseal demo: bumpy icosphere, level {level}: {} vertices, {} faces",
        sealed.vertex_count(),
        sealed.face_count()
    );
    outln!(
        "sealed {} coarse edges in {:.2} s: max displacement {:.2e}, rms {:.2e} of the bounding-box diagonal ({})",
        stats.edges_sealed,
        seal_time.as_secs_f64(),
        stats.max_displacement,
        stats.rms_displacement,
        precision_name(stats.precision)
    );
    outln!();

    let base: Vec<[f64; 3]> = sealed.positions().to_vec();
    let tris: Vec<[u32; 3]> = sealed.triangles().to_vec();
    let region = Region::around(&base, [0.35, 0.8, 0.5], 0.18);
    let edge = mean_edge(&base, &tris);

    let mut cases: Vec<Case> = Vec::new();
    cases.push((
        "1-sealed",
        "sealed, stored as f32",
        Expect::Authentic,
        base.clone(),
        tris.clone(),
    ));
    let (p, t) = similarity_and_shuffle(&base, &tris);
    cases.push((
        "2-similarity-shuffle",
        "rotate+scale+move, shuffle, f32",
        Expect::Authentic,
        p,
        t,
    ));
    cases.push((
        "3-noise",
        "noise patch (0.1 edge length)",
        Expect::Tampered,
        noise(&base, &region, 0.1 * edge),
        tris.clone(),
    ));
    cases.push((
        "4-deformation",
        "local deformation (bump)",
        Expect::Tampered,
        bump(&base, &region, 2.0 * edge),
        tris.clone(),
    ));
    cases.push((
        "5-smoothing",
        "local smoothing (1 Laplacian step)",
        Expect::Tampered,
        smooth(&base, &tris, &region),
        tris.clone(),
    ));
    cases.push((
        "6-forgery",
        "keyless forgery: mirror c (odd vertices)",
        Expect::Tampered,
        mirror_coefficients(&sealed, &region)?,
        tris.clone(),
    ));
    let far = moved_away(original.positions(), 100.0 * sealed.diagonal());
    cases.push((
        "7-unsealed-far",
        "never sealed, moved 100 diagonals, f32",
        Expect::NotAuthentic,
        far,
        tris.clone(),
    ));

    let mut rows = Vec::new();
    for (stem, name, expect, pos, tri) in cases {
        let file = dir.join(format!("{stem}.ply"));
        let out = MeshOut {
            positions: &pos,
            triangles: &tri,
            stored: Stored::F32,
            colors: None,
        };
        io::write_mesh(&file, &out, w)?;
        // Verify what the file holds, as `meshseal verify` would.
        let mesh = load_mesh(&file)?;
        let report = meshseal::verify(&mesh, &keys, &params)
            .map_err(|e| format!("{}: {e}", file.display()))?;
        let modified = if tri == tris {
            (0..base.len() as u32)
                .filter(|&v| mesh.positions()[v as usize] != base[v as usize])
                .collect()
        } else {
            HashSet::new() // a re-indexed mesh: the attack there changes no shape
        };
        let map = dir.join(format!("{stem}-map.ply"));
        let png = dir.join(format!("{stem}.png"));
        write_map(&mesh, &report, Some(&map), Some(&png), 400, w)?;
        std::fs::write(
            dir.join(format!("{stem}-report.json")),
            commands::report_json(&report, &file.display().to_string()).pretty(),
        )
        .map_err(|e| format!("{}: cannot write: {e}", dir.display()))?;
        // A moved vertex can invalidate the coarse edges around it, up to two
        // coarse (four fine) edges away; beyond that a flag is not the attack's.
        let reach = region.radius + 5.0 * edge;
        let far = if modified.is_empty() || expect == Expect::NotAuthentic {
            0
        } else {
            report
                .invalid_vertices()
                .iter()
                .filter(|&&v| dist(mesh.positions()[v as usize], region.center) > reach)
                .count()
        };
        rows.push(Row {
            name,
            expect,
            report,
            modified,
            far,
        });
    }

    // The name column fits the longest case; the result column fits
    // "indeterminate".
    let w = rows.iter().map(|r| r.name.len()).max().unwrap_or(0).max(4);
    outln!(
        "{:<w$} {:>9} {:>13} {:>8} {:>8} {:>17} {:>8} {:>4}",
        "case",
        "expected",
        "result",
        "flagged",
        "modified",
        "modified flagged",
        "outside",
        "ok"
    );
    for r in &rows {
        let located = if r.modified.is_empty() {
            "-".to_string()
        } else {
            format!(
                "{} ({:.0}%)",
                r.flagged_modified(),
                100.0 * r.flagged_modified() as f64 / r.modified.len() as f64
            )
        };
        outln!(
            "{:<w$} {:>9} {:>13} {:>8} {:>8} {:>17} {:>8} {:>4}",
            r.name,
            match r.expect {
                Expect::Authentic => "authentic",
                Expect::Tampered => "tampered",
                Expect::NotAuthentic => "not auth.",
            },
            commands::verdict_name(r.report.verdict),
            r.report.invalid_vertex_count(),
            r.modified.len(),
            located,
            r.flagged_outside(),
            if r.as_expected() { "yes" } else { "NO" }
        );
    }
    let all_ok = rows.iter().all(Row::as_expected);
    outln!();
    outln!(
        "flagged: vertices the verifier marks invalid (red in the maps and PNGs); outside: flagged"
    );
    outln!("vertices that were not modified, neighbours whose coarse edges share a moved vertex.");
    let far: usize = rows.iter().map(|r| r.far).sum();
    if far > 0 {
        outln!(
            "{far} flagged vertices lie far (more than 5 edge lengths) from the attacked region."
        );
    }
    outln!(
        "wrote meshes, maps (*-map.ply), reports and PNGs to {} in {:.1} s; try:",
        dir.display(),
        start.elapsed().as_secs_f64()
    );
    outln!(
        "  meshseal verify --key {} {}",
        key_path.display(),
        dir.join("3-noise.ply").display()
    );
    outln!(
        "{}",
        if all_ok {
            "every case as expected"
        } else {
            "SOME CASES NOT AS EXPECTED"
        }
    );
    Ok(if all_ok { 0 } else { 1 })
}

fn save(path: &Path, mesh: &Mesh, stored: Stored) -> Res<()> {
    let out = MeshOut {
        positions: mesh.positions(),
        triangles: mesh.triangles(),
        stored,
        colors: None,
    };
    Ok(io::write_mesh(path, &out, WriteOptions::default())?)
}

/// The vertices within `radius` of the surface point nearest to `dir`.
struct Region {
    center: [f64; 3],
    radius: f64,
    members: Vec<u32>,
}

impl Region {
    fn around(pos: &[[f64; 3]], dir: [f64; 3], radius: f64) -> Region {
        let d = unit(dir);
        let c = (0..pos.len())
            .max_by(|&a, &b| dot(unit(pos[a]), d).total_cmp(&dot(unit(pos[b]), d)))
            .unwrap_or(0);
        let center = pos[c];
        let members = (0..pos.len() as u32)
            .filter(|&v| dist(pos[v as usize], center) < radius)
            .collect();
        Region {
            center,
            radius,
            members,
        }
    }

    /// 1 at the centre, 0 at the rim, smooth in between.
    fn falloff(&self, p: [f64; 3]) -> f64 {
        let t = (dist(p, self.center) / self.radius).min(1.0);
        (1.0 - t * t).powi(2)
    }
}

/// splitmix64: a tiny deterministic generator, enough for demo noise.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [-1, 1).
    fn signed(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

fn similarity_and_shuffle(pos: &[[f64; 3]], tris: &[[u32; 3]]) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    // Rotation about an oblique axis (Rodrigues), uniform scale, translation.
    let (axis, angle, scale, shift) = (
        unit([1.0, 2.0, 3.0]),
        37f64.to_radians(),
        3.7,
        [10.0, -5.0, 2.5],
    );
    let (s, c) = angle.sin_cos();
    let transform = |p: [f64; 3]| {
        let k = axis;
        let kxp = cross(k, p);
        let kdp = dot(k, p);
        let r = [0, 1, 2].map(|i| p[i] * c + kxp[i] * s + k[i] * kdp * (1.0 - c));
        [0, 1, 2].map(|i| scale * r[i] + shift[i])
    };
    let mut rng = Rng(7);
    let n = pos.len();
    // new_of[old] = new index; a Fisher-Yates shuffle of the identity.
    let mut order: Vec<u32> = (0..n as u32).collect();
    for i in (1..n).rev() {
        order.swap(i, rng.below(i + 1));
    }
    let mut new_of = vec![0u32; n];
    for (new, &old) in order.iter().enumerate() {
        new_of[old as usize] = new as u32;
    }
    let p = order
        .iter()
        .map(|&old| transform(pos[old as usize]))
        .collect();
    let mut t: Vec<[u32; 3]> = tris
        .iter()
        .enumerate()
        .map(|(f, t)| {
            let t = t.map(|v| new_of[v as usize]);
            // Rotate the corners too (same orientation, different first vertex).
            match f % 3 {
                0 => t,
                1 => [t[1], t[2], t[0]],
                _ => [t[2], t[0], t[1]],
            }
        })
        .collect();
    for i in (1..t.len()).rev() {
        t.swap(i, rng.below(i + 1));
    }
    (p, t)
}

/// What a keyless attacker can do from public facts: in the region, mirror
/// each odd vertex's wavelet coefficient across the plane through its coarse
/// edge's midpoint normal to the edge (c -> c - 2 (c.e) e), which the paper's
/// primitives (acute angle, norm ratio) cannot see.
fn mirror_coefficients(sealed: &Mesh, region: &Region) -> Res<Vec<[f64; 3]>> {
    let dec = meshseal::decompose(sealed).map_err(|e| format!("demo: {e}"))?;
    let mut pos = sealed.positions().to_vec();
    for e in &dec.edges {
        let (a, b, o) = (pos[e.a as usize], pos[e.b as usize], pos[e.odd as usize]);
        if region.falloff(o) <= 0.0 {
            continue;
        }
        let m = [
            0.5 * (a[0] + b[0]),
            0.5 * (a[1] + b[1]),
            0.5 * (a[2] + b[2]),
        ];
        let ed = unit([b[0] - a[0], b[1] - a[1], b[2] - a[2]]);
        let c = [o[0] - m[0], o[1] - m[1], o[2] - m[2]];
        let d = dot(c, ed);
        pos[e.odd as usize] = [
            m[0] + c[0] - 2.0 * d * ed[0],
            m[1] + c[1] - 2.0 * d * ed[1],
            m[2] + c[2] - 2.0 * d * ed[2],
        ];
    }
    Ok(pos)
}

/// Every vertex moved by `distance` along a fixed direction.
fn moved_away(pos: &[[f64; 3]], distance: f64) -> Vec<[f64; 3]> {
    let d = unit([1.0, 0.6, 0.3]);
    pos.iter()
        .map(|p| {
            [
                p[0] + distance * d[0],
                p[1] + distance * d[1],
                p[2] + distance * d[2],
            ]
        })
        .collect()
}

fn noise(pos: &[[f64; 3]], region: &Region, amplitude: f64) -> Vec<[f64; 3]> {
    let mut rng = Rng(11);
    let mut p = pos.to_vec();
    for &v in &region.members {
        for c in p[v as usize].iter_mut() {
            *c += amplitude * rng.signed();
        }
    }
    p
}

fn bump(pos: &[[f64; 3]], region: &Region, height: f64) -> Vec<[f64; 3]> {
    let mut p = pos.to_vec();
    for &v in &region.members {
        let q = pos[v as usize];
        let n = unit(q); // the shape is star-shaped about the origin
        let h = height * region.falloff(q);
        p[v as usize] = [0, 1, 2].map(|k| q[k] + h * n[k]);
    }
    p
}

/// One umbrella-operator step (lambda 0.5) on the region's vertices.
fn smooth(pos: &[[f64; 3]], tris: &[[u32; 3]], region: &Region) -> Vec<[f64; 3]> {
    let mut sum = vec![[0.0f64; 3]; pos.len()];
    let mut count = vec![0u32; pos.len()];
    for t in tris {
        for k in 0..3 {
            let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
            // Each interior edge appears twice (once per direction), so adding
            // b to a's sum here counts every neighbour exactly twice.
            for (x, y) in [(a, b), (b, a)] {
                for c in 0..3 {
                    sum[x][c] += pos[y][c];
                }
                count[x] += 1;
            }
        }
    }
    let mut p = pos.to_vec();
    for &v in &region.members {
        let v = v as usize;
        let avg = [0, 1, 2].map(|c| sum[v][c] / count[v].max(1) as f64);
        p[v] = [0, 1, 2].map(|c| pos[v][c] + 0.5 * (avg[c] - pos[v][c]));
    }
    p
}

fn mean_edge(pos: &[[f64; 3]], tris: &[[u32; 3]]) -> f64 {
    let total: f64 = tris
        .iter()
        .map(|t| dist(pos[t[0] as usize], pos[t[1] as usize]))
        .sum();
    total / tris.len().max(1) as f64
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
fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    dot(d, d).sqrt()
}
fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = dot(a, a).sqrt();
    if n > 0.0 {
        a.map(|x| x / n)
    } else {
        a
    }
}
