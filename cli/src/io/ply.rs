//! PLY: ascii, binary_little_endian and binary_big_endian. The vertex element
//! must have x, y, z (float or double); uchar red, green, blue are read when
//! present; the face element needs a list `vertex_indices` (or `vertex_index`)
//! of 3 entries with any integer count and index types. Every other property
//! and element is skipped by its declared type.

use super::{lossy, push_coord, MeshOut, RawMesh, Stored, MAX_RESERVE};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ty {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Ty {
    fn parse(s: &[u8]) -> Option<Ty> {
        Some(match s {
            b"char" | b"int8" => Ty::I8,
            b"uchar" | b"uint8" => Ty::U8,
            b"short" | b"int16" => Ty::I16,
            b"ushort" | b"uint16" => Ty::U16,
            b"int" | b"int32" => Ty::I32,
            b"uint" | b"uint32" => Ty::U32,
            b"float" | b"float32" => Ty::F32,
            b"double" | b"float64" => Ty::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Ty::I8 | Ty::U8 => 1,
            Ty::I16 | Ty::U16 => 2,
            Ty::I32 | Ty::U32 | Ty::F32 => 4,
            Ty::F64 => 8,
        }
    }

    fn is_float(self) -> bool {
        matches!(self, Ty::F32 | Ty::F64)
    }
}

#[derive(Debug)]
enum Prop {
    Scalar { name: Vec<u8>, ty: Ty },
    List { name: Vec<u8>, count: Ty, item: Ty },
}

#[derive(Debug)]
struct Element {
    name: Vec<u8>,
    count: u64,
    props: Vec<Prop>,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Encoding {
    Ascii,
    Le,
    Be,
}

struct Header {
    encoding: Encoding,
    elements: Vec<Element>,
    /// Offset of the first body byte.
    body: usize,
    /// Line number of the first body line (for ascii messages).
    body_line: u32,
}

fn parse_header(data: &[u8], name: &str) -> Result<Header, String> {
    let at = |line: u32, msg: String| format!("{name}:{line}: {msg}");
    let mut pos = 0;
    let mut line_no = 0u32;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        if pos >= data.len() {
            return Err(at(
                line_no.max(1),
                "unexpected end of file in the header (no 'end_header')".into(),
            ));
        }
        let end = data[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(data.len(), |e| pos + e);
        let line = super::trim(&data[pos..end]);
        pos = (end + 1).min(data.len());
        line_no += 1;
        let toks: Vec<&[u8]> = super::tokens(line).collect();
        if line_no == 1 {
            if line != b"ply" {
                return Err(at(1, format!("expected 'ply', found '{}'", lossy(line))));
            }
            continue;
        }
        match toks.first().copied() {
            None | Some(b"comment") | Some(b"obj_info") => {}
            Some(b"format") => {
                encoding = Some(match toks.get(1).copied() {
                    Some(b"ascii") => Encoding::Ascii,
                    Some(b"binary_little_endian") => Encoding::Le,
                    Some(b"binary_big_endian") => Encoding::Be,
                    other => {
                        return Err(at(
                            line_no,
                            format!("unknown format '{}'", lossy(other.unwrap_or_default())),
                        ))
                    }
                });
            }
            Some(b"element") => {
                let (Some(n), Some(c)) = (toks.get(1), toks.get(2)) else {
                    return Err(at(line_no, "expected 'element NAME COUNT'".into()));
                };
                let count = super::parse_count(c).ok_or_else(|| {
                    at(
                        line_no,
                        format!("element count '{}' is not a non-negative integer", lossy(c)),
                    )
                })?;
                elements.push(Element {
                    name: n.to_vec(),
                    count,
                    props: Vec::new(),
                });
            }
            Some(b"property") => {
                let el = elements
                    .last_mut()
                    .ok_or_else(|| at(line_no, "'property' before any 'element'".into()))?;
                let ty = |t: Option<&&[u8]>| {
                    let t = t.copied().unwrap_or_default();
                    Ty::parse(t)
                        .ok_or_else(|| at(line_no, format!("unknown property type '{}'", lossy(t))))
                };
                if toks.get(1).copied() == Some(b"list") {
                    let count = ty(toks.get(2))?;
                    let item = ty(toks.get(3))?;
                    let n = toks
                        .get(4)
                        .ok_or_else(|| at(line_no, "list property without a name".into()))?;
                    if count.is_float() {
                        return Err(at(line_no, "a list count must have an integer type".into()));
                    }
                    el.props.push(Prop::List {
                        name: n.to_vec(),
                        count,
                        item,
                    });
                } else {
                    let t = ty(toks.get(1))?;
                    let n = toks
                        .get(2)
                        .ok_or_else(|| at(line_no, "property without a name".into()))?;
                    el.props.push(Prop::Scalar {
                        name: n.to_vec(),
                        ty: t,
                    });
                }
            }
            Some(b"end_header") => break,
            Some(other) => {
                return Err(at(
                    line_no,
                    format!("unknown header keyword '{}'", lossy(other)),
                ))
            }
        }
    }
    let encoding = encoding.ok_or_else(|| format!("{name}: the header has no 'format' line"))?;
    Ok(Header {
        encoding,
        elements,
        body: pos,
        body_line: line_no + 1,
    })
}

/// Why a value could not be read (the caller adds the element position).
enum Bad {
    Eof,
    Token(String),
}

/// The body, read value by value.
struct Body<'a> {
    data: &'a [u8],
    pos: usize,
    line: u32,
    encoding: Encoding,
}

impl Body<'_> {
    fn token(&mut self) -> Option<&[u8]> {
        while self.pos < self.data.len() && self.data[self.pos].is_ascii_whitespace() {
            if self.data[self.pos] == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
        let start = self.pos;
        while self.pos < self.data.len() && !self.data[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        (self.pos > start).then(|| &self.data[start..self.pos])
    }

    /// One value as f64 (exact for every PLY type; float32 values stay float32).
    fn value(&mut self, ty: Ty) -> Result<f64, Bad> {
        if self.encoding == Encoding::Ascii {
            let tok = self.token().ok_or(Bad::Eof)?;
            let s = std::str::from_utf8(tok).unwrap_or("");
            let bad = || Bad::Token(format!("'{}' is not a valid {ty:?} value", lossy(tok)));
            return match ty {
                Ty::F32 => s.parse::<f32>().map(|v| v as f64).map_err(|_| bad()),
                Ty::F64 => s.parse::<f64>().map_err(|_| bad()),
                _ => {
                    let v: i64 = s.parse().map_err(|_| bad())?;
                    let (lo, hi) = match ty {
                        Ty::I8 => (i8::MIN as i64, i8::MAX as i64),
                        Ty::U8 => (0, u8::MAX as i64),
                        Ty::I16 => (i16::MIN as i64, i16::MAX as i64),
                        Ty::U16 => (0, u16::MAX as i64),
                        Ty::I32 => (i32::MIN as i64, i32::MAX as i64),
                        _ => (0, u32::MAX as i64),
                    };
                    if (lo..=hi).contains(&v) {
                        Ok(v as f64)
                    } else {
                        Err(bad())
                    }
                }
            };
        }
        let n = ty.size();
        let bytes = self.data.get(self.pos..self.pos + n).ok_or(Bad::Eof)?;
        self.pos += n;
        let mut b = [0u8; 8];
        b[..n].copy_from_slice(bytes);
        if self.encoding == Encoding::Be {
            b[..n].reverse();
        }
        Ok(match ty {
            Ty::I8 => b[0] as i8 as f64,
            Ty::U8 => b[0] as f64,
            Ty::I16 => i16::from_le_bytes([b[0], b[1]]) as f64,
            Ty::U16 => u16::from_le_bytes([b[0], b[1]]) as f64,
            Ty::I32 => i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Ty::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Ty::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Ty::F64 => f64::from_le_bytes(b),
        })
    }

    /// Skip a list's items without looking at them (binary: one jump).
    fn skip(&mut self, ty: Ty, n: usize) -> Result<(), Bad> {
        if self.encoding == Encoding::Ascii {
            for _ in 0..n {
                self.value(ty)?;
            }
            return Ok(());
        }
        let bytes = n.checked_mul(ty.size()).ok_or(Bad::Eof)?;
        if self.data.len() - self.pos < bytes {
            return Err(Bad::Eof);
        }
        self.pos += bytes;
        Ok(())
    }
}

/// float32 when every x, y and z property is a `float`.
fn stored_of(vertex: &Element) -> Stored {
    let f32 = vertex.props.iter().all(|p| match p {
        Prop::Scalar { name, ty } if [&b"x"[..], b"y", b"z"].contains(&name.as_slice()) => {
            *ty == Ty::F32
        }
        _ => true,
    });
    if f32 {
        Stored::F32
    } else {
        Stored::F64
    }
}

pub fn parse(data: &[u8], name: &str) -> Result<RawMesh, String> {
    let header = parse_header(data, name)?;
    if header.encoding == Encoding::Le {
        if let Some(mesh) = fast::parse_le(data, &header) {
            return Ok(mesh);
        }
    }
    parse_general(data, name, &header)
}

/// The value-by-value reader: every encoding and layout, and every error
/// message (the fast path hands anything unusual or wrong to it).
fn parse_general(data: &[u8], name: &str, header: &Header) -> Result<RawMesh, String> {
    let mut body = Body {
        data,
        pos: header.body,
        line: header.body_line,
        encoding: header.encoding,
    };
    let mut positions = None;
    let mut colors = None;
    let mut triangles = None;
    let mut stored = Stored::F64;

    for el in &header.elements {
        let is_vertex = el.name == b"vertex";
        let is_face = el.name == b"face";
        // Where each wanted property sits in the element.
        let find = |n: &[u8]| {
            el.props
                .iter()
                .position(|p| matches!(p, Prop::Scalar { name, .. } if name == n))
        };
        let xyz = [find(b"x"), find(b"y"), find(b"z")];
        let find_u8 = |n: &[u8]| {
            el.props
                .iter()
                .position(|p| matches!(p, Prop::Scalar { name, ty: Ty::U8 } if name == n))
        };
        let rgb = [find_u8(b"red"), find_u8(b"green"), find_u8(b"blue")];
        let indices = el.props.iter().position(
            |p| matches!(p, Prop::List { name, .. } if name == b"vertex_indices" || name == b"vertex_index"),
        );
        if is_vertex {
            if xyz.iter().any(|i| i.is_none()) {
                return Err(format!(
                    "{name}: the vertex element has no x, y and z properties"
                ));
            }
            stored = stored_of(el);
        }
        if is_face && indices.is_none() {
            return Err(format!(
                "{name}: the face element has no vertex_indices list property"
            ));
        }
        if el.props.is_empty() {
            continue; // consumes no bytes, however large the count
        }
        let reserve = (el.count as usize).min(MAX_RESERVE);
        let mut pos_out: Vec<[f64; 3]> = Vec::with_capacity(if is_vertex { reserve } else { 0 });
        let want_rgb = is_vertex && rgb.iter().all(|i| i.is_some());
        let mut rgb_out: Vec<[u8; 3]> = Vec::with_capacity(if want_rgb { reserve } else { 0 });
        let mut tri_out: Vec<[u32; 3]> = Vec::with_capacity(if is_face { reserve } else { 0 });

        for i in 0..el.count {
            let elname = String::from_utf8_lossy(&el.name);
            let where_ = |body: &Body| match header.encoding {
                Encoding::Ascii => format!("{name}:{}: {elname} {i}", body.line),
                _ => format!("{name}: {elname} {i} (byte {})", body.pos),
            };
            let fail = |body: &Body, b: Bad| match b {
                Bad::Eof => format!(
                    "{}: unexpected end of file: the header declares {} {elname} elements",
                    where_(body),
                    el.count
                ),
                Bad::Token(m) => format!("{}: {m}", where_(body)),
            };
            let mut p = [0.0f64; 3];
            let mut c = [0u8; 3];
            for (k, prop) in el.props.iter().enumerate() {
                match prop {
                    Prop::Scalar { ty, .. } => {
                        let v = body.value(*ty).map_err(|b| fail(&body, b))?;
                        if is_vertex {
                            if let Some(axis) = xyz.iter().position(|&j| j == Some(k)) {
                                if !v.is_finite() {
                                    return Err(format!(
                                        "{}: coordinate {v} is not a finite number",
                                        where_(&body)
                                    ));
                                }
                                p[axis] = v;
                            }
                            if let Some(ch) = rgb.iter().position(|&j| j == Some(k)) {
                                c[ch] = v as u8;
                            }
                        }
                    }
                    Prop::List { count, item, .. } => {
                        let n = body.value(*count).map_err(|b| fail(&body, b))?;
                        if n < 0.0 {
                            return Err(format!("{}: negative list length {n}", where_(&body)));
                        }
                        let n = n as usize;
                        if is_face && indices == Some(k) {
                            if n != 3 {
                                return Err(format!(
                                    "{}: has {n} vertices: only triangles are supported (triangulate first)",
                                    where_(&body)
                                ));
                            }
                            let mut t = [0u32; 3];
                            for slot in &mut t {
                                let v = body.value(*item).map_err(|b| fail(&body, b))?;
                                if !(v >= 0.0 && v < u32::MAX as f64 && v.fract() == 0.0) {
                                    return Err(format!(
                                        "{}: {v} is not a vertex index",
                                        where_(&body)
                                    ));
                                }
                                *slot = v as u32;
                            }
                            tri_out.push(t);
                        } else {
                            body.skip(*item, n).map_err(|b| fail(&body, b))?;
                        }
                    }
                }
            }
            if is_vertex {
                pos_out.push(p);
                if want_rgb {
                    rgb_out.push(c);
                }
            }
        }
        if is_vertex {
            positions = Some(pos_out);
            colors = want_rgb.then_some(rgb_out);
        } else if is_face {
            triangles = Some(tri_out);
        }
    }
    let positions = positions.ok_or_else(|| format!("{name}: no vertex element"))?;
    let triangles = triangles.ok_or_else(|| format!("{name}: no face element"))?;
    Ok(RawMesh {
        positions,
        triangles,
        stored: Some(stored),
        colors,
        face_lines: None,
    })
}

/// Binary little-endian files of the usual layout, straight into the output
/// buffers: the vertex element of fixed-size scalars (x, y, z float or
/// double, optional uchar red, green, blue, anything else skipped), the face
/// element with one list of 3 int or uint indices (any integer count type),
/// other elements of fixed-size scalars. Sizes are checked against the file
/// before anything is reserved, so the declared counts are trusted only up to
/// what the file holds. `None` for any other layout and for any error (a
/// non-finite coordinate, a face that is not a triangle, a negative index, a
/// short file): the general reader then reads the file again and names the
/// problem exactly as before.
mod fast {
    use super::{stored_of, Header, Prop, RawMesh, Ty};

    #[inline(always)]
    fn u32_at(b: &[u8], at: usize) -> u32 {
        u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
    }

    #[inline(always)]
    fn coord(b: &[u8], at: usize, ty: Ty) -> f64 {
        match ty {
            Ty::F32 => f32::from_bits(u32_at(b, at)) as f64,
            _ => f64::from_bits(u64::from_le_bytes(b[at..at + 8].try_into().unwrap())),
        }
    }

    /// The byte offset of each scalar property and the record size, or None
    /// when the element has a list.
    fn layout(props: &[Prop]) -> Option<(Vec<usize>, usize)> {
        let mut offsets = Vec::with_capacity(props.len());
        let mut size = 0usize;
        for p in props {
            match p {
                Prop::Scalar { ty, .. } => {
                    offsets.push(size);
                    size += ty.size();
                }
                Prop::List { .. } => return None,
            }
        }
        Some((offsets, size))
    }

    /// `count` records of `size` bytes from `pos`, if the file holds them.
    fn records(data: &[u8], pos: usize, count: u64, size: usize) -> Option<&[u8]> {
        let bytes = usize::try_from(count).ok()?.checked_mul(size)?;
        data.get(pos..pos.checked_add(bytes)?)
    }

    pub(super) fn parse_le(data: &[u8], header: &Header) -> Option<RawMesh> {
        let mut pos = header.body;
        let mut positions = None;
        let mut colors = None;
        let mut triangles = None;
        let mut stored = None;
        for el in &header.elements {
            if el.props.is_empty() {
                continue;
            }
            if el.name == b"face" {
                if triangles.is_some() {
                    return None;
                }
                let [Prop::List { name, count, item }] = &el.props[..] else {
                    return None;
                };
                if !(name == b"vertex_indices" || name == b"vertex_index")
                    || !matches!(item, Ty::I32 | Ty::U32)
                    || count.is_float()
                {
                    return None;
                }
                let c = count.size();
                let size = c + 12;
                let body = records(data, pos, el.count, size)?;
                pos += body.len();
                // Every count must be 3 and every index a u32 below u32::MAX
                // (for int: non-negative).
                let limit = if *item == Ty::I32 {
                    i32::MAX as u32
                } else {
                    u32::MAX - 1
                };
                let mut bad = false;
                let mut tris: Vec<[u32; 3]> = super::super::big_vec(body.len() / size);
                tris.extend(body.chunks_exact(size).map(|r| {
                    let n = match c {
                        1 => r[0] as u32,
                        2 => u16::from_le_bytes([r[0], r[1]]) as u32,
                        _ => u32_at(r, 0),
                    };
                    let t = [u32_at(r, c), u32_at(r, c + 4), u32_at(r, c + 8)];
                    bad |= (n != 3) | (t[0] > limit) | (t[1] > limit) | (t[2] > limit);
                    t
                }));
                if bad {
                    return None;
                }
                triangles = Some(tris);
                continue;
            }
            let (offsets, size) = layout(&el.props)?;
            let body = records(data, pos, el.count, size)?;
            pos += body.len();
            if el.name != b"vertex" {
                continue;
            }
            if positions.is_some() {
                return None;
            }
            let scalar = |want: &[u8], u8_only: bool| {
                el.props.iter().position(|p| {
                    matches!(p, Prop::Scalar { name, ty } if name == want && (!u8_only || *ty == Ty::U8))
                })
            };
            let ty_of = |i: usize| match &el.props[i] {
                Prop::Scalar { ty, .. } => *ty,
                Prop::List { .. } => unreachable!(),
            };
            let mut xyz = [(0usize, Ty::F32); 3];
            for (slot, axis) in xyz.iter_mut().zip([&b"x"[..], b"y", b"z"]) {
                let i = scalar(axis, false)?;
                let ty = ty_of(i);
                if !ty.is_float() {
                    return None;
                }
                *slot = (offsets[i], ty);
            }
            let mut finite = true;
            let mut p: Vec<[f64; 3]> = super::super::big_vec(body.len() / size);
            if xyz.iter().all(|&(_, ty)| ty == Ty::F32) {
                let [(ox, _), (oy, _), (oz, _)] = xyz;
                p.extend(body.chunks_exact(size).map(|r| {
                    let q = [
                        f32::from_bits(u32_at(r, ox)),
                        f32::from_bits(u32_at(r, oy)),
                        f32::from_bits(u32_at(r, oz)),
                    ];
                    finite &= q[0].is_finite() & q[1].is_finite() & q[2].is_finite();
                    [q[0] as f64, q[1] as f64, q[2] as f64]
                }));
            } else {
                p.extend(body.chunks_exact(size).map(|r| {
                    let q = xyz.map(|(o, ty)| coord(r, o, ty));
                    finite &= q[0].is_finite() & q[1].is_finite() & q[2].is_finite();
                    q
                }));
            }
            if !finite {
                return None;
            }
            let rgb = [
                scalar(b"red", true),
                scalar(b"green", true),
                scalar(b"blue", true),
            ];
            if let [Some(r), Some(g), Some(b)] = rgb {
                let (r, g, b) = (offsets[r], offsets[g], offsets[b]);
                colors = Some(
                    body.chunks_exact(size)
                        .map(|x| [x[r], x[g], x[b]])
                        .collect::<Vec<[u8; 3]>>(),
                );
            }
            stored = Some(stored_of(el));
            positions = Some(p);
        }
        Some(RawMesh {
            positions: positions?,
            triangles: triangles?,
            stored: Some(stored?),
            colors,
            face_lines: None,
        })
    }
}

pub fn encode(m: &MeshOut, ascii: bool) -> Vec<u8> {
    let ty = match m.stored {
        Stored::F32 => "float",
        Stored::F64 => "double",
    };
    let mut h = format!(
        "ply\nformat {} 1.0\ncomment written by meshseal\nelement vertex {}\n",
        if ascii {
            "ascii"
        } else {
            "binary_little_endian"
        },
        m.positions.len()
    );
    for axis in ["x", "y", "z"] {
        h.push_str(&format!("property {ty} {axis}\n"));
    }
    if m.colors.is_some() {
        h.push_str("property uchar red\nproperty uchar green\nproperty uchar blue\n");
    }
    h.push_str(&format!(
        "element face {}\nproperty list uchar int vertex_indices\nend_header\n",
        m.triangles.len()
    ));
    if ascii {
        let mut s = h;
        for (i, p) in m.positions.iter().enumerate() {
            for (k, &c) in p.iter().enumerate() {
                if k > 0 {
                    s.push(' ');
                }
                push_coord(&mut s, c, m.stored);
            }
            if let Some(c) = m.colors {
                s.push_str(&format!(" {} {} {}", c[i][0], c[i][1], c[i][2]));
            }
            s.push('\n');
        }
        for t in m.triangles {
            s.push_str(&format!("3 {} {} {}\n", t[0], t[1], t[2]));
        }
        return s.into_bytes();
    }
    let mut b = h.into_bytes();
    let per_vertex =
        if m.stored == Stored::F32 { 12 } else { 24 } + if m.colors.is_some() { 3 } else { 0 };
    b.reserve(m.positions.len() * per_vertex + m.triangles.len() * 13);
    for (i, p) in m.positions.iter().enumerate() {
        for &c in p {
            match m.stored {
                Stored::F32 => b.extend_from_slice(&(c as f32).to_le_bytes()),
                Stored::F64 => b.extend_from_slice(&c.to_le_bytes()),
            }
        }
        if let Some(c) = m.colors {
            b.extend_from_slice(&c[i]);
        }
    }
    for t in m.triangles {
        b.push(3);
        for &i in t {
            b.extend_from_slice(&(i as i32).to_le_bytes());
        }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str = "ply\nformat ascii 1.0\ncomment x\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty list uchar float junk\nelement face 1\nproperty uchar flags\nproperty list int uint vertex_index\nelement edge 2\nproperty int a\nend_header\n";

    #[test]
    fn skips_other_properties_and_elements() {
        let src = format!("{HEAD}0 0 0 1 2 0.5 0.5\n1 0 0 1 0\n0 1 0 1 1 9\n7 3 0 1 2\n0\n1\n");
        let m = parse(src.as_bytes(), "t.ply").unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2]]);
        assert_eq!(m.stored(), Stored::F32);
        assert_eq!(m.colors, None);
    }

    #[test]
    fn errors_name_the_element() {
        let src = format!("{HEAD}0 0 0 1 0\n1 0 0 1 0\n0 1 0 1 0\n7 4 0 1 2 3\n0\n1\n");
        let e = parse(src.as_bytes(), "t.ply").unwrap_err();
        assert!(e.starts_with("t.ply:19: face 0: has 4 vertices"), "{e}");
        let src = format!("{HEAD}0 0 0 1 0\n1 0 0 1 0\n");
        let e = parse(src.as_bytes(), "t.ply").unwrap_err();
        assert!(e.contains("vertex 2: unexpected end of file"), "{e}");
        let bin = b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n\0\0\0\0";
        let e = parse(bin, "b.ply").unwrap_err();
        assert!(e.contains("b.ply: vertex 0 (byte"), "{e}");
        let e = parse(
            b"ply\nformat ascii 1.0\nelement vertex 1\nproperty fancy x\nend_header\n",
            "t.ply",
        )
        .unwrap_err();
        assert!(
            e.starts_with("t.ply:4: unknown property type 'fancy'"),
            "{e}"
        );
    }

    /// A binary little-endian file: `vprops` per vertex (name, type), faces
    /// with `list COUNT ITEM vertex_indices`, and an extra element of scalars.
    fn binary(
        vprops: &[(&str, Ty)],
        count_ty: Ty,
        item_ty: Ty,
        verts: &[[f64; 3]],
        faces: &[[i64; 4]],
    ) -> Vec<u8> {
        let tname = |t: Ty| match t {
            Ty::I8 => "char",
            Ty::U8 => "uchar",
            Ty::I16 => "short",
            Ty::U16 => "ushort",
            Ty::I32 => "int",
            Ty::U32 => "uint",
            Ty::F32 => "float",
            Ty::F64 => "double",
        };
        let mut h = format!(
            "ply\nformat binary_little_endian 1.0\nelement vertex {}\n",
            verts.len()
        );
        for (n, t) in vprops {
            h.push_str(&format!("property {} {n}\n", tname(*t)));
        }
        h.push_str(&format!(
            "element face {}\nproperty list {} {} vertex_indices\nelement edge 2\nproperty int a\nproperty uchar b\nend_header\n",
            faces.len(),
            tname(count_ty),
            tname(item_ty)
        ));
        let mut b = h.into_bytes();
        let put = |b: &mut Vec<u8>, t: Ty, v: f64| match t {
            Ty::I8 | Ty::U8 => b.push(v as i64 as u8),
            Ty::I16 | Ty::U16 => b.extend_from_slice(&(v as i64 as u16).to_le_bytes()),
            Ty::I32 | Ty::U32 => b.extend_from_slice(&(v as i64 as u32).to_le_bytes()),
            Ty::F32 => b.extend_from_slice(&(v as f32).to_le_bytes()),
            Ty::F64 => b.extend_from_slice(&v.to_le_bytes()),
        };
        for (i, p) in verts.iter().enumerate() {
            for (n, t) in vprops {
                let v = match *n {
                    "x" => p[0],
                    "y" => p[1],
                    "z" => p[2],
                    _ => (i * 37 % 256) as f64,
                };
                put(&mut b, *t, v);
            }
        }
        for f in faces {
            put(&mut b, count_ty, f[0] as f64);
            for &i in &f[1..1 + f[0].clamp(0, 3) as usize] {
                put(&mut b, item_ty, i as f64);
            }
        }
        b.extend_from_slice(&[7, 0, 0, 0, 1, 8, 0, 0, 0, 2]);
        b
    }

    /// The fast binary reader takes the usual layouts and reads exactly what
    /// the general reader reads; anything wrong goes to the general reader,
    /// whose message is the same as before.
    #[test]
    fn fast_binary_reader_matches_general_reader() {
        let verts = [
            [0.1, -2.5, 3.0],
            [1e-7, 0.0, -0.0],
            [123456.78, 7.0, 0.5],
            [0.25, 1.0, 2.0],
        ];
        let faces = [[3, 0, 1, 2], [3, 0, 2, 3], [3, 3, 2, 1]];
        use Ty::*;
        let layouts: [&[(&str, Ty)]; 5] = [
            &[("x", F32), ("y", F32), ("z", F32)],
            &[("x", F64), ("y", F64), ("z", F64)],
            &[
                ("nx", F32),
                ("z", F32),
                ("y", F32),
                ("x", F32),
                ("flags", U8),
            ],
            &[
                ("x", F32),
                ("y", F64),
                ("z", F32),
                ("red", U8),
                ("green", U8),
                ("blue", U8),
            ],
            &[
                ("x", F32),
                ("y", F32),
                ("z", F32),
                ("red", U8),
                ("green", U8),
                ("blue", I16),
            ],
        ];
        for vprops in layouts {
            for count_ty in [U8, I8, U16, I16, U32, I32] {
                for item_ty in [I32, U32] {
                    let b = binary(vprops, count_ty, item_ty, &verts, &faces);
                    let header = parse_header(&b, "t.ply").unwrap();
                    let fast = fast::parse_le(&b, &header).expect("a usual layout");
                    let general = parse_general(&b, "t.ply", &header).unwrap();
                    assert_eq!(fast, general, "{vprops:?} {count_ty:?} {item_ty:?}");
                    assert_eq!(fast.triangles, vec![[0, 1, 2], [0, 2, 3], [3, 2, 1]]);
                    assert_eq!(
                        fast.colors.is_some(),
                        vprops.len() == 6 && vprops[5].1 == U8
                    );
                }
            }
        }
        // Other index types are left to the general reader.
        let b = binary(layouts[0], U8, U16, &verts, &faces);
        assert!(fast::parse_le(&b, &parse_header(&b, "t.ply").unwrap()).is_none());
        assert_eq!(parse(&b, "t.ply").unwrap().triangles.len(), 3);
        // Errors: the fast reader declines, the message is the general one.
        let mut nan = verts;
        nan[2][1] = f64::NAN;
        let quad = [[3, 0, 1, 2], [4, 0, 2, 3], [3, 3, 2, 1]];
        let negative = [[3, 0, 1, 2], [3, 0, -2, 3], [3, 3, 2, 1]];
        let all_ones = [[3, 0, 1, 2], [3, 0, 2, 3], [3, 3, 2, u32::MAX as i64]];
        let cases = [
            (binary(layouts[0], U8, I32, &nan, &faces), "vertex 2 (byte"),
            (binary(layouts[0], U8, I32, &verts, &quad), "face 1 (byte"),
            (
                binary(layouts[0], U8, I32, &verts, &negative),
                "is not a vertex index",
            ),
            (
                binary(layouts[0], U32, U32, &verts, &all_ones),
                "is not a vertex index",
            ),
        ];
        for (b, want) in cases {
            let header = parse_header(&b, "t.ply").unwrap();
            assert!(fast::parse_le(&b, &header).is_none(), "{want}");
            let e = parse(&b, "t.ply").unwrap_err();
            assert_eq!(Err(e.clone()), parse_general(&b, "t.ply", &header));
            assert!(e.contains(want), "{e}");
        }
        let b = binary(layouts[0], U8, I32, &verts, &faces);
        let end = b.len() - 12;
        let e = parse(&b[..end], "t.ply").unwrap_err();
        assert!(
            e.contains("face 2 (byte") && e.contains("unexpected end of file"),
            "{e}"
        );
    }
}
