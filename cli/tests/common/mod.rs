//! Helpers shared by the end-to-end tests: run the binary, scratch folders,
//! the shared meshes, and small readers for what the tool writes (JSON, PLY
//! maps, PNG), so the tests check the files rather than trust the tool.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

pub const KEY_HEX: &str = "000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f";

pub struct Run {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

pub fn run(args: &[&str]) -> Run {
    let out = Command::new(env!("CARGO_BIN_EXE_meshseal"))
        .args(args)
        .output()
        .expect("the binary runs");
    let run = Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    };
    assert_ne!(
        run.code, 101,
        "the tool panicked on {args:?}: {}",
        run.stderr
    );
    run
}

/// A run that must fail with status 2 and one line on stderr containing `want`.
pub fn fails(args: &[&str], want: &str) -> String {
    let r = run(args);
    assert_eq!(
        r.code, 2,
        "{args:?} should fail with 2; stdout {} stderr {}",
        r.stdout, r.stderr
    );
    assert_eq!(
        r.stderr.trim_end().lines().count(),
        1,
        "one line on stderr, got {:?}",
        r.stderr
    );
    assert!(
        r.stderr.contains(want),
        "stderr {:?} should contain {want:?}",
        r.stderr
    );
    r.stderr
}

/// A fresh, empty scratch folder for one test.
pub fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir()
        .join(format!("meshseal-cli-tests-{}", std::process::id()))
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

pub fn key_file(dir: &Path) -> PathBuf {
    let p = dir.join("test.key");
    std::fs::write(&p, format!("{KEY_HEX}\n")).unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o600)).unwrap();
    }
    p
}

/// A mesh from /work/shared/meshes, or None (with the reason printed).
pub fn shared_mesh(name: &str) -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/meshes")
        .join(name);
    if p.exists() {
        Some(p)
    } else {
        eprintln!(
            "skipped: {} not found (the shared test meshes are absent)",
            p.display()
        );
        None
    }
}

pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Write a generated mesh as OFF with f64 shortest text.
pub fn write_off(path: &Path, mesh: &meshseal::Mesh) {
    let mut t = format!("OFF\n{} {} 0\n", mesh.vertex_count(), mesh.face_count());
    for p in mesh.positions() {
        t.push_str(&format!("{} {} {}\n", p[0], p[1], p[2]));
    }
    for f in mesh.triangles() {
        t.push_str(&format!("3 {} {} {}\n", f[0], f[1], f[2]));
    }
    std::fs::write(path, t).unwrap();
}

// ---- a minimal JSON reader -------------------------------------------------

#[derive(Debug, Clone, PartialEq)]
pub enum J {
    Null,
    Bool(bool),
    Num(f64),
    Str(String),
    Arr(Vec<J>),
    Obj(Vec<(String, J)>),
}

impl J {
    pub fn get(&self, k: &str) -> &J {
        match self {
            J::Obj(f) => f
                .iter()
                .find(|(n, _)| n == k)
                .map(|(_, v)| v)
                .unwrap_or_else(|| panic!("no field {k}")),
            _ => panic!("not an object"),
        }
    }
    pub fn has(&self, k: &str) -> bool {
        matches!(self, J::Obj(f) if f.iter().any(|(n, _)| n == k))
    }
    pub fn num(&self) -> f64 {
        match self {
            J::Num(x) => *x,
            other => panic!("{other:?} is not a number"),
        }
    }
    pub fn bool(&self) -> bool {
        match self {
            J::Bool(b) => *b,
            other => panic!("{other:?} is not a bool"),
        }
    }
    pub fn str(&self) -> &str {
        match self {
            J::Str(s) => s,
            other => panic!("{other:?} is not a string"),
        }
    }
    pub fn arr(&self) -> &[J] {
        match self {
            J::Arr(a) => a,
            other => panic!("{other:?} is not an array"),
        }
    }
}

pub fn json(text: &str) -> J {
    let b = text.as_bytes();
    let mut i = 0;
    let v = value(b, &mut i);
    ws(b, &mut i);
    assert_eq!(i, b.len(), "trailing text after JSON");
    v
}

fn ws(b: &[u8], i: &mut usize) {
    while *i < b.len() && b[*i].is_ascii_whitespace() {
        *i += 1;
    }
}

fn value(b: &[u8], i: &mut usize) -> J {
    ws(b, i);
    match b[*i] {
        b'{' => {
            *i += 1;
            let mut f = Vec::new();
            loop {
                ws(b, i);
                if b[*i] == b'}' {
                    *i += 1;
                    return J::Obj(f);
                }
                let J::Str(k) = value(b, i) else {
                    panic!("object key must be a string")
                };
                ws(b, i);
                assert_eq!(b[*i], b':');
                *i += 1;
                f.push((k, value(b, i)));
                ws(b, i);
                if b[*i] == b',' {
                    *i += 1;
                }
            }
        }
        b'[' => {
            *i += 1;
            let mut a = Vec::new();
            loop {
                ws(b, i);
                if b[*i] == b']' {
                    *i += 1;
                    return J::Arr(a);
                }
                a.push(value(b, i));
                ws(b, i);
                if b[*i] == b',' {
                    *i += 1;
                }
            }
        }
        b'"' => {
            *i += 1;
            let mut s = String::new();
            while b[*i] != b'"' {
                if b[*i] == b'\\' {
                    *i += 1;
                    match b[*i] {
                        b'n' => s.push('\n'),
                        b't' => s.push('\t'),
                        b'r' => s.push('\r'),
                        b'u' => {
                            let h = std::str::from_utf8(&b[*i + 1..*i + 5]).unwrap();
                            s.push(char::from_u32(u32::from_str_radix(h, 16).unwrap()).unwrap());
                            *i += 4;
                        }
                        c => s.push(c as char),
                    }
                    *i += 1;
                } else {
                    let start = *i;
                    while b[*i] != b'"' && b[*i] != b'\\' {
                        *i += 1;
                    }
                    s.push_str(std::str::from_utf8(&b[start..*i]).unwrap());
                }
            }
            *i += 1;
            J::Str(s)
        }
        b't' => {
            *i += 4;
            J::Bool(true)
        }
        b'f' => {
            *i += 5;
            J::Bool(false)
        }
        b'n' => {
            *i += 4;
            J::Null
        }
        _ => {
            let start = *i;
            while *i < b.len() && matches!(b[*i], b'0'..=b'9' | b'-' | b'+' | b'.' | b'e' | b'E') {
                *i += 1;
            }
            J::Num(
                std::str::from_utf8(&b[start..*i])
                    .unwrap()
                    .parse()
                    .expect("a JSON number"),
            )
        }
    }
}

// ---- the map PLY (as the tool writes it: binary LE or ascii) ---------------

pub struct Map {
    pub positions: Vec<[f64; 3]>,
    pub colors: Vec<[u8; 3]>,
    pub faces: usize,
    pub float_positions: bool,
}

/// Read a PLY written by the tool: header, x y z (float or double), red
/// green blue (uchar), faces as `list uchar int`.
pub fn read_map(path: &Path) -> Map {
    let data = std::fs::read(path).unwrap();
    let end = data
        .windows(11)
        .position(|w| w == b"end_header\n")
        .expect("a PLY header")
        + 11;
    let header = std::str::from_utf8(&data[..end]).unwrap();
    let lines: Vec<&str> = header.lines().collect();
    assert_eq!(lines[0], "ply");
    let ascii = header.contains("format ascii 1.0");
    assert!(ascii || header.contains("format binary_little_endian 1.0"));
    let count = |el: &str| -> usize {
        lines
            .iter()
            .find_map(|l| l.strip_prefix(&format!("element {el} ")))
            .unwrap()
            .parse()
            .unwrap()
    };
    let (nv, nf) = (count("vertex"), count("face"));
    let float_positions = header.contains("property float x");
    assert!(
        header.contains("property uchar red\nproperty uchar green\nproperty uchar blue\n"),
        "{header}"
    );
    let mut positions = Vec::with_capacity(nv);
    let mut colors = Vec::with_capacity(nv);
    if ascii {
        let body = std::str::from_utf8(&data[end..]).unwrap();
        for line in body.lines().take(nv) {
            let t: Vec<&str> = line.split_whitespace().collect();
            positions.push([0, 1, 2].map(|k| t[k].parse::<f64>().unwrap()));
            colors.push([3, 4, 5].map(|k| t[k].parse::<u8>().unwrap()));
        }
    } else {
        let mut at = end;
        for _ in 0..nv {
            let mut p = [0.0; 3];
            for c in &mut p {
                if float_positions {
                    *c = f32::from_le_bytes(data[at..at + 4].try_into().unwrap()) as f64;
                    at += 4;
                } else {
                    *c = f64::from_le_bytes(data[at..at + 8].try_into().unwrap());
                    at += 8;
                }
            }
            positions.push(p);
            colors.push([data[at], data[at + 1], data[at + 2]]);
            at += 3;
        }
        assert_eq!(data.len() - at, nf * 13, "faces are 1 + 3 * 4 bytes each");
    }
    Map {
        positions,
        colors,
        faces: nf,
        float_positions,
    }
}

/// Decode a PNG: (width, height, RGB bytes).
pub fn read_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut reader = png::Decoder::new(file).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}
