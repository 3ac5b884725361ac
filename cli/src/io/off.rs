//! OFF and COFF. One element per line, `#` starts a comment; columns after the
//! coordinates (COFF colours, NOFF normals) and after a face's indices (face
//! colours) are ignored. Faces must be triangles.

use super::{
    first_three, lossy, parse_count, push_coord, text_lines, tokens, CoordReader, MeshOut, RawMesh,
    MAX_RESERVE,
};

pub fn parse(data: &[u8], name: &str) -> Result<RawMesh, String> {
    let mut lines = text_lines(data, true).filter(|(_, l)| !l.is_empty());
    let at = |line: u32, msg: String| format!("{name}:{line}: {msg}");

    let (hline, header) = lines
        .next()
        .ok_or_else(|| format!("{name}: empty file, expected an OFF header"))?;
    let mut toks = tokens(header);
    let keyword = toks.next().unwrap_or_default();
    match keyword {
        b"OFF" | b"COFF" | b"NOFF" | b"CNOFF" | b"NCOFF" => {}
        b"STOFF" | b"4OFF" | b"nOFF" | b"STCOFF" => {
            return Err(at(
                hline,
                format!(
                    "'{}' files are not supported (only OFF and COFF)",
                    lossy(keyword)
                ),
            ))
        }
        _ => {
            return Err(at(
                hline,
                format!("expected 'OFF' or 'COFF', found '{}'", lossy(keyword)),
            ))
        }
    }
    // The counts may follow the keyword on the same line.
    let mut counts: Vec<&[u8]> = toks.collect();
    let mut cline = hline;
    if counts.first() == Some(&&b"BINARY"[..]) {
        return Err(at(hline, "binary OFF is not supported".into()));
    }
    if counts.is_empty() {
        let (l, c) = lines.next().ok_or_else(|| {
            at(
                hline,
                "unexpected end of file: expected the vertex and face counts".into(),
            )
        })?;
        cline = l;
        counts = tokens(c).collect();
    }
    if counts.len() < 2 {
        return Err(at(cline, "expected 'vertices faces edges' counts".into()));
    }
    let count = |i: usize, what: &str| {
        parse_count(counts[i]).ok_or_else(|| {
            at(
                cline,
                format!(
                    "the {what} count '{}' is not a non-negative integer",
                    lossy(counts[i])
                ),
            )
        })
    };
    let nv = count(0, "vertex")?;
    let nf = count(1, "face")?;
    if nv >= u32::MAX as u64 {
        return Err(at(
            cline,
            format!("{nv} vertices: more than this tool can index"),
        ));
    }

    let mut coords = CoordReader::new(nv as usize);
    let mut last = cline;
    while (coords.len() as u64) < nv {
        let (l, line) = lines.next().ok_or_else(|| {
            at(
                last,
                format!(
                    "unexpected end of file: expected {nv} vertices, read {}",
                    coords.len()
                ),
            )
        })?;
        last = l;
        let (t, found) = first_three(tokens(line));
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
            .push(t)
            .map_err(|m| at(l, format!("vertex {}: {m}", coords.len())))?;
    }

    let reserve = (nf as usize).min(MAX_RESERVE);
    let mut triangles = Vec::with_capacity(reserve);
    let mut face_lines = Vec::with_capacity(reserve);
    while (triangles.len() as u64) < nf {
        let f = triangles.len();
        let (l, line) = lines.next().ok_or_else(|| {
            at(
                last,
                format!("unexpected end of file: expected {nf} faces, read {f}"),
            )
        })?;
        last = l;
        let mut t = tokens(line);
        let n = t
            .next()
            .and_then(parse_count)
            .ok_or_else(|| at(l, format!("face {f}: expected a vertex count")))?;
        if n != 3 {
            return Err(at(
                l,
                format!(
                    "face {f} has {n} vertices: only triangles are supported (triangulate first)"
                ),
            ));
        }
        let mut tri = [0u32; 3];
        for (k, slot) in tri.iter_mut().enumerate() {
            let tok = t
                .next()
                .ok_or_else(|| at(l, format!("face {f}: expected 3 vertex indices, found {k}")))?;
            *slot = parse_count(tok)
                .filter(|&i| i < u32::MAX as u64)
                .ok_or_else(|| {
                    at(
                        l,
                        format!("face {f}: '{}' is not a vertex index", lossy(tok)),
                    )
                })? as u32;
        }
        triangles.push(tri);
        face_lines.push(l);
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

pub fn encode(m: &MeshOut) -> Vec<u8> {
    let mut s = String::with_capacity(m.positions.len() * 40 + m.triangles.len() * 24);
    s.push_str(if m.colors.is_some() {
        "COFF\n"
    } else {
        "OFF\n"
    });
    s.push_str(&format!("{} {} 0\n", m.positions.len(), m.triangles.len()));
    for (i, p) in m.positions.iter().enumerate() {
        for (k, &c) in p.iter().enumerate() {
            if k > 0 {
                s.push(' ');
            }
            push_coord(&mut s, c, m.stored);
        }
        if let Some(c) = m.colors {
            let c = c[i];
            s.push_str(&format!(" {} {} {} 255", c[0], c[1], c[2]));
        }
        s.push('\n');
    }
    for t in m.triangles {
        s.push_str(&format!("3 {} {} {}\n", t[0], t[1], t[2]));
    }
    s.into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_on_header_line_comments_and_coff() {
        let m = parse(
            b"OFF 3 1 0\n# c\n0 0 0 255 0 0 255\n1 0 0\n0 1 0 # x\n\n3 0 1 2 1 1 1\n",
            "t.off",
        )
        .unwrap();
        assert_eq!(m.positions.len(), 3);
        assert_eq!(m.triangles, vec![[0, 1, 2]]);
        assert_eq!(m.face_lines, Some(vec![7]));
    }

    #[test]
    fn errors_name_the_line() {
        let e = parse(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2 3\n", "t.off").unwrap_err();
        assert!(e.starts_with("t.off:6: face 0 has 4 vertices"), "{e}");
        let e = parse(b"OFF\n3 1 0\n0 0 0\n1 0 x\n", "t.off").unwrap_err();
        assert!(
            e.starts_with("t.off:4: vertex 1: 'x' is not a number"),
            "{e}"
        );
        let e = parse(b"OFF\n4000000000 1 0\n0 0 0\n", "t.off").unwrap_err();
        assert!(e.contains("unexpected end of file"), "{e}");
        let e = parse(b"PLY\n", "t.off").unwrap_err();
        assert!(e.starts_with("t.off:1:"), "{e}");
    }
}
