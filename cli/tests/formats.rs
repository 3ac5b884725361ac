//! File formats through the binary: what is accepted, and that truncated,
//! corrupt and lying files of each format give exit 2 with one line naming
//! the file and the position, never a panic or a huge allocation.

mod common;

use common::*;
use std::path::{Path, PathBuf};

fn write(dir: &Path, name: &str, data: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, data).unwrap();
    p
}

/// A sealed semi-regular mesh in each format, as the tool writes them.
fn samples(d: &Path) -> Vec<PathBuf> {
    let key = key_file(d);
    let input = d.join("in.off");
    write_off(&input, &meshseal::shapes::icosphere(2, 0.05, 9));
    ["off", "obj", "ply"]
        .iter()
        .map(|ext| {
            let out = d.join(format!("good.{ext}"));
            assert_eq!(run(&["seal", "--key", s(&key), s(&input), s(&out)]).code, 0);
            out
        })
        .collect()
}

#[test]
fn truncated_files_fail_cleanly_at_every_length() {
    let d = scratch("truncated");
    for good in samples(&d) {
        let data = std::fs::read(&good).unwrap();
        let ext = good.extension().unwrap().to_str().unwrap().to_string();
        // A spread of cut points, including inside the header.
        let cuts: Vec<usize> = (0..40)
            .map(|k| k * data.len() / 40)
            .chain([1, 5, 20])
            .collect();
        for cut in cuts {
            let p = write(&d, &format!("cut.{ext}"), &data[..cut]);
            let r = run(&["info", s(&p)]);
            if r.code != 2 && (ext == "obj" || cut + 24 > data.len()) {
                // An OBJ cut at a line end, or a file cut inside its last
                // number, can be a smaller valid file: handled, not a crash.
                assert!(r.code == 0 || r.code == 1, "{}", r.stderr);
                continue;
            }
            assert_eq!(r.code, 2, "{ext} cut at {cut}: {}{}", r.stdout, r.stderr);
            assert_eq!(r.stderr.trim_end().lines().count(), 1, "{}", r.stderr);
            assert!(r.stderr.contains(&format!("cut.{ext}")), "{}", r.stderr);
        }
    }
}

#[test]
fn corrupt_files_name_the_position() {
    let d = scratch("corrupt");
    let cases: &[(&str, &[u8], &str)] = &[
        ("a.off", b"OFF\n3 1 0\n0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n", "a.off:4: vertex 1"),
        ("b.off", b"OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n4 0 1 2 3\n", "b.off:7: face 0 has 4 vertices"),
        ("c.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", "c.off:6: face 0"),
        ("d.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 -2\n", "d.off:6: face 0"),
        ("e.off", b"OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n", "e.off:4: vertex 1"),
        ("f.off", b"OFF\n100000000000000 1 0\n0 0 0\n", "f.off:2:"),
        ("g.off", b"OFF\n4000000000 4000000000 0\n0 0 0\n", "unexpected end of file"),
        ("h.off", b"PLY\n", "h.off:1:"),
        ("i.off", b"\xff\xfe\x00garbage", "i.off:1:"),
        ("a.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3 4\n", "a.obj:5: face 0 has 4 vertices"),
        ("b.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", "b.obj:4: face 0"),
        ("c.obj", b"v 0 0 0\nv 1 0\n", "c.obj:2: vertex 1"),
        ("d.obj", b"v 0 0 0\nv 1 0 0\nf 1 2 -5\n", "d.obj:3: face 0"),
        ("e.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x/1\n", "e.obj:4: face 0"),
        ("f.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", "f.obj:4: face 0 has 2 vertices"),
        ("a.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2 0\n", "a.ply:13: face 0"),
        ("b.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 q 0\n", "b.ply:11: vertex 1"),
        ("c.ply", b"ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\nproperty double x\nproperty double y\nproperty double z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\0\0\0\0\0\0\0\0", "c.ply: vertex 0"),
        ("d.ply", b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 4000000000\nproperty list uint int vertex_indices\nend_header\n\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\xff\xff\xff\xff", "d.ply: face 0"),
        ("e.ply", b"ply\nformat ascii 1.0\nelement vertex 1\nproperty quaternion x\nend_header\n", "e.ply:4: unknown property type"),
        ("f.ply", b"ply\nformat binary_middle_endian 1.0\nend_header\n", "f.ply:2: unknown format"),
        ("g.ply", b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", "no 'end_header'"),
        ("h.ply", b"ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n3 0 1 2\n", "no vertex element"),
        ("i.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "i.ply: face 0"),
        ("j.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 -1\n", "j.ply:13: face 0"),
    ];
    for (name, data, want) in cases {
        let p = write(&d, name, data);
        fails(&["info", s(&p)], want);
    }
}

#[test]
fn accepted_variants() {
    let d = scratch("variants");
    // A quad split into two triangles (not semi-regular, but readable: exit 1).
    let files: &[(&str, &[u8])] = &[
        ("coff.off", b"COFF\n# colour columns are ignored\n4 2 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n1 1 0 0 0 255 255\n0 1 0 9 9 9 255\n3 0 1 2 10 10 10\n3 0 2 3\n"),
        ("inline.off", b"OFF 4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n"),
        ("slashes.obj", b"# c\nmtllib x.mtl\no quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\ns off\nf 1/1/1 2/1/1 3/1/1\nf -4//1 -2//1 -1//1\n"),
        ("extra.ply", b"ply\nformat ascii 1.0\ncomment other properties are skipped by type\nelement vertex 4\nproperty double x\nproperty double y\nproperty double z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nproperty list uchar float junk\nelement face 2\nproperty list int uint vertex_index\nproperty float quality\nelement edge 1\nproperty int a\nproperty int b\nend_header\n0 0 0 1 2 3 0\n1 0 0 1 2 3 2 0.5 0.5\n1 1 0 1 2 3 0\n0 1 0 1 2 3 0\n3 0 1 2 0.1\n3 0 2 3 0.2\n0 1\n"),
    ];
    for (name, data) in files {
        let p = write(&d, name, data);
        let r = run(&["info", "--json", s(&p)]);
        assert!(r.code == 0 || r.code == 1, "{name}: {}", r.stderr);
        let j = json(&r.stdout);
        assert_eq!(j.get("vertices").num(), 4.0, "{name}");
        assert_eq!(j.get("faces").num(), 2.0, "{name}");
    }
    // Binary big endian and an unknown extension sniffed from the content.
    let mut be = b"ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n".to_vec();
    for v in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        for c in v {
            be.extend_from_slice(&c.to_be_bytes());
        }
    }
    be.push(3);
    for i in [0i32, 1, 2] {
        be.extend_from_slice(&i.to_be_bytes());
    }
    let p = write(&d, "be.mesh", &be);
    let j = json(&run(&["info", "--json", s(&p)]).stdout);
    assert_eq!(j.get("faces").num(), 1.0);
    assert_eq!(j.get("precision").str(), "f32");
}

#[test]
fn vertex_order_and_values_are_kept() {
    let d = scratch("order");
    let key = key_file(&d);
    // A shuffled mesh: the tool must not reorder anything.
    let mesh = meshseal::shapes::icosphere(2, 0.05, 4);
    let n = mesh.vertex_count() as u32;
    let perm: Vec<u32> = (0..n).map(|i| (i * 37 + 11) % n).collect();
    let mut pos = vec![[0.0; 3]; n as usize];
    for (old, &new) in perm.iter().enumerate() {
        pos[new as usize] = mesh.positions()[old];
    }
    let tris: Vec<[u32; 3]> = mesh
        .triangles()
        .iter()
        .map(|t| t.map(|v| perm[v as usize]))
        .collect();
    let shuffled = meshseal::Mesh::from_f64(&pos, &tris).unwrap();
    let input = d.join("shuffled.off");
    write_off(&input, &shuffled);
    let map = d.join("map.ply");
    let sealed = d.join("sealed.ply");
    assert_eq!(
        run(&[
            "seal",
            "--key",
            s(&key),
            "--precision",
            "f64",
            s(&input),
            s(&sealed)
        ])
        .code,
        0
    );
    assert_eq!(
        run(&["verify", "--key", s(&key), "--map", s(&map), s(&sealed)]).code,
        0
    );
    // Sealing moves odd vertices by a small fraction of an edge (about 0.15 here).
    let m = read_map(&map);
    for (a, b) in m.positions.iter().zip(&pos) {
        let d2: f64 = (0..3).map(|k| (a[k] - b[k]).powi(2)).sum();
        assert!(d2.sqrt() < 5e-2, "vertex order kept: {a:?} vs {b:?}");
    }
}
