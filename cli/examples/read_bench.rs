//! Throughput of the file readers (issue 14): the 1.1M-vertex mesh of the
//! benchmark (`bunny_remesh_70k.off` refined twice by 1-to-4 subdivision, here
//! with plain midpoints), encoded in memory as the CLI writes it (float32),
//! then parsed from memory by each reader: median thread CPU time of N runs
//! and MB/s of file bytes; the binary PLY also in big-endian byte order. Also
//! the building of the library's `Mesh` from the parsed buffers
//! (`mesh_from_raw`: no copy, the cheap checks) and a whole `read_mesh` of a
//! binary PLY file in the page cache (streamed through the reader's 1 MiB
//! buffer, as the tool reads it).
//!
//! ```sh
//! cargo run --release -p meshseal-cli --example read_bench -- [--levels L] [--runs N] [--binary-only]
//! ```
//! `--levels 0` reads the 70K bunny itself; the shared meshes folder can be
//! moved with `MESHSEAL_SHARED_MESHES=/path`.

use meshseal_cli::commands::mesh_from_raw;
use meshseal_cli::io::{self, Format, MeshOut, Stored, WriteOptions};
use std::hint::black_box;
use std::path::PathBuf;

fn thread_cpu_ms() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: valid pointer to a timespec.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 * 1e3 + ts.tv_nsec as f64 * 1e-6
}

/// Median and minimum thread CPU ms of `runs` calls.
fn time<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, f64) {
    let mut v: Vec<f64> = (0..runs)
        .map(|_| {
            let c = thread_cpu_ms();
            black_box(f());
            thread_cpu_ms() - c
        })
        .collect();
    v.sort_by(f64::total_cmp);
    (v[v.len() / 2], v[0])
}

/// A little-endian PLY as the tool writes it (float x y z, list uchar int)
/// rewritten in big-endian byte order.
fn big_endian(le: &[u8], vertices: usize, faces: usize) -> Vec<u8> {
    let end = b"end_header\n";
    let body = le.windows(end.len()).position(|w| w == end).unwrap() + end.len();
    let header =
        String::from_utf8_lossy(&le[..body]).replace("binary_little_endian", "binary_big_endian");
    let mut out = header.into_bytes();
    let (v, f) = le[body..].split_at(vertices * 12);
    assert_eq!(f.len(), faces * 13);
    out.extend(v.chunks_exact(4).flat_map(|w| [w[3], w[2], w[1], w[0]]));
    for r in f.chunks_exact(13) {
        out.push(r[0]);
        out.extend(
            r[1..]
                .chunks_exact(4)
                .flat_map(|w| [w[3], w[2], w[1], w[0]]),
        );
    }
    out
}

fn main() {
    let mut levels = 2u32;
    let mut runs = 7usize;
    let mut binary_only = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--levels" => {
                levels = args
                    .next()
                    .and_then(|v| v.parse().ok())
                    .expect("--levels L")
            }
            "--runs" => runs = args.next().and_then(|v| v.parse().ok()).expect("--runs N"),
            "--binary-only" => binary_only = true,
            "--bench" => {}
            other => panic!("unknown argument {other} (--levels L, --runs N, --binary-only)"),
        }
    }
    let dir = std::env::var_os("MESHSEAL_SHARED_MESHES")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/meshes"));
    let base = io::read_mesh(&dir.join("bunny_remesh_70k.off")).expect("the shared bunny");
    let (mut pos, mut tris) = (base.positions, base.triangles);
    for _ in 0..levels {
        (pos, tris) = meshseal::shapes::subdivide(&pos, &tris, |a, b| {
            [
                0.5 * (a[0] + b[0]),
                0.5 * (a[1] + b[1]),
                0.5 * (a[2] + b[2]),
            ]
        });
    }
    // Stored as float32, as a sealed float32 mesh is.
    let pos: Vec<[f64; 3]> = pos.iter().map(|p| p.map(|c| c as f32 as f64)).collect();
    let out = MeshOut {
        positions: &pos,
        triangles: &tris,
        stored: Stored::F32,
        colors: None,
    };
    println!(
        "{} vertices, {} faces; median (min) of {runs} runs, thread CPU\n",
        pos.len(),
        tris.len()
    );
    println!("| reader | file MB | ms | MB/s |");
    println!("|---|---:|---:|---:|");
    let mut ply_bytes = Vec::new();
    for (label, format, ply_ascii) in [
        ("PLY binary_little_endian", Format::Ply, false),
        ("PLY ascii", Format::Ply, true),
        ("OFF", Format::Off, false),
        ("OBJ", Format::Obj, false),
    ] {
        if binary_only && (format != Format::Ply || ply_ascii) {
            continue;
        }
        let bytes = io::encode_mesh(&out, format, WriteOptions { ply_ascii });
        let back = io::parse_mesh(&bytes, format, "x").unwrap();
        assert_eq!(back.positions, pos, "{label}");
        assert_eq!(back.triangles, tris, "{label}");
        let (med, min) = time(runs, || io::parse_mesh(&bytes, format, "x").unwrap());
        let mb = bytes.len() as f64 / 1e6;
        println!(
            "| {label} | {mb:.1} | {med:.1} ({min:.1}) | {:.0} ({:.0}) |",
            mb / med * 1e3,
            mb / min * 1e3
        );
        if format == Format::Ply && !ply_ascii {
            ply_bytes = bytes;
        }
    }
    // The same file in big-endian byte order (the same fast reader).
    let be = big_endian(&ply_bytes, pos.len(), tris.len());
    assert_eq!(
        io::parse_mesh(&be, Format::Ply, "x").unwrap().positions,
        pos
    );
    let (med, min) = time(runs, || io::parse_mesh(&be, Format::Ply, "x").unwrap());
    let mb = be.len() as f64 / 1e6;
    println!(
        "| PLY binary_big_endian | {mb:.1} | {med:.1} ({min:.1}) | {:.0} ({:.0}) |",
        mb / med * 1e3,
        mb / min * 1e3
    );
    let raw = io::parse_mesh(&ply_bytes, Format::Ply, "x").unwrap();
    let (med, min) = time(runs, || mesh_from_raw(raw.clone(), "x").unwrap());
    let (cmed, cmin) = time(runs, || raw.clone());
    println!(
        "\nmesh_from_raw (Mesh::new on the parsed buffers, no copy): {:.1} ({:.1}) ms",
        med - cmed,
        min - cmin
    );
    let file = std::env::temp_dir().join(format!("meshseal-read-bench-{}.ply", std::process::id()));
    std::fs::write(&file, &ply_bytes).unwrap();
    let (med, min) = time(runs, || io::read_mesh(&file).unwrap());
    let _ = std::fs::remove_file(&file);
    println!(
        "read_mesh of the binary PLY file (page cache, streamed through a 1 MiB buffer): {med:.1} ({min:.1}) ms, {:.0} MB/s",
        ply_bytes.len() as f64 / 1e3 / med
    );
}
