//! Wavefront OBJ: only `v` and `f` lines are read. `f` entries may be `i`,
//! `i/t`, `i//n` or `i/t/n` (only `i` is used) and negative (relative)
//! indices count back from the last vertex read so far. Every other line
//! (`vt`, `vn`, `o`, `g`, `s`, `usemtl`, `mtllib`, `l`, comments) is ignored;
//! `\` line continuations are not supported. Colours written after `v x y z`
//! are ignored on read.

use super::{
    first_three, lossy, parse_count, push_coord, text_lines, tokens, CoordReader, MeshOut, RawMesh,
    MAX_RESERVE,
};

pub fn parse(data: &[u8], name: &str) -> Result<RawMesh, String> {
    let at = |line: u32, msg: String| format!("{name}:{line}: {msg}");
    let mut coords = CoordReader::new(MAX_RESERVE);
    let mut triangles = Vec::new();
    let mut face_lines = Vec::new();
    for (l, line) in text_lines(data, true) {
        let mut t = tokens(line);
        match t.next() {
            Some(b"v") => {
                let (c, found) = first_three(t);
                if found < 3 {
                    return Err(at(
                        l,
                        format!(
                            "vertex {} has {found} coordinates, expected 3",
                            coords.len(),
                        ),
                    ));
                }
                coords
                    .push(c)
                    .map_err(|m| at(l, format!("vertex {}: {m}", coords.len())))?;
            }
            Some(b"f") => {
                let f = triangles.len();
                let (entries, found) = first_three(&mut t);
                let found = found + t.count();
                if found != 3 {
                    return Err(at(
                        l,
                        format!(
                            "face {f} has {found} vertices: only triangles are supported (triangulate first)"
                        ),
                    ));
                }
                let mut tri = [0u32; 3];
                for (slot, e) in tri.iter_mut().zip(&entries) {
                    *slot =
                        resolve(e, coords.len()).map_err(|m| at(l, format!("face {f}: {m}")))?;
                }
                triangles.push(tri);
                face_lines.push(l);
            }
            _ => {}
        }
    }
    let (positions, stored) = coords.finish();
    Ok(RawMesh {
        positions,
        triangles,
        stored: Some(stored),
        colors: None,
        face_lines: Some(face_lines),
    })
}

/// 1-based or negative OBJ index -> 0-based.
fn resolve(entry: &[u8], vertices_so_far: usize) -> Result<u32, String> {
    let idx = entry.split(|&b| b == b'/').next().unwrap_or_default();
    let v: i64 = match parse_count(idx) {
        Some(v) if v <= i64::MAX as u64 => v as i64,
        _ => std::str::from_utf8(idx)
            .ok()
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| format!("'{}' is not a vertex index", lossy(entry)))?,
    };
    let zero_based = if v > 0 {
        v - 1
    } else if v < 0 {
        vertices_so_far as i64 + v
    } else {
        return Err("vertex index 0 (OBJ indices start at 1)".into());
    };
    if zero_based < 0 {
        return Err(format!("relative index {v} points before the first vertex"));
    }
    u32::try_from(zero_based)
        .ok()
        .filter(|&i| i < u32::MAX)
        .ok_or_else(|| format!("vertex index {v} is too large"))
}

pub fn encode(m: &MeshOut) -> Vec<u8> {
    let mut s = String::with_capacity(m.positions.len() * 40 + m.triangles.len() * 24);
    s.push_str("# written by meshseal\n");
    for (i, p) in m.positions.iter().enumerate() {
        s.push('v');
        for &c in p {
            s.push(' ');
            push_coord(&mut s, c, m.stored);
        }
        // The common "v x y z r g b" extension (MeshLab), colours in [0, 1].
        if let Some(c) = m.colors {
            for k in c[i] {
                s.push_str(&format!(" {}", k as f32 / 255.0));
            }
        }
        s.push('\n');
    }
    for t in m.triangles {
        s.push_str(&format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1));
    }
    s.into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slashes_negative_indices_and_ignored_lines() {
        let src = b"mtllib a.mtl\nv 0 0 0\nv 1 0 0\nvt 0 0\nvn 0 0 1\nv 0 1 0 1 0 0\ng x\nf 1/1/1 2//1 -1\nl 1 2\n";
        let m = parse(src, "t.obj").unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2]]);
        assert_eq!(m.positions.len(), 3);
    }

    #[test]
    fn errors_name_the_line() {
        let e = parse(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3 4\n", "t.obj").unwrap_err();
        assert!(e.starts_with("t.obj:5: face 0 has 4 vertices"), "{e}");
        let e = parse(b"v 0 0 0\nf -2 1 1\n", "t.obj").unwrap_err();
        assert!(e.starts_with("t.obj:2: face 0: relative index -2"), "{e}");
        let e = parse(b"v 0 0\n", "t.obj").unwrap_err();
        assert!(e.starts_with("t.obj:1: vertex 0 has 2 coordinates"), "{e}");
        let e = parse(b"v 0 0 0\nf 0 1 1\n", "t.obj").unwrap_err();
        assert!(e.contains("index 0"), "{e}");
    }
}
