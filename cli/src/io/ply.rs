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

pub(super) struct Header {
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
    let body = &data[header.body..];
    if let Some(mesh) = fast::parse(&mut fast::Slice(body), &header, body.len() as u64) {
        return Ok(mesh);
    }
    parse_general(data, name, &header)
}

/// A binary file of a usual layout (see [`fast`]) read through one small
/// buffer, without a copy of the whole file: `head` holds the first bytes of
/// the file, `file` is positioned just after them, and `len` is the file's
/// length. `None` when the header is not wholly in `head`, for ascii and
/// other layouts, and for any error: the caller then reads the whole file
/// and hands it to [`parse`], which names the problem.
pub fn read_binary(file: impl std::io::Read, head: &[u8], len: u64) -> Option<RawMesh> {
    let header = parse_header(head, "").ok()?;
    // The line 'end_header' must have ended inside `head` (else the whole
    // file might say something else there).
    if header.encoding == Encoding::Ascii || head.get(header.body.checked_sub(1)?) != Some(&b'\n') {
        return None;
    }
    let first = &head[header.body..];
    let available = len.checked_sub(header.body as u64)?;
    fast::parse(
        &mut fast::Reader::new(file, first, fast::BUFFER),
        &header,
        available,
    )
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

/// Binary files (either byte order) of the usual layout, straight into the
/// output buffers: the vertex element of fixed-size scalars (x, y, z float or
/// double, optional uchar red, green, blue, anything else skipped), the face
/// element with one list of 3 int or uint indices (any integer count type),
/// other elements of fixed-size scalars. The body comes from a [`fast::Source`]:
/// the bytes in memory, or a file read through one small buffer (no copy of
/// the whole file). Sizes are checked against the length of the data before
/// anything is reserved, so the declared counts are trusted only up to what
/// the file holds. `None` for any other layout and for any error (a
/// non-finite coordinate, a face that is not a triangle, a negative index, a
/// short file): the general reader then reads the file again and names the
/// problem exactly as before.
pub(super) mod fast {
    use super::{stored_of, Encoding, Header, Prop, RawMesh, Ty};
    use std::io::Read;

    /// Bytes of the body in order, handed out in blocks of whole records.
    pub trait Source {
        /// Passes `count` records of `size` bytes to `f`, in blocks that each
        /// hold a whole number of records; false when the data ends first
        /// (or cannot be read).
        fn records(&mut self, count: usize, size: usize, f: impl FnMut(&[u8])) -> bool;
    }

    /// A body in memory: one block per element.
    pub struct Slice<'a>(pub &'a [u8]);

    impl Source for Slice<'_> {
        fn records(&mut self, count: usize, size: usize, mut f: impl FnMut(&[u8])) -> bool {
            match count.checked_mul(size) {
                Some(n) if n <= self.0.len() => {
                    let (block, rest) = self.0.split_at(n);
                    f(block);
                    self.0 = rest;
                    true
                }
                _ => false,
            }
        }
    }

    /// Size of a [`Reader`]'s buffer: large enough that a read costs little
    /// against its parsing, small enough to stay in the L2 cache.
    pub const BUFFER: usize = 1 << 20;

    /// A body read from a file (or any reader) through one buffer.
    pub struct Reader<R> {
        inner: R,
        buf: Vec<u8>,
        start: usize,
        end: usize,
    }

    impl<R: Read> Reader<R> {
        /// `first`: body bytes already read (after the header); `capacity`:
        /// the buffer's size ([`BUFFER`]; tests use tiny ones).
        pub fn new(inner: R, first: &[u8], capacity: usize) -> Reader<R> {
            let mut buf = vec![0u8; capacity.max(first.len())];
            buf[..first.len()].copy_from_slice(first);
            Reader {
                inner,
                buf,
                start: 0,
                end: first.len(),
            }
        }
    }

    impl<R: Read> Source for Reader<R> {
        fn records(&mut self, count: usize, size: usize, mut f: impl FnMut(&[u8])) -> bool {
            let Some(mut left) = count.checked_mul(size) else {
                return false;
            };
            if left == 0 {
                return true;
            }
            if self.buf.len() < size {
                self.buf.resize(size, 0);
            }
            loop {
                let whole = ((self.end - self.start) / size * size).min(left);
                if whole > 0 {
                    f(&self.buf[self.start..self.start + whole]);
                    self.start += whole;
                    left -= whole;
                }
                if left == 0 {
                    return true;
                }
                // Less than a record is left in the buffer: move it to the
                // front and fill the rest.
                self.buf.copy_within(self.start..self.end, 0);
                self.end -= self.start;
                self.start = 0;
                match self.inner.read(&mut self.buf[self.end..]) {
                    Ok(0) => return false,
                    Ok(n) => self.end += n,
                    Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                    Err(_) => return false,
                }
            }
        }
    }

    #[inline(always)]
    fn u16_of<const BE: bool>(b: [u8; 2]) -> u16 {
        if BE {
            u16::from_be_bytes(b)
        } else {
            u16::from_le_bytes(b)
        }
    }

    #[inline(always)]
    fn u32_at<const BE: bool>(b: &[u8], at: usize) -> u32 {
        let w = [b[at], b[at + 1], b[at + 2], b[at + 3]];
        if BE {
            u32::from_be_bytes(w)
        } else {
            u32::from_le_bytes(w)
        }
    }

    #[inline(always)]
    fn u64_at<const BE: bool>(b: &[u8], at: usize) -> u64 {
        let w: [u8; 8] = b[at..at + 8].try_into().unwrap();
        if BE {
            u64::from_be_bytes(w)
        } else {
            u64::from_le_bytes(w)
        }
    }

    #[inline(always)]
    fn coord<const BE: bool>(b: &[u8], at: usize, ty: Ty) -> f64 {
        match ty {
            Ty::F32 => f32::from_bits(u32_at::<BE>(b, at)) as f64,
            _ => f64::from_bits(u64_at::<BE>(b, at)),
        }
    }

    /// Faces of `S`-byte records: a `C`-byte count then three 4-byte
    /// indices. False when a count is not 3 or an index exceeds `limit`.
    fn face_block<const C: usize, const S: usize, const BE: bool>(
        block: &[u8],
        limit: u32,
        out: &mut Vec<[u32; 3]>,
    ) -> bool {
        let mut bad = false;
        out.extend(block.chunks_exact(S).map(|r| {
            let r: &[u8; S] = r.try_into().unwrap();
            let n = match C {
                1 => r[0] as u32,
                2 => u16_of::<BE>([r[0], r[1]]) as u32,
                _ => u32_at::<BE>(r, 0),
            };
            let t = [
                u32_at::<BE>(r, C),
                u32_at::<BE>(r, C + 4),
                u32_at::<BE>(r, C + 8),
            ];
            bad |= (n != 3) | (t[0] > limit) | (t[1] > limit) | (t[2] > limit);
            t
        }));
        !bad
    }

    type FaceBlock = fn(&[u8], u32, &mut Vec<[u32; 3]>) -> bool;

    fn face_block_for(count_size: usize, be: bool) -> FaceBlock {
        match (count_size, be) {
            (1, false) => face_block::<1, 13, false>,
            (2, false) => face_block::<2, 14, false>,
            (1, true) => face_block::<1, 13, true>,
            (2, true) => face_block::<2, 14, true>,
            (_, false) => face_block::<4, 16, false>,
            (_, true) => face_block::<4, 16, true>,
        }
    }

    /// Positions of `S`-byte records whose first 12 bytes are float x, y, z:
    /// the usual layout, with fixed offsets. False at a non-finite value.
    fn xyz_f32_block<const S: usize, const BE: bool>(
        block: &[u8],
        out: &mut Vec<[f64; 3]>,
    ) -> bool {
        let mut finite = true;
        out.extend(block.chunks_exact(S).map(|r| {
            let r: &[u8; S] = r.try_into().unwrap();
            let q = [
                f32::from_bits(u32_at::<BE>(r, 0)),
                f32::from_bits(u32_at::<BE>(r, 4)),
                f32::from_bits(u32_at::<BE>(r, 8)),
            ];
            finite &= q[0].is_finite() & q[1].is_finite() & q[2].is_finite();
            [q[0] as f64, q[1] as f64, q[2] as f64]
        }));
        finite
    }

    /// Positions of any fixed-size layout: (offset, type) of x, y and z.
    fn xyz_block<const BE: bool>(
        block: &[u8],
        size: usize,
        xyz: [(usize, Ty); 3],
        out: &mut Vec<[f64; 3]>,
    ) -> bool {
        let mut finite = true;
        out.extend(block.chunks_exact(size).map(|r| {
            let q = xyz.map(|(o, ty)| coord::<BE>(r, o, ty));
            finite &= q[0].is_finite() & q[1].is_finite() & q[2].is_finite();
            q
        }));
        finite
    }

    /// What the reader does with an element.
    enum Role {
        Skip,
        Vertex {
            xyz: [(usize, Ty); 3],
            rgb: Option<[usize; 3]>,
        },
        Face {
            count_size: usize,
            limit: u32,
        },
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

    /// Record size and role of each element, if the layout is a usual one
    /// with exactly one vertex and one face element.
    fn plan(header: &Header) -> Option<Vec<(usize, Role)>> {
        let mut plan = Vec::with_capacity(header.elements.len());
        let (mut vertices, mut faces) = (0, 0);
        for el in &header.elements {
            if el.name == b"face" {
                faces += 1;
                let [Prop::List { name, count, item }] = &el.props[..] else {
                    return None;
                };
                if !(name == b"vertex_indices" || name == b"vertex_index")
                    || !matches!(item, Ty::I32 | Ty::U32)
                    || count.is_float()
                {
                    return None;
                }
                // Every index a u32 below u32::MAX (for int: non-negative).
                let limit = if *item == Ty::I32 {
                    i32::MAX as u32
                } else {
                    u32::MAX - 1
                };
                let count_size = count.size();
                plan.push((count_size + 12, Role::Face { count_size, limit }));
                continue;
            }
            let (offsets, size) = layout(&el.props)?;
            if el.name != b"vertex" {
                plan.push((size, Role::Skip));
                continue;
            }
            vertices += 1;
            let scalar = |want: &[u8], u8_only: bool| {
                el.props.iter().position(|p| {
                    matches!(p, Prop::Scalar { name, ty } if name == want && (!u8_only || *ty == Ty::U8))
                })
            };
            let mut xyz = [(0usize, Ty::F32); 3];
            for (slot, axis) in xyz.iter_mut().zip([&b"x"[..], b"y", b"z"]) {
                let i = scalar(axis, false)?;
                let Prop::Scalar { ty, .. } = el.props[i] else {
                    return None;
                };
                if !ty.is_float() {
                    return None;
                }
                *slot = (offsets[i], ty);
            }
            let rgb = match [
                scalar(b"red", true),
                scalar(b"green", true),
                scalar(b"blue", true),
            ] {
                [Some(r), Some(g), Some(b)] => Some([offsets[r], offsets[g], offsets[b]]),
                _ => None,
            };
            plan.push((size, Role::Vertex { xyz, rgb }));
        }
        (vertices == 1 && faces == 1).then_some(plan)
    }

    /// The mesh of a binary body, `available` bytes long, from `src`.
    pub fn parse(src: &mut impl Source, header: &Header, available: u64) -> Option<RawMesh> {
        if header.encoding == Encoding::Ascii {
            return None;
        }
        let be = header.encoding == Encoding::Be;
        let plan = plan(header)?;
        // Every element must fit in the data before anything is reserved.
        let mut total = 0u64;
        for (el, (size, _)) in header.elements.iter().zip(&plan) {
            total = total.checked_add(el.count.checked_mul(*size as u64)?)?;
        }
        if total > available {
            return None;
        }
        // The elements after the last one read are not looked at.
        let last = plan
            .iter()
            .rposition(|(_, role)| !matches!(role, Role::Skip))?;
        let mut positions = None;
        let mut colors = None;
        let mut triangles = None;
        let mut stored = None;
        for (el, (size, role)) in header.elements.iter().zip(&plan).take(last + 1) {
            let count = usize::try_from(el.count).ok()?;
            let size = *size;
            match role {
                Role::Skip => {
                    if !src.records(count, size, |_| {}) {
                        return None;
                    }
                }
                Role::Face { count_size, limit } => {
                    let block = face_block_for(*count_size, be);
                    let mut tris: Vec<[u32; 3]> = super::super::big_vec(count);
                    let mut ok = true;
                    if !src.records(count, size, |b| ok &= block(b, *limit, &mut tris)) || !ok {
                        return None;
                    }
                    triangles = Some(tris);
                }
                Role::Vertex { xyz, rgb } => {
                    let mut p: Vec<[f64; 3]> = super::super::big_vec(count);
                    let mut rgb_out: Vec<[u8; 3]> =
                        Vec::with_capacity(if rgb.is_some() { count } else { 0 });
                    let usual_f32 = *xyz == [(0, Ty::F32), (4, Ty::F32), (8, Ty::F32)];
                    let mut ok = true;
                    let read = src.records(count, size, |b| {
                        ok &= match (usual_f32, size, be) {
                            (true, 12, false) => xyz_f32_block::<12, false>(b, &mut p),
                            (true, 15, false) => xyz_f32_block::<15, false>(b, &mut p),
                            (true, 12, true) => xyz_f32_block::<12, true>(b, &mut p),
                            (true, 15, true) => xyz_f32_block::<15, true>(b, &mut p),
                            (_, _, false) => xyz_block::<false>(b, size, *xyz, &mut p),
                            (_, _, true) => xyz_block::<true>(b, size, *xyz, &mut p),
                        };
                        if let Some([r, g, bl]) = *rgb {
                            rgb_out.extend(b.chunks_exact(size).map(|x| [x[r], x[g], x[bl]]));
                        }
                    });
                    if !read || !ok {
                        return None;
                    }
                    colors = rgb.map(|_| rgb_out);
                    stored = Some(stored_of(el));
                    positions = Some(p);
                }
            }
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

    /// A binary file (big endian when `be`): `vprops` per vertex (name,
    /// type), faces with `list COUNT ITEM vertex_indices`, and an extra
    /// element of scalars.
    fn binary(
        be: bool,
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
            "ply\nformat binary_{}_endian 1.0\nelement vertex {}\n",
            if be { "big" } else { "little" },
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
        let put = |b: &mut Vec<u8>, t: Ty, v: f64| {
            let mut x = match t {
                Ty::I8 | Ty::U8 => vec![v as i64 as u8],
                Ty::I16 | Ty::U16 => (v as i64 as u16).to_le_bytes().to_vec(),
                Ty::I32 | Ty::U32 => (v as i64 as u32).to_le_bytes().to_vec(),
                Ty::F32 => (v as f32).to_le_bytes().to_vec(),
                Ty::F64 => v.to_le_bytes().to_vec(),
            };
            if be {
                x.reverse();
            }
            b.extend_from_slice(&x);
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
        put(&mut b, Ty::I32, 7.0);
        put(&mut b, Ty::U8, 1.0);
        put(&mut b, Ty::I32, 8.0);
        put(&mut b, Ty::U8, 2.0);
        b
    }

    /// The fast reader of a binary file, from memory and streamed through
    /// buffers of several sizes (tiny ones split records across reads).
    /// Every way gives the same answer, which is returned.
    fn fast_all_ways(b: &[u8]) -> Option<RawMesh> {
        let header = parse_header(b, "t.ply").unwrap();
        let body = &b[header.body..];
        let mem = fast::parse(&mut fast::Slice(body), &header, body.len() as u64);
        for capacity in [1, 5, 13, 64, fast::BUFFER] {
            // `first`: part of the body came with the header's read.
            for split in [0, body.len().min(3), body.len() / 2] {
                let mut src = fast::Reader::new(&body[split..], &body[..split], capacity);
                let streamed = fast::parse(&mut src, &header, body.len() as u64);
                assert_eq!(streamed, mem, "capacity {capacity}, split {split}");
            }
        }
        mem
    }

    /// The fast binary reader takes the usual layouts and reads exactly what
    /// the general reader reads, in both byte orders; anything wrong goes to
    /// the general reader, whose message is the same as before.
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
        let layouts: [&[(&str, Ty)]; 6] = [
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
            &[
                ("x", F32),
                ("y", F32),
                ("z", F32),
                ("blue", U8),
                ("green", U8),
                ("red", U8),
            ],
        ];
        for be in [false, true] {
            for vprops in layouts {
                for count_ty in [U8, I8, U16, I16, U32, I32] {
                    for item_ty in [I32, U32] {
                        let b = binary(be, vprops, count_ty, item_ty, &verts, &faces);
                        let header = parse_header(&b, "t.ply").unwrap();
                        let fast = fast_all_ways(&b).expect("a usual layout");
                        let general = parse_general(&b, "t.ply", &header).unwrap();
                        let what = format!("be={be} {vprops:?} {count_ty:?} {item_ty:?}");
                        assert_eq!(fast, general, "{what}");
                        assert_eq!(fast.triangles, vec![[0, 1, 2], [0, 2, 3], [3, 2, 1]]);
                        assert_eq!(
                            fast.colors.is_some(),
                            vprops.len() == 6 && vprops[5].1 == U8,
                            "{what}"
                        );
                    }
                }
            }
        }
        // Other index types are left to the general reader.
        let b = binary(false, layouts[0], U8, U16, &verts, &faces);
        assert!(fast_all_ways(&b).is_none());
        assert_eq!(parse(&b, "t.ply").unwrap().triangles.len(), 3);
        // Errors: the fast reader declines, the message is the general one.
        let mut nan = verts;
        nan[2][1] = f64::NAN;
        let quad = [[3, 0, 1, 2], [4, 0, 2, 3], [3, 3, 2, 1]];
        let negative = [[3, 0, 1, 2], [3, 0, -2, 3], [3, 3, 2, 1]];
        let all_ones = [[3, 0, 1, 2], [3, 0, 2, 3], [3, 3, 2, u32::MAX as i64]];
        for be in [false, true] {
            let cases = [
                (
                    binary(be, layouts[0], U8, I32, &nan, &faces),
                    "vertex 2 (byte",
                ),
                (
                    binary(be, layouts[0], U8, I32, &verts, &quad),
                    "face 1 (byte",
                ),
                (
                    binary(be, layouts[0], U8, I32, &verts, &negative),
                    "is not a vertex index",
                ),
                (
                    binary(be, layouts[0], U32, U32, &verts, &all_ones),
                    "is not a vertex index",
                ),
            ];
            for (b, want) in cases {
                let header = parse_header(&b, "t.ply").unwrap();
                assert!(fast_all_ways(&b).is_none(), "{want}");
                let e = parse(&b, "t.ply").unwrap_err();
                assert_eq!(Err(e.clone()), parse_general(&b, "t.ply", &header));
                assert!(e.contains(want), "{e}");
            }
            let b = binary(be, layouts[0], U8, I32, &verts, &faces);
            // Cut inside the trailing element, inside the faces, inside the
            // vertices: the fast reader declines every cut.
            for cut in [1, 5, 12, 40, 60] {
                let short = &b[..b.len() - cut];
                assert!(fast_all_ways(short).is_none(), "cut {cut}");
                let e = parse(short, "t.ply").unwrap_err();
                assert!(e.contains("unexpected end of file"), "{e}");
            }
            let e = parse(&b[..b.len() - 12], "t.ply").unwrap_err();
            assert!(e.contains("face 2 (byte"), "{e}");
        }
        // Two vertex or face elements: the general reader decides.
        let two = String::from_utf8_lossy(&binary(false, layouts[0], U8, I32, &verts, &faces))
            .replace("element edge 2\nproperty int a\nproperty uchar b", "element vertex 0\nproperty float x\nproperty float y\nproperty float z\nelement edge 2\nproperty int a\nproperty uchar b");
        assert!(fast_all_ways(two.as_bytes()).is_none());
    }
}
