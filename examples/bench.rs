//! meshseal benchmark: decomposition, seal and verify on semi-regular meshes of
//! about 10K, 100K, 1M and 4M vertices, against two baselines on the same data:
//! a SHA-256 of the f32 position and u32 index buffers, and OpenMesh reading
//! the same mesh from a binary PLY into a TriMesh (C++, `bench/openmesh_read`).
//!
//! ```sh
//! cargo run --release --example bench             # full table (~2-3 min)
//! cargo run --release --example bench -- --quick  # 10K and 100K only (seconds)
//! ```
//!
//! Options:
//! * `--quick`            10K and 100K only, fewer runs.
//! * `--threads N`        also measure seal and verify with `Params::threads = N`
//!   (wall-clock medians, same runs) and report the speed-up over one thread.
//! * `--budget T`         the translation budget (default: the calibrated 2
//!   diagonals; a size whose mesh cannot be sealed at it falls back to 0 and
//!   says so in its row).
//! * `--trace`            with `--profile seal|verify`: print the CPU time at
//!   each progress report (the fractions are the phases, see src/progress.rs).
//! * `--runs N`           runs per measurement at every size (default: 15/9/5/3).
//! * `--sizes a,b,...`    a subset of `10k,100k,1m,4m`.
//! * `--no-openmesh`      skip the OpenMesh baseline (otherwise it is built
//!   with cmake into `$CARGO_TARGET_DIR/openmesh_read`, or taken from
//!   `$MESHSEAL_OPENMESH_READ`; missing cmake/OpenMesh only prints n/a).
//! * `--keep-ply DIR`     keep the sealed binary PLY files the OpenMesh
//!   baseline reads, as DIR/SIZE.ply (sealed with the key of 32 bytes 0x2a),
//!   e.g. to time whole `meshseal verify` processes against `openmesh_read`.
//! * `--profile OP SIZE [N]`  run only OP (`topology`, `decompose`,
//!   `decompose-threads`, `partial`, `seal`, `verify`, `import`) N times on
//!   SIZE, for `perf record`; `topology`, `decompose-threads` and `partial`
//!   (topology + `decompose_partial`, what verify runs first) use
//!   `--threads`, and the decomposition ops print their peak extra heap.
//! * `--identity N`       with `--profile seal`: seal with identity N instead
//!   of a fresh one (a seal's passes depend on its identity, so an A/B
//!   comparison of two trees needs the same one), and print a hash of the
//!   sealed positions (equal on two trees: the same seal).
//!
//! The last table compares the figures with the targets of issue 14 (at 1M
//! vertices, one core) and says whether each is met.
//!
//! Peak extra memory is measured with a counting global allocator: the peak
//! of live heap bytes during one call, minus what was live before it (the
//! input `Mesh` and the f32/u32 buffers are not counted; the call's result is).

use meshseal::subdivision::{decompose_partial_threads, decompose_parts_threads};
use meshseal::topology::Topology;
use meshseal::{
    decompose, seal, seal_with_progress, verify, verify_with_progress, KeySet, Mesh, Params,
};
use sha2::{Digest, Sha256};
use std::alloc::{GlobalAlloc, Layout, System};
use std::hint::black_box;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

// ---------------------------------------------------------------- allocator

struct Counting;

static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

#[inline]
fn grow(n: usize) {
    let now = CURRENT.fetch_add(n, Ordering::Relaxed) + n;
    PEAK.fetch_max(now, Ordering::Relaxed);
}

#[inline]
fn shrink(n: usize) {
    CURRENT.fetch_sub(n, Ordering::Relaxed);
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let p = System.alloc(l);
        if !p.is_null() {
            grow(l.size());
        }
        p
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        let p = System.alloc_zeroed(l);
        if !p.is_null() {
            grow(l.size());
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        System.dealloc(p, l);
        shrink(l.size());
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        let q = System.realloc(p, l, new);
        if !q.is_null() {
            if new >= l.size() {
                grow(new - l.size());
            } else {
                shrink(l.size() - new);
            }
        }
        q
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

/// Run `f` once; its result and the peak of live heap bytes above the level at the start.
fn peak_extra<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let base = CURRENT.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    let out = f();
    (out, PEAK.load(Ordering::Relaxed) - base)
}

// ---------------------------------------------------------------- meshes

fn shared_meshes() -> PathBuf {
    if let Ok(p) = std::env::var("MESHSEAL_SHARED_MESHES") {
        return PathBuf::from(p);
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/meshes")
}

/// Positions and triangles.
type Soup = (Vec<[f64; 3]>, Vec<[u32; 3]>);

fn read_off(path: &Path) -> std::io::Result<Soup> {
    let text = std::fs::read_to_string(path)?;
    let bad = |m: &str| std::io::Error::new(std::io::ErrorKind::InvalidData, m.to_string());
    let mut tok = text
        .lines()
        .map(|l| l.split('#').next().unwrap_or(""))
        .flat_map(|l| l.split_whitespace());
    if tok.next() != Some("OFF") {
        return Err(bad("not an OFF file"));
    }
    let mut num = || -> std::io::Result<f64> {
        tok.next()
            .ok_or_else(|| bad("truncated"))?
            .parse::<f64>()
            .map_err(|_| bad("bad number"))
    };
    let (nv, nf, _) = (num()? as usize, num()? as usize, num()?);
    let mut pos = Vec::with_capacity(nv);
    for _ in 0..nv {
        pos.push([num()?, num()?, num()?]);
    }
    let mut tris = Vec::with_capacity(nf);
    for _ in 0..nf {
        if num()? as u32 != 3 {
            return Err(bad("not a triangle mesh"));
        }
        tris.push([num()? as u32, num()? as u32, num()? as u32]);
    }
    Ok((pos, tris))
}

struct Case {
    shape: String,
    xyz: Vec<f32>,
    idx: Vec<u32>,
}

fn flatten(pos: &[[f64; 3]], tris: &[[u32; 3]]) -> (Vec<f32>, Vec<u32>) {
    let xyz = pos.iter().flatten().map(|&c| c as f32).collect();
    let idx = tris.iter().flatten().copied().collect();
    (xyz, idx)
}

fn subdivided(base: &str, levels: u32) -> (String, Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let path = shared_meshes().join(base);
    let (mut pos, mut tris) = read_off(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (set MESHSEAL_SHARED_MESHES to the folder of the shared meshes)",
            path.display()
        )
    });
    for _ in 0..levels {
        let (p, t) = meshseal::shapes::subdivide(&pos, &tris, meshseal::shapes::displaced_midpoint);
        pos = p;
        tris = t;
    }
    let name = base.trim_end_matches(".off");
    let shape = if levels == 0 {
        name.to_string()
    } else {
        format!("{name} + {levels}x displaced 1-to-4")
    };
    (shape, pos, tris)
}

fn make_case(label: &'static str) -> Case {
    let (shape, pos, tris) = match label {
        "10k" => {
            let m = meshseal::shapes::icosphere(5, 0.05, 7);
            (
                "bumpy icosphere, 5 levels".to_string(),
                m.positions().to_vec(),
                m.triangles().to_vec(),
            )
        }
        "100k" => subdivided("armadillo_loop_96k.off", 0),
        "1m" => subdivided("bunny_remesh_70k.off", 2),
        "4m" => subdivided("bunny_remesh_70k.off", 3),
        _ => panic!("unknown size {label} (10k, 100k, 1m, 4m)"),
    };
    let (xyz, idx) = flatten(&pos, &tris);
    Case { shape, xyz, idx }
}

fn write_ply(path: &Path, xyz: &[f32], idx: &[u32]) -> std::io::Result<()> {
    let nv = xyz.len() / 3;
    let nf = idx.len() / 3;
    let mut buf = Vec::with_capacity(64 + xyz.len() * 4 + nf * 13);
    write!(
        buf,
        "ply\nformat binary_little_endian 1.0\ncomment meshseal bench\n\
         element vertex {nv}\nproperty float x\nproperty float y\nproperty float z\n\
         element face {nf}\nproperty list uchar int vertex_indices\nend_header\n"
    )?;
    for c in xyz {
        buf.extend_from_slice(&c.to_le_bytes());
    }
    for t in idx.chunks_exact(3) {
        buf.push(3);
        for &i in t {
            buf.extend_from_slice(&(i as i32).to_le_bytes());
        }
    }
    std::fs::write(path, buf)
}

// ---------------------------------------------------------------- timing

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// This thread's CPU time in ms (steadier than wall time on a shared machine).
fn thread_cpu_ms() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: valid pointer to a timespec.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 * 1e3 + ts.tv_nsec as f64 * 1e-6
}

/// Minor page faults of the process so far (each first touch of a fresh page).
fn minor_faults() -> u64 {
    // SAFETY: getrusage fills the struct it is given.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut ru) };
    ru.ru_minflt as u64
}

/// One measurement: median thread CPU time and median wall time (ms) of the
/// runs, and the peak extra memory (bytes) of the first run.
#[derive(Clone, Copy)]
struct Meas {
    cpu: f64,
    wall: f64,
    peak: usize,
}

/// `runs` calls of `f`, each after a fresh `setup` (untimed).
fn measure<S, T>(runs: usize, mut setup: impl FnMut() -> S, mut f: impl FnMut(S) -> T) -> Meas {
    let mut cpu = Vec::with_capacity(runs);
    let mut wall = Vec::with_capacity(runs);
    let mut peak = 0;
    for i in 0..runs {
        let s = setup();
        let c0 = thread_cpu_ms();
        let t0 = Instant::now();
        let (out, p) = peak_extra(|| f(s));
        let dt = t0.elapsed().as_secs_f64() * 1e3;
        let dc = thread_cpu_ms() - c0;
        drop(black_box(out));
        if i == 0 {
            peak = p;
        }
        wall.push(dt);
        cpu.push(dc);
    }
    Meas {
        cpu: median(cpu),
        wall: median(wall),
        peak,
    }
}

fn sha256(xyz: &[f32], idx: &[u32]) -> [u8; 32] {
    let mut h = Sha256::new();
    // The buffers as they lie in memory (little-endian on this machine).
    // SAFETY: plain-old-data slices viewed as bytes.
    let pb = unsafe { std::slice::from_raw_parts(xyz.as_ptr().cast::<u8>(), xyz.len() * 4) };
    let ib = unsafe { std::slice::from_raw_parts(idx.as_ptr().cast::<u8>(), idx.len() * 4) };
    h.update(pb);
    h.update(ib);
    h.finalize().into()
}

// ---------------------------------------------------------------- OpenMesh

fn openmesh_tool(enabled: bool) -> Option<PathBuf> {
    if !enabled {
        return None;
    }
    if let Ok(p) = std::env::var("MESHSEAL_OPENMESH_READ") {
        return Some(PathBuf::from(p));
    }
    let target = std::env::var("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|_| Path::new(env!("CARGO_MANIFEST_DIR")).join("target"));
    let build = target.join("openmesh_read");
    let exe = build.join("openmesh_read");
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("bench/openmesh_read");
    let ok = Command::new("cmake")
        .args(["-S", &src.to_string_lossy(), "-B", &build.to_string_lossy()])
        .arg("-DCMAKE_BUILD_TYPE=Release")
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false)
        && Command::new("cmake")
            .args(["--build", &build.to_string_lossy()])
            .output()
            .map(|o| o.status.success())
            .unwrap_or(false);
    if ok && exe.exists() {
        Some(exe)
    } else {
        eprintln!("note: OpenMesh baseline unavailable (needs cmake, g++, libopenmesh-dev)");
        None
    }
}

/// OpenMesh's (cpu, wall) median ms.
fn openmesh_read_ms(tool: &Path, ply: &Path, runs: usize, nv: usize) -> Option<(f64, f64)> {
    let out = Command::new(tool)
        .arg(ply)
        .arg(runs.to_string())
        .output()
        .ok()?;
    if !out.status.success() {
        eprintln!(
            "openmesh_read failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        return None;
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let field = |k: &str| {
        text.split_whitespace()
            .find_map(|w| w.strip_prefix(k))
            .and_then(|v| v.parse::<f64>().ok())
    };
    if field("vertices=") != Some(nv as f64) {
        eprintln!("openmesh_read: unexpected output {text}");
        return None;
    }
    Some((field("cpu_median_ms=")?, field("median_ms=")?))
}

// ---------------------------------------------------------------- main

struct Row {
    label: &'static str,
    shape: String,
    nv: usize,
    nf: usize,
    runs: usize,
    import: Meas,
    decompose: Meas,
    seal: Meas,
    verify: Meas,
    sha: Meas,
    openmesh: Option<(f64, f64)>,
    /// The translation budget the mesh was sealed with.
    budget: f64,
    /// verify with a progress callback (median CPU ms, interleaved with plain
    /// runs), the plain runs of the same loop, callback calls per verify, and
    /// the callback's overhead: the ratio of the fastest runs of each kind;
    /// then the same ratio between two halves of the plain runs (the noise).
    progress: (f64, f64, usize, f64, f64),
    /// With `--threads N`: seal and verify on 1 and N threads.
    scaling: Option<Scaling>,
}

/// (wall, calling thread's CPU) medians in ms on one thread and on `threads`.
#[derive(Clone, Copy)]
struct Scaling {
    threads: u32,
    seal: [(f64, f64); 2],
    verify: [(f64, f64); 2],
}

impl Scaling {
    /// Wall speed-up (what this machine gave, with its load) and the speed-up
    /// on idle cores estimated from the critical path: one-thread CPU over the
    /// calling thread's CPU with N threads (it runs every serial phase and
    /// its share of the blocks).
    fn speedups(t: [(f64, f64); 2]) -> (f64, f64) {
        (t[0].0 / t[1].0, t[0].1 / t[1].1)
    }
}

fn default_runs(label: &str) -> usize {
    match label {
        "10k" => 15,
        "100k" => 9,
        "1m" => 5,
        _ => 3,
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let mut quick = false;
    let mut runs_override = None;
    let mut sizes: Vec<&'static str> = vec!["10k", "100k", "1m", "4m"];
    let mut with_openmesh = true;
    let mut profile: Option<(String, String, usize)> = None;
    let mut threads = 1u32;
    let mut keep_ply: Option<PathBuf> = None;
    let mut budget: Option<f64> = None;
    let mut trace = false;
    let mut identity: Option<u64> = None;
    while let Some(a) = args.next() {
        match a.as_str() {
            "--quick" => quick = true,
            "--runs" => runs_override = args.next().and_then(|n| n.parse::<usize>().ok()),
            "--sizes" => {
                let list = args.next().unwrap_or_default();
                sizes = ["10k", "100k", "1m", "4m"]
                    .into_iter()
                    .filter(|s| list.split(',').any(|x| x.eq_ignore_ascii_case(s)))
                    .collect();
            }
            "--no-openmesh" => with_openmesh = false,
            "--budget" => budget = args.next().and_then(|n| n.parse().ok()),
            "--trace" => trace = true,
            "--identity" => {
                identity = Some(
                    args.next()
                        .and_then(|n| n.parse().ok())
                        .expect("--identity N"),
                )
            }
            "--keep-ply" => keep_ply = Some(PathBuf::from(args.next().expect("--keep-ply DIR"))),
            // The parallel path: with N > 1 only the wall-clock table is meaningful
            // (thread CPU time counts the calling thread alone).
            "--threads" => {
                threads = args
                    .next()
                    .and_then(|n| n.parse().ok())
                    .expect("--threads N")
            }
            "--profile" => {
                let op = args.next().expect("--profile OP SIZE [N]");
                let size = args.next().expect("--profile OP SIZE [N]");
                let n = args.next().and_then(|n| n.parse().ok()).unwrap_or(20);
                profile = Some((op, size, n));
            }
            "-h" | "--help" => {
                println!("usage: bench [--quick] [--runs N] [--sizes 10k,100k,1m,4m] [--no-openmesh] [--keep-ply DIR] [--threads N] [--profile OP SIZE [N]]");
                return;
            }
            "--bench" => {} // passed by `cargo bench`-style harnesses
            other => panic!("unknown argument {other} (see --help)"),
        }
    }
    if quick {
        sizes.retain(|s| *s == "10k" || *s == "100k");
    }
    let keys = KeySet::from_secret([42; 32]);
    let mut params = Params::calibrated();
    params.threads = threads;
    if let Some(b) = budget {
        params.translation_budget = b;
    }

    if let Some((op, size, n)) = profile {
        let label: &'static str = Box::leak(size.to_ascii_lowercase().into_boxed_str());
        let case = make_case(label);
        let mesh = Mesh::from_flat_f32(&case.xyz, &case.idx).unwrap();
        let mut sealed = mesh.clone();
        // As the table does: the calibrated budget where the mesh can be
        // sealed with it, else 0 (said on stderr).
        let opts = meshseal::SealOptions {
            identity,
            ..Default::default()
        };
        // (Verify only: the seal profile seals at the budget given, and
        // fails rather than falls back.)
        if op == "verify" {
            if let Err(meshseal::Error::SealFailed(why)) = seal(&mut sealed, &keys, &params) {
                eprintln!(
                    "[{label}] cannot seal at budget {}: {why}; using budget 0",
                    params.translation_budget
                );
                params.translation_budget = 0.0;
                sealed = mesh.clone();
                seal(&mut sealed, &keys, &params).unwrap();
            }
        }
        let t0 = Instant::now();
        let c0 = thread_cpu_ms();
        let f0 = minor_faults();
        let mut per_call = Vec::with_capacity(n);
        for _ in 0..n {
            let c = thread_cpu_ms();
            match op.as_str() {
                "import" => drop(black_box(
                    Mesh::from_flat_f32(&case.xyz, &case.idx).unwrap(),
                )),
                "decompose" => drop(black_box(decompose(&mesh).unwrap())),
                // What seal (strict) and verify (partial) run first, on
                // `--threads` threads.
                "decompose-threads" | "partial" => {
                    let t = (threads as usize).max(1);
                    let topo =
                        Topology::build_threads(mesh.vertex_count(), mesh.triangles(), t).unwrap();
                    let (pos, tris) = (mesh.positions(), mesh.triangles());
                    if op == "partial" {
                        drop(black_box(decompose_partial_threads(pos, tris, &topo, t)));
                    } else {
                        drop(black_box(
                            decompose_parts_threads(pos, tris, &topo, t).unwrap(),
                        ));
                    }
                }
                "topology" => drop(black_box(
                    Topology::build_threads(
                        mesh.vertex_count(),
                        mesh.triangles(),
                        (threads as usize).max(1),
                    )
                    .unwrap(),
                )),
                "verify" if trace => {
                    let (c, w) = (thread_cpu_ms(), Instant::now());
                    let mut cb = |f: f32| {
                        eprintln!(
                            "  {f:.2} at {:.1} ms CPU, {:.1} ms wall",
                            thread_cpu_ms() - c,
                            w.elapsed().as_secs_f64() * 1e3
                        );
                        true
                    };
                    drop(black_box(
                        verify_with_progress(&sealed, &keys, &params, &mut cb).unwrap(),
                    ))
                }
                "seal" => {
                    let mut m = mesh.clone();
                    let (c, w) = (thread_cpu_ms(), Instant::now());
                    let mut cb = |f: f32| {
                        if trace {
                            eprintln!(
                                "  {f:.2} at {:.1} ms CPU, {:.1} ms wall",
                                thread_cpu_ms() - c,
                                w.elapsed().as_secs_f64() * 1e3
                            );
                        }
                        true
                    };
                    let stats = seal_with_progress(&mut m, &keys, &params, &opts, &mut cb)
                        .unwrap_or_else(|e| panic!("[{label}] cannot seal: {e}"));
                    black_box(&stats);
                    if identity.is_some() {
                        // FNV-1a over the sealed coordinates' bits.
                        let hash = m
                            .positions()
                            .iter()
                            .flatten()
                            .fold(0xcbf29ce484222325u64, |h, x| {
                                (h ^ x.to_bits()).wrapping_mul(0x100000001b3)
                            });
                        println!(
                            "sealed positions hash {hash:016x} (level {}, {} twins left)",
                            stats.step_level, stats.twin_edges_left
                        );
                    }
                }
                "verify" => drop(black_box(verify(&sealed, &keys, &params).unwrap())),
                _ => panic!("unknown op {op}"),
            }
            per_call.push(thread_cpu_ms() - c);
        }
        let cpu_mean = (thread_cpu_ms() - c0) / n as f64;
        if op == "decompose" || op == "decompose-threads" || op == "partial" || op == "topology" {
            // Peak extra heap of one more call (the result included).
            let t = (threads as usize).max(1);
            let ((), peak) = peak_extra(|| {
                let topo =
                    Topology::build_threads(mesh.vertex_count(), mesh.triangles(), t).unwrap();
                if op != "topology" {
                    let (pos, tris) = (mesh.positions(), mesh.triangles());
                    drop(black_box(decompose_partial_threads(pos, tris, &topo, t)));
                }
                drop(black_box(topo));
            });
            eprintln!(
                "peak extra heap (topology{}): {:.0} B per vertex",
                if op == "topology" {
                    ""
                } else {
                    " + decompose_partial"
                },
                peak as f64 / mesh.vertex_count() as f64
            );
        }
        let wall_mean = t0.elapsed().as_secs_f64() * 1e3 / n as f64;
        let faults = (minor_faults() - f0) / n as u64;
        let min = per_call.iter().copied().fold(f64::INFINITY, f64::min);
        eprintln!(
            "{op} on {label} ({} vertices): {cpu_mean:.1} ms CPU, {wall_mean:.1} ms wall per call; CPU median {:.1} ms, min {min:.1} ms; {faults} page faults per call",
            mesh.vertex_count(),
            median(per_call),
        );
        return;
    }

    let tool = openmesh_tool(with_openmesh);
    let data_dir = std::env::temp_dir().join(format!("meshseal-bench-{}", std::process::id()));
    std::fs::create_dir_all(&data_dir).expect("temp dir");

    let started = Instant::now();
    let mut rows = Vec::new();
    for &label in &sizes {
        let t_gen = Instant::now();
        let mut case = make_case(label);
        let runs = runs_override.unwrap_or(if quick {
            default_runs(label).min(5)
        } else {
            default_runs(label)
        });
        let nv = case.xyz.len() / 3;
        let nf = case.idx.len() / 3;
        eprintln!(
            "[{label}] {} : {nv} vertices, {nf} faces (made in {:.1} s), {runs} runs",
            case.shape,
            t_gen.elapsed().as_secs_f64()
        );

        let import = measure(
            runs,
            || (),
            |_| Mesh::from_flat_f32(&case.xyz, &case.idx).unwrap(),
        );
        let mesh = Mesh::from_flat_f32(&case.xyz, &case.idx).unwrap();
        let decomposition = measure(runs, || (), |_| decompose(&mesh).unwrap());
        // The calibrated budget where the mesh can be sealed with it, else 0.
        let mut params = params.clone();
        params.threads = 1;
        let mut probe = mesh.clone();
        if let Err(meshseal::Error::SealFailed(why)) = seal(&mut probe, &keys, &params) {
            eprintln!(
                "[{label}] cannot seal at budget {}: {why}; using budget 0",
                params.translation_budget
            );
            params.translation_budget = 0.0;
        }
        drop(probe);
        let seal_t = measure(
            runs,
            || mesh.clone(),
            |mut m| {
                let stats = seal(&mut m, &keys, &params).unwrap();
                (m, stats)
            },
        );
        let mut sealed = mesh.clone();
        seal(&mut sealed, &keys, &params).unwrap();
        let report = verify(&sealed, &keys, &params).unwrap();
        assert!(report.authentic, "{label}: sealed mesh does not verify");
        drop(report);
        let verify_t = measure(runs, || (), |_| verify(&sealed, &keys, &params).unwrap());
        // The callback's overhead: plain and tracked verify interleaved, so
        // that both see the same machine load.
        // At least 7 pairs, the two orders alternating: three runs of a
        // second-long call moved by more than the 1% target here.
        let (mut plain, mut tracked, mut calls) = (Vec::new(), Vec::new(), 0);
        for pair in 0..runs.max(7) {
            let tracked_first = pair % 2 == 1;
            let mut run_tracked = || {
                let mut n = 0;
                let c = thread_cpu_ms();
                let r = verify_with_progress(&sealed, &keys, &params, &mut |_| {
                    n += 1;
                    true
                });
                let ms = thread_cpu_ms() - c;
                drop(black_box(r.unwrap()));
                (ms, n)
            };
            let first = tracked_first.then(&mut run_tracked);
            let c = thread_cpu_ms();
            drop(black_box(verify(&sealed, &keys, &params).unwrap()));
            plain.push(thread_cpu_ms() - c);
            let (ms, n) = first.unwrap_or_else(run_tracked);
            tracked.push(ms);
            calls = n;
        }
        // Interference only adds time: the fastest run of each kind is the
        // steadiest estimate of its own cost.
        let fastest = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
        let overhead = fastest(&tracked) / fastest(&plain) - 1.0;
        // The same comparison between the plain runs of odd and even pairs:
        // what the machine's noise alone makes of it.
        let half =
            |odd: usize| -> Vec<f64> { plain.iter().skip(odd).step_by(2).copied().collect() };
        let noise = (fastest(&half(0)) / fastest(&half(1)) - 1.0).abs();
        let progress = (median(tracked), median(plain), calls, overhead, noise);
        let scaling = (threads > 1).then(|| {
            let mut par = params.clone();
            par.threads = threads;
            // (wall, calling thread's CPU) medians. Run r seals with identity
            // r + 1 on both thread counts: a seal's passes depend on its
            // identity, and fresh identities made the two sides' seals
            // different seals.
            let time = |p: &Params, op: &str| {
                let (mut w, mut c) = (Vec::with_capacity(runs), Vec::with_capacity(runs));
                for r in 0..runs {
                    let mut m = mesh.clone();
                    let c0 = thread_cpu_ms();
                    let t0 = Instant::now();
                    if op == "seal" {
                        let opts = meshseal::SealOptions {
                            identity: Some(r as u64 + 1),
                            ..Default::default()
                        };
                        black_box(meshseal::seal_with(&mut m, &keys, p, &opts).unwrap());
                    } else {
                        drop(black_box(verify(&sealed, &keys, p).unwrap()));
                    }
                    w.push(t0.elapsed().as_secs_f64() * 1e3);
                    c.push(thread_cpu_ms() - c0);
                }
                (median(w), median(c))
            };
            let (s1, sn) = (time(&params, "seal"), time(&par, "seal"));
            let (v1, vn) = (time(&params, "verify"), time(&par, "verify"));
            eprintln!(
                "[{label}] {threads} threads: seal wall {:.1} -> {:.1} ms, CPU of the calling thread {:.1} -> {:.1} ms; verify wall {:.1} -> {:.1}, CPU {:.1} -> {:.1}",
                s1.0, sn.0, s1.1, sn.1, v1.0, vn.0, v1.1, vn.1
            );
            Scaling { threads, seal: [s1, sn], verify: [v1, vn] }
        });
        drop(mesh);

        // Baselines on the sealed data (what a host would store and read back).
        let (xyz, idx) = flatten(sealed.positions(), sealed.triangles());
        let shape = std::mem::take(&mut case.shape);
        drop(case);
        let sha = measure(runs.max(5), || (), |_| sha256(&xyz, &idx));
        let openmesh = tool.as_ref().and_then(|tool| {
            let ply = keep_ply
                .as_ref()
                .unwrap_or(&data_dir)
                .join(format!("{label}.ply"));
            write_ply(&ply, &xyz, &idx).expect("write PLY");
            let r = openmesh_read_ms(tool, &ply, runs, nv);
            if keep_ply.is_none() {
                let _ = std::fs::remove_file(&ply);
            }
            r
        });
        let row = Row {
            label,
            shape,
            nv,
            nf,
            runs,
            import,
            decompose: decomposition,
            seal: seal_t,
            verify: verify_t,
            sha,
            openmesh,
            budget: params.translation_budget,
            progress,
            scaling,
        };
        eprintln!(
            "[{label}] wall medians: decompose {:.1} ms, seal {:.1} ms, verify {:.1} ms, sha256 {:.1} ms, openmesh {}",
            row.decompose.wall,
            row.seal.wall,
            row.verify.wall,
            row.sha.wall,
            row.openmesh.map_or("n/a".into(), |v| format!("{:.1} ms", v.1))
        );
        rows.push(row);
    }
    let _ = std::fs::remove_dir_all(&data_dir);
    print_tables(&rows);
    println!(
        "\n(total {:.0} s; medians of the runs shown, one thread, release build)",
        started.elapsed().as_secs_f64()
    );
}

fn print_tables(rows: &[Row]) {
    let ns_v = |ms: f64, nv: usize| ms * 1e6 / nv as f64;
    let bpv = |b: usize, nv: usize| b as f64 / nv as f64;
    println!("\n### Times: median thread CPU ms (one core), and ratios to the baselines\n");
    println!("| size | mesh | vertices | runs | budget | decompose | seal | verify | import | SHA-256 | OpenMesh read | verify / SHA-256 | verify / OpenMesh |");
    println!("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for r in rows {
        let om = r.openmesh.map_or("n/a".into(), |v| format!("{:.1}", v.0));
        let om_ratio = r
            .openmesh
            .map_or("n/a".into(), |v| format!("{:.2}x", r.verify.cpu / v.0));
        println!(
            "| {} | {} | {} | {} | {} | {:.1} | {:.1} | {:.1} | {:.1} | {:.2} | {} | {:.1}x | {} |",
            r.label,
            r.shape,
            r.nv,
            r.runs,
            r.budget,
            r.decompose.cpu,
            r.seal.cpu,
            r.verify.cpu,
            r.import.cpu,
            r.sha.cpu,
            om,
            r.verify.cpu / r.sha.cpu,
            om_ratio
        );
    }
    println!("\n### Wall-clock medians (ms; noisy on a shared machine)\n");
    println!("| size | decompose | seal | verify | import | SHA-256 | OpenMesh read |");
    println!("|---|---:|---:|---:|---:|---:|---:|");
    for r in rows {
        println!(
            "| {} | {:.1} | {:.1} | {:.1} | {:.1} | {:.2} | {} |",
            r.label,
            r.decompose.wall,
            r.seal.wall,
            r.verify.wall,
            r.import.wall,
            r.sha.wall,
            r.openmesh.map_or("n/a".into(), |v| format!("{:.1}", v.1))
        );
    }
    println!("\n### Per vertex: CPU time (ns) and peak extra heap (bytes)\n");
    println!("| size | faces | decompose ns/v | seal ns/v | verify ns/v | decompose B/v | seal B/v | verify B/v | import B/v |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for r in rows {
        println!(
            "| {} | {} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} |",
            r.label,
            r.nf,
            ns_v(r.decompose.cpu, r.nv),
            ns_v(r.seal.cpu, r.nv),
            ns_v(r.verify.cpu, r.nv),
            bpv(r.decompose.peak, r.nv),
            bpv(r.seal.peak, r.nv),
            bpv(r.verify.peak, r.nv),
            bpv(r.import.peak, r.nv),
        );
    }
    println!(
        "\n### Progress callback: verify with and without it (CPU medians of at least 7 interleaved pairs; overhead: fastest with over fastest without)\n"
    );
    println!("| size | plain ms | with callback ms | overhead | calls |");
    println!("|---|---:|---:|---:|---:|");
    for r in rows {
        let (t, p, n, o, _) = r.progress;
        println!(
            "| {} | {p:.1} | {t:.1} | {:+.1}% | {n} |",
            r.label,
            100.0 * o
        );
    }
    if rows.iter().any(|r| r.scaling.is_some()) {
        println!("\n### Threads: wall and calling-thread CPU medians (ms), same runs\n");
        println!("Wall speed-up is what this (shared) machine gave; the critical-path");
        println!("estimate is one-thread CPU over the calling thread's CPU with N threads.\n");
        println!("| size | threads | seal wall 1 / N | wall speed-up | critical-path speed-up | verify wall 1 / N | wall speed-up | critical-path speed-up |");
        println!("|---|---:|---:|---:|---:|---:|---:|---:|");
        for r in rows {
            if let Some(sc) = r.scaling {
                let (sw, scp) = Scaling::speedups(sc.seal);
                let (vw, vcp) = Scaling::speedups(sc.verify);
                println!(
                    "| {} | {} | {:.1} / {:.1} | {sw:.2}x | {scp:.2}x | {:.1} / {:.1} | {vw:.2}x | {vcp:.2}x |",
                    r.label, sc.threads, sc.seal[0].0, sc.seal[1].0, sc.verify[0].0, sc.verify[1].0
                );
            }
        }
    }
    print_targets(rows);
}

/// The targets of issue 14 and whether this run meets them.
fn print_targets(rows: &[Row]) {
    println!("\n### Targets (issue 14; 1M vertices, one core, thread CPU medians)\n");
    println!("| target | measured | met? |");
    println!("|---|---|---|");
    let verdict = |ok: bool| if ok { "yes" } else { "**no**" };
    let line = |what: &str, measured: String, ok: Option<bool>| {
        println!(
            "| {what} | {measured} | {} |",
            ok.map_or("not measured", verdict)
        );
    };
    let m1 = rows.iter().find(|r| r.label == "1m");
    let at_1m = |what: &str, limit: f64, get: &dyn Fn(&Row) -> f64| match m1 {
        Some(r) => {
            let v = get(r);
            line(
                what,
                format!("{v:.1} ms ({:.1}x the target)", v / limit),
                Some(v <= limit),
            )
        }
        None => line(what, "1m not in --sizes".into(), None),
    };
    at_1m("verify <= 150 ms", 150.0, &|r| r.verify.cpu);
    at_1m("seal <= 250 ms", 250.0, &|r| r.seal.cpu);
    at_1m("decomposition <= 80 ms", 80.0, &|r| r.decompose.cpu);
    match m1.and_then(|r| r.openmesh.map(|o| (r, o.0))) {
        Some((r, om)) => line(
            "verify <= 0.2x the OpenMesh read",
            format!("{:.2}x (OpenMesh {om:.1} ms)", r.verify.cpu / om),
            Some(r.verify.cpu <= 0.2 * om),
        ),
        None => line("verify <= 0.2x the OpenMesh read", "n/a".into(), None),
    }
    match m1 {
        Some(r) => line(
            "verify <= 4x SHA-256",
            format!(
                "{:.1}x (SHA-256 {:.1} ms)",
                r.verify.cpu / r.sha.cpu,
                r.sha.cpu
            ),
            Some(r.verify.cpu <= 4.0 * r.sha.cpu),
        ),
        None => line("verify <= 4x SHA-256", "1m not in --sizes".into(), None),
    }
    // Linearity: every size from 100K to 4M within +-25% of the median time
    // per vertex over those sizes.
    let big: Vec<&Row> = rows
        .iter()
        .filter(|r| matches!(r.label, "100k" | "1m" | "4m"))
        .collect();
    for (what, get) in [
        ("decompose", (|r: &Row| r.decompose.cpu) as fn(&Row) -> f64),
        ("seal", |r: &Row| r.seal.cpu),
        ("verify", |r: &Row| r.verify.cpu),
    ] {
        let name = format!("{what}: time per vertex within +-25%, 100K..4M");
        if big.len() < 2 {
            line(&name, "needs two of 100k, 1m, 4m".into(), None);
            continue;
        }
        let per: Vec<f64> = big.iter().map(|r| get(r) * 1e6 / r.nv as f64).collect();
        let mid = median(per.clone());
        let worst = per
            .iter()
            .map(|x| (x / mid - 1.0).abs())
            .fold(0.0f64, f64::max);
        let list: Vec<String> = big
            .iter()
            .zip(&per)
            .map(|(r, x)| format!("{} {x:.0}", r.label))
            .collect();
        line(
            &name,
            format!(
                "{} ns/v (worst {:.0}% off the median)",
                list.join(", "),
                100.0 * worst
            ),
            Some(worst <= 0.25),
        );
    }
    let (peak, at) = rows
        .iter()
        .flat_map(|r| {
            [r.decompose.peak, r.seal.peak, r.verify.peak]
                .map(|b| (b as f64 / r.nv as f64, r.label))
        })
        .fold((0.0, ""), |a, b| if b.0 > a.0 { b } else { a });
    line(
        "peak extra memory <= 150 B/vertex",
        format!("{peak:.0} B/v (worst at {at})"),
        (!rows.is_empty()).then_some(peak <= 150.0),
    );
    match m1.and_then(|r| r.scaling) {
        Some(sc) => {
            let (sw, scp) = Scaling::speedups(sc.seal);
            let (vw, vcp) = Scaling::speedups(sc.verify);
            line(
                &format!("threads >= 1.7x on 2 cores (here {} threads)", sc.threads),
                format!(
                    "critical path: seal {scp:.2}x, verify {vcp:.2}x; wall on this machine: seal {sw:.2}x, verify {vw:.2}x"
                ),
                Some(scp >= 1.7 && vcp >= 1.7),
            )
        }
        None => line(
            "threads >= 1.7x on 2 cores",
            "run with --threads 2 --sizes 1m".into(),
            None,
        ),
    }
    let worst = rows
        .iter()
        .map(|r| r.progress.3)
        .fold(f64::NEG_INFINITY, f64::max);
    let noise = rows.iter().map(|r| r.progress.4).fold(0.0, f64::max);
    // Where runs without the callback differ among themselves by more than
    // the target, the comparison cannot tell 1% apart: said, not judged.
    let met = if rows.is_empty() {
        "not measured"
    } else if noise > 0.01 {
        "not resolved"
    } else {
        verdict(worst < 0.01)
    };
    println!(
        "| progress callback overhead < 1% | {:+.1}% at worst (fastest of at least 7 interleaved runs each; the runs without it differ by up to {:.1}% among themselves) | {met} |",
        100.0 * worst,
        100.0 * noise
    );
    line(
        "whole-process meshseal verify <= 0.5x OpenMesh (1.1M binary PLY)",
        "not measured here (see BENCHMARKS.md: --keep-ply)".into(),
        None,
    );
}
