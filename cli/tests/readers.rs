//! The fast binary-PLY reader (issue 14) against the general value-by-value
//! reader: files larger than the reader's 1 MiB buffer (so they are streamed
//! from the file in pieces), in both byte orders and in unusual but
//! supported layouts, give exactly the buffers of the same mesh written as
//! ascii PLY (which only the general reader reads) and of the same bytes
//! parsed from memory; a broken file gives the same message either way.

mod common;

use common::*;
use meshseal_cli::io::{self, Format, RawMesh, Stored};
use std::fmt::Write as _;
use std::path::Path;

#[derive(Clone, Copy, PartialEq)]
enum Enc {
    Ascii,
    Le,
    Be,
}

/// A PLY property type: (header name, byte size, float?).
#[derive(Clone, Copy)]
struct Ty(&'static str, usize, bool);

const UCHAR: Ty = Ty("uchar", 1, false);
const CHAR: Ty = Ty("char", 1, false);
const USHORT: Ty = Ty("ushort", 2, false);
const INT: Ty = Ty("int", 4, false);
const UINT: Ty = Ty("uint", 4, false);
const FLOAT: Ty = Ty("float", 4, true);
const DOUBLE: Ty = Ty("double", 8, true);

/// How a test file lays out its mesh.
struct Layout {
    /// Vertex properties in file order; names other than x, y, z, red, green,
    /// blue get a value derived from the vertex index.
    vertex: &'static [(&'static str, Ty)],
    /// The face list's count and index types.
    count: Ty,
    index: Ty,
    /// Faces before vertices in the file.
    faces_first: bool,
    /// Extra elements of scalars before, between and after the two.
    extras: bool,
}

fn put(out: &mut Vec<u8>, text: &mut String, enc: Enc, ty: Ty, v: f64) {
    if enc == Enc::Ascii {
        match ty.0 {
            // Shortest round-trip text of the stored value.
            "float" => write!(text, "{} ", v as f32).unwrap(),
            "double" => write!(text, "{v} ").unwrap(),
            _ => write!(text, "{} ", v as i64).unwrap(),
        }
        return;
    }
    let mut b = match ty.0 {
        "float" => (v as f32).to_le_bytes().to_vec(),
        "double" => v.to_le_bytes().to_vec(),
        _ => (v as i64).to_le_bytes()[..ty.1].to_vec(),
    };
    if enc == Enc::Be {
        b.reverse();
    }
    out.extend_from_slice(&b);
}

fn extra(h: &mut String, name: &str, n: usize) {
    writeln!(h, "element {name} {n}\nproperty int a\nproperty uchar b").unwrap();
}

fn write_extra(out: &mut Vec<u8>, text: &mut String, enc: Enc, n: usize) {
    for i in 0..n {
        put(out, text, enc, INT, -(i as f64));
        put(out, text, enc, UCHAR, (i % 256) as f64);
        text.push('\n');
    }
}

/// The file bytes of `positions` (stored as float where the layout says so)
/// and `triangles`; `faces` lets a test put other lists than triangles.
fn encode(l: &Layout, enc: Enc, positions: &[[f64; 3]], faces: &[Vec<i64>]) -> Vec<u8> {
    let mut h = format!(
        "ply\nformat {} 1.0\ncomment test layout\n",
        match enc {
            Enc::Ascii => "ascii",
            Enc::Le => "binary_little_endian",
            Enc::Be => "binary_big_endian",
        }
    );
    let vertex_header = |h: &mut String| {
        writeln!(h, "element vertex {}", positions.len()).unwrap();
        for (name, ty) in l.vertex {
            writeln!(h, "property {} {name}", ty.0).unwrap();
        }
    };
    let face_header = |h: &mut String| {
        writeln!(
            h,
            "element face {}\nproperty list {} {} vertex_indices",
            faces.len(),
            l.count.0,
            l.index.0
        )
        .unwrap();
    };
    if l.extras {
        extra(&mut h, "material", 3);
    }
    if l.faces_first {
        face_header(&mut h);
    } else {
        vertex_header(&mut h);
    }
    if l.extras {
        extra(&mut h, "edge", 5);
    }
    if l.faces_first {
        vertex_header(&mut h);
    } else {
        face_header(&mut h);
    }
    if l.extras {
        extra(&mut h, "tail", 2);
    }
    h.push_str("end_header\n");
    let mut out = Vec::new();
    let mut text = String::new();
    let write_vertices = |out: &mut Vec<u8>, text: &mut String| {
        for (i, p) in positions.iter().enumerate() {
            for (name, ty) in l.vertex {
                let v = match *name {
                    "x" => p[0],
                    "y" => p[1],
                    "z" => p[2],
                    "red" => (i * 7 % 256) as f64,
                    "green" => (i * 11 % 256) as f64,
                    "blue" => (i * 13 % 256) as f64,
                    _ if ty.2 => i as f64 * 0.5,
                    _ => (i % 100) as f64,
                };
                put(out, text, enc, *ty, v);
            }
            text.push('\n');
        }
    };
    let write_faces = |out: &mut Vec<u8>, text: &mut String| {
        for f in faces {
            put(out, text, enc, l.count, f.len() as f64);
            for &i in f {
                put(out, text, enc, l.index, i as f64);
            }
            text.push('\n');
        }
    };
    if l.extras {
        write_extra(&mut out, &mut text, enc, 3);
    }
    if l.faces_first {
        write_faces(&mut out, &mut text);
    } else {
        write_vertices(&mut out, &mut text);
    }
    if l.extras {
        write_extra(&mut out, &mut text, enc, 5);
    }
    if l.faces_first {
        write_vertices(&mut out, &mut text);
    } else {
        write_faces(&mut out, &mut text);
    }
    if l.extras {
        write_extra(&mut out, &mut text, enc, 2);
    }
    let mut file = h.into_bytes();
    if enc == Enc::Ascii {
        file.extend_from_slice(text.as_bytes());
    } else {
        file.extend_from_slice(&out);
    }
    file
}

const LAYOUTS: [Layout; 4] = [
    // What the tool writes.
    Layout {
        vertex: &[("x", FLOAT), ("y", FLOAT), ("z", FLOAT)],
        count: UCHAR,
        index: INT,
        faces_first: false,
        extras: false,
    },
    // Colours, unsigned indices.
    Layout {
        vertex: &[
            ("x", FLOAT),
            ("y", FLOAT),
            ("z", FLOAT),
            ("red", UCHAR),
            ("green", UCHAR),
            ("blue", UCHAR),
        ],
        count: UCHAR,
        index: UINT,
        faces_first: false,
        extras: false,
    },
    // Doubles, properties out of order among others, a wide count type,
    // extra elements before, between and after.
    Layout {
        vertex: &[
            ("nx", FLOAT),
            ("z", DOUBLE),
            ("flags", CHAR),
            ("x", DOUBLE),
            ("y", DOUBLE),
            ("quality", USHORT),
        ],
        count: USHORT,
        index: INT,
        faces_first: false,
        extras: true,
    },
    // Faces first, mixed float and double, a 4-byte count.
    Layout {
        vertex: &[("y", FLOAT), ("x", DOUBLE), ("z", FLOAT), ("blue", UCHAR)],
        count: INT,
        index: UINT,
        faces_first: true,
        extras: true,
    },
];

/// What every layout's file must read back as.
fn expected(l: &Layout, positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> RawMesh {
    let ty = |axis: &str| l.vertex.iter().find(|(n, _)| *n == axis).unwrap().1;
    let all_float = ["x", "y", "z"].iter().all(|a| ty(a).0 == "float");
    let positions: Vec<[f64; 3]> = positions
        .iter()
        .map(|p| {
            let mut q = *p;
            for (k, axis) in ["x", "y", "z"].iter().enumerate() {
                if ty(axis).0 == "float" {
                    q[k] = p[k] as f32 as f64;
                }
            }
            q
        })
        .collect();
    let has_rgb = ["red", "green", "blue"]
        .iter()
        .all(|c| l.vertex.iter().any(|(n, _)| n == c));
    let colors = has_rgb.then(|| {
        (0..positions.len())
            .map(|i| {
                [
                    (i * 7 % 256) as u8,
                    (i * 11 % 256) as u8,
                    (i * 13 % 256) as u8,
                ]
            })
            .collect()
    });
    RawMesh {
        positions,
        triangles: triangles.to_vec(),
        stored: Some(if all_float { Stored::F32 } else { Stored::F64 }),
        colors,
        face_lines: None,
    }
}

/// (name, positions, triangles).
type TestMesh = (String, Vec<[f64; 3]>, Vec<[u32; 3]>);

fn meshes() -> Vec<TestMesh> {
    let mut v = Vec::new();
    // 40962 vertices: 1.6 MB as the tool writes it, above the 1 MiB buffer.
    let m = meshseal::shapes::icosphere(6, 0.05, 3);
    v.push((
        "icosphere(6)".into(),
        m.positions().to_vec(),
        m.triangles().to_vec(),
    ));
    // An open surface, with coordinates that are not float32 values.
    let m = meshseal::shapes::patch(12, 4, 0.02, 5);
    let p = m
        .positions()
        .iter()
        .map(|p| p.map(|c| c * 1.0000001 + 1e-9))
        .collect();
    v.push(("patch(12, 4)".into(), p, m.triangles().to_vec()));
    if let Some(path) = shared_mesh("fandisk_remesh_51k.off") {
        let raw = io::read_mesh(&path).unwrap();
        v.push(("fandisk_remesh_51k".into(), raw.positions, raw.triangles));
    }
    v
}

fn write(dir: &Path, name: &str, data: &[u8]) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, data).unwrap();
    p
}

#[test]
fn fast_reader_gives_the_general_readers_buffers() {
    let d = scratch("readers_same");
    for (what, positions, triangles) in meshes() {
        let faces: Vec<Vec<i64>> = triangles
            .iter()
            .map(|t| t.iter().map(|&i| i as i64).collect())
            .collect();
        for (k, l) in LAYOUTS.iter().enumerate() {
            let ascii = write(&d, "a.ply", &encode(l, Enc::Ascii, &positions, &faces));
            // The general reader (ascii is never on the fast path).
            let general = io::read_mesh(&ascii).unwrap();
            let want = expected(l, &positions, &triangles);
            assert_eq!(general.positions, want.positions, "{what} layout {k}");
            assert_eq!(general.triangles, want.triangles, "{what} layout {k}");
            assert_eq!(general.stored, want.stored, "{what} layout {k}");
            assert_eq!(general, want, "{what} layout {k}");
            for enc in [Enc::Le, Enc::Be] {
                let bytes = encode(l, enc, &positions, &faces);
                assert!(bytes.len() > 1 << 20, "{what}: {} bytes", bytes.len());
                let path = write(&d, "b.ply", &bytes);
                let streamed = io::read_mesh(&path).unwrap();
                let in_memory = io::parse_mesh(&bytes, Format::Ply, "b.ply").unwrap();
                assert_eq!(streamed, general, "{what} layout {k} {}", l.count.0);
                assert_eq!(in_memory, general, "{what} layout {k}");
            }
        }
        eprintln!(
            "{what}: {} vertices, {} layouts x (ascii, le, be) read alike",
            positions.len(),
            LAYOUTS.len()
        );
    }
}

#[test]
fn streamed_errors_are_the_in_memory_readers() {
    let d = scratch("readers_errors");
    let m = meshseal::shapes::icosphere(6, 0.05, 4);
    let positions = m.positions().to_vec();
    let faces: Vec<Vec<i64>> = m
        .triangles()
        .iter()
        .map(|t| t.iter().map(|&i| i as i64).collect())
        .collect();
    let (nv, nf) = (positions.len(), faces.len());
    let mut checked = 0;
    for enc in [Enc::Le, Enc::Be] {
        for l in [&LAYOUTS[0], &LAYOUTS[2]] {
            let good = encode(l, enc, &positions, &faces);
            let mut cases: Vec<(String, Vec<u8>, &str)> = Vec::new();
            let mut nan = positions.clone();
            nan[nv - 3][1] = f64::NAN;
            cases.push((
                "nan".into(),
                encode(l, enc, &nan, &faces),
                "not a finite number",
            ));
            let mut quad = faces.clone();
            quad[nf - 2].push(0);
            cases.push((
                "quad".into(),
                encode(l, enc, &positions, &quad),
                "has 4 vertices",
            ));
            let mut negative = faces.clone();
            negative[nf / 2][1] = -1;
            cases.push((
                "negative".into(),
                encode(l, enc, &positions, &negative),
                "is not a vertex index",
            ));
            for cut in [
                1,
                7,
                13 * 1000 + 5,
                good.len() / 5,
                good.len() - (1 << 20) - 3,
            ] {
                cases.push((
                    format!("cut {cut}"),
                    good[..good.len() - cut].to_vec(),
                    "unexpected end of file",
                ));
            }
            // A header claiming more vertices than the file holds.
            let text = String::from_utf8_lossy(&good[..200]).into_owned();
            let line = format!("element vertex {nv}\n");
            let at = text.find(&line).unwrap();
            let mut lying = good[..at].to_vec();
            lying.extend_from_slice(format!("element vertex {}\n", nv * 1000).as_bytes());
            lying.extend_from_slice(&good[at + line.len()..]);
            // (Its faces are read as vertices: which error comes first
            // depends on the bytes.)
            cases.push(("lying".into(), lying, "e.ply: vertex "));
            for (what, bytes, want) in cases {
                assert!(bytes.len() > 1 << 20);
                let path = write(&d, "e.ply", &bytes);
                let name = path.display().to_string();
                let streamed = io::read_mesh(&path).unwrap_err();
                let in_memory = io::parse_mesh(&bytes, Format::Ply, &name).unwrap_err();
                assert_eq!(streamed, in_memory, "{what}");
                assert!(streamed.contains(want), "{what}: {streamed}");
                assert!(streamed.starts_with(&name), "{what}: {streamed}");
                checked += 1;
            }
        }
    }
    eprintln!("{checked} broken files: the same message streamed and from memory");
}

/// The tool verifies on every core unless told otherwise; the library on one.
#[test]
fn threads_default_to_every_core_in_the_tool_and_one_in_the_library() {
    let parse = |extra: &[&str]| {
        let mut argv = vec!["verify", "--key", "k", "m.ply"];
        argv.splice(1..1, extra.iter().copied());
        match meshseal_cli::args::parse(argv.into_iter().map(Into::into)) {
            Ok(meshseal_cli::args::Command::Verify(a)) => a.params.threads,
            _ => panic!("verify arguments"),
        }
    };
    assert_eq!(parse(&[]), 0, "0 means every available core");
    assert_eq!(parse(&["--threads", "1"]), 1);
    assert_eq!(meshseal::Params::default().threads, 1);
    assert_eq!(meshseal::Params::calibrated().threads, 1);
}
