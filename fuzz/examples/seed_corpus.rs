//! Writes the seed corpora of the fuzz targets into fuzz/corpus/<target>/:
//! generated semi-regular shapes, and the shared test meshes of at most
//! `MAX_VERTICES` vertices (MESHSEAL_MESHES or ../shared/meshes), in the
//! buffer format of fuzz/src/lib.rs.
//!
//! `cargo run --manifest-path fuzz/Cargo.toml --example seed_corpus`

use meshseal::{shapes, Mesh, Precision};
use meshseal_fuzz::encode;
use std::path::{Path, PathBuf};

const MAX_VERTICES: usize = 1000;

/// Minimal OFF reader (the CLI has the full one): None on anything unexpected.
fn read_off(path: &Path) -> Option<Mesh> {
    let text = std::fs::read_to_string(path).ok()?;
    let mut tok = text
        .lines()
        .map(|l| l.split('#').next().unwrap_or(""))
        .flat_map(|l| l.split_whitespace())
        .skip(1);
    let mut next = || tok.next();
    let nv: usize = next()?.parse().ok()?;
    let nf: usize = next()?.parse().ok()?;
    next()?;
    if nv > MAX_VERTICES {
        return None;
    }
    let mut pos = Vec::with_capacity(nv);
    for _ in 0..nv {
        pos.push([
            next()?.parse().ok()?,
            next()?.parse().ok()?,
            next()?.parse().ok()?,
        ]);
    }
    let mut tris = Vec::with_capacity(nf);
    for _ in 0..nf {
        if next()? != "3" {
            return None;
        }
        tris.push([
            next()?.parse().ok()?,
            next()?.parse().ok()?,
            next()?.parse().ok()?,
        ]);
    }
    Mesh::new(pos, tris, Precision::F64).ok()
}

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut meshes: Vec<(String, Mesh)> = vec![
        ("ico1".into(), shapes::icosphere(1, 0.05, 1)),
        ("ico2".into(), shapes::icosphere(2, 0.05, 2)),
        ("octa2".into(), shapes::octasphere(2, 0.1, 3)),
        ("patch".into(), shapes::patch(3, 2, 0.1, 4)),
        ("torus_skew".into(), shapes::torus(8, 6, 1, 0.05, 5, true)),
        (
            "torus_regular".into(),
            shapes::torus(6, 4, 1, 0.05, 6, false),
        ),
        (
            "two_components".into(),
            shapes::union(
                &shapes::icosphere(1, 0.05, 7),
                &shapes::octasphere(1, 0.05, 8),
                [3.0, 0.0, 0.0],
            ),
        ),
    ];
    let shared = std::env::var_os("MESHSEAL_MESHES")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("../../shared/meshes"));
    match std::fs::read_dir(&shared) {
        Ok(dir) => {
            let mut files: Vec<PathBuf> = dir.filter_map(|e| e.ok().map(|e| e.path())).collect();
            files.sort();
            for p in files {
                if p.extension().is_some_and(|x| x == "off") {
                    if let Some(m) = read_off(&p) {
                        let name = p.file_stem().unwrap().to_string_lossy().into_owned();
                        meshes.push((name, m));
                    }
                }
            }
        }
        Err(_) => eprintln!(
            "no shared meshes at {} (generated seeds only)",
            shared.display()
        ),
    }
    for target in ["mesh_buffers", "seal_verify"] {
        let dir = root.join("corpus").join(target);
        std::fs::create_dir_all(&dir).expect("create corpus dir");
        for (name, m) in &meshes {
            for code in 0..4u8 {
                let path = dir.join(format!("seed_{name}_p{code}"));
                std::fs::write(&path, encode(m, code)).expect("write seed");
            }
        }
    }
    // The generator-driven targets start from a few fixed byte strings.
    for (target, seeds) in [
        (
            "shapes_seal_verify",
            vec![
                vec![0u8; 64],
                vec![1; 64],
                vec![3; 80],
                (0..=255).collect(),
                // A regular icosahedron under a key whose anonymous seal
                // verified tampered at a wrong level (stop 37's fix,
                // tests/core.rs `every_key_seals_a_regular_icosahedron_authentic`).
                REGULAR_ICOSAHEDRON_WRONG_LEVEL.to_vec(),
            ],
        ),
        (
            "params_seal_verify",
            vec![vec![3u8; 256], vec![0x80; 256], (0..=255).collect()],
        ),
    ] {
        let dir = root.join("corpus").join(target);
        std::fs::create_dir_all(&dir).expect("create corpus dir");
        for (i, s) in seeds.iter().enumerate() {
            std::fs::write(dir.join(format!("seed_{i}")), s).expect("write seed");
        }
    }
    // The file readers: every mesh in each format, plus hostile headers.
    use meshseal_cli::io::{encode_mesh, Format, MeshOut, Stored, WriteOptions};
    for (target, format) in [
        ("read_off", Format::Off),
        ("read_obj", Format::Obj),
        ("read_ply", Format::Ply),
    ] {
        let dir = root.join("corpus").join(target);
        std::fs::create_dir_all(&dir).expect("create corpus dir");
        for (name, m) in &meshes {
            let stored = if m.effective_precision() == Precision::F32 {
                Stored::F32
            } else {
                Stored::F64
            };
            let out = MeshOut {
                positions: m.positions(),
                triangles: m.triangles(),
                stored,
                colors: None,
            };
            for ply_ascii in [false, true] {
                let bytes = encode_mesh(&out, format, WriteOptions { ply_ascii });
                std::fs::write(dir.join(format!("seed_{name}_{ply_ascii}")), bytes)
                    .expect("write seed");
            }
        }
    }
    let hostile: [(&str, &[u8]); 6] = [
        ("read_off", b"OFF\n999999999999 999999999999 0\n0 0 0\n"),
        ("read_off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4294967295 0 1 2\n"),
        ("read_obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -3\nf 1/1/1 2//2 3\nf 1 2 4\n"),
        ("read_ply", b"ply\nformat ascii 1.0\nelement vertex 4294967295\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n"),
        ("read_ply", b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\nelement face 99999999999\nproperty list uint int vertex_indices\nend_header\n"),
        ("read_ply", b"ply\nformat binary_big_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n\x3f\x80\x00"),
    ];
    for (i, (target, bytes)) in hostile.iter().enumerate() {
        std::fs::write(
            root.join("corpus")
                .join(target)
                .join(format!("hostile_{i}")),
            bytes,
        )
        .expect("write seed");
    }
    println!(
        "seeded {} meshes into {}",
        meshes.len(),
        root.join("corpus").display()
    );
}

/// The input of the fuzzer's first `shapes_seal_verify` failure (a fresh
/// seal that read tampered), kept as a seed.
const REGULAR_ICOSAHEDRON_WRONG_LEVEL: [u8; 129] = [
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01,
    0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01,
    0x21, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x00, 0x2a, 0x00, 0x00, 0x00, 0x00,
    0x21, 0x21, 0x21, 0x21, 0x21, 0x21, 0x21, 0x21, 0x21, 0x21, 0x21, 0x21, 0x21, 0x21, 0x21, 0x21,
    0x21, 0x21, 0x21, 0x21, 0x21, 0x21, 0x21, 0x21, 0x21, 0x21, 0x21, 0x21, 0x21, 0x21, 0x21, 0x21,
    0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x80, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
    0x00,
];
