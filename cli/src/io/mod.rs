//! Mesh files: OFF (and COFF), OBJ, PLY (ascii, binary little and big endian).
//!
//! Readers keep the vertex and face order of the file exactly (the verifier's
//! report is in that order) and never trust a declared element count for an
//! allocation: reservations are capped and vectors grow as data arrives, so a
//! header claiming 10^12 vertices fails at the end of the data, not in malloc.
//!
//! This module knows nothing of the watermark library, so it can be tested on
//! its own; `commands` turns a [`RawMesh`] into a `meshseal::Mesh`.

pub mod obj;
pub mod off;
pub mod ply;

use std::fmt::Write as _;
use std::path::Path;

/// Largest number of elements reserved up front, whatever a header says.
pub(crate) const MAX_RESERVE: usize = 1 << 16;

/// How the positions were stored in the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stored {
    /// float32: a PLY `float`, or text whose every coordinate is the decimal
    /// rendering of a float32 value.
    F32,
    F64,
}

/// A mesh as read from a file, before any validation by the library.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RawMesh {
    pub positions: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
    /// `None` until a reader has decided; readers always set it.
    pub stored: Option<Stored>,
    /// Vertex colours, when the file has them (PLY red/green/blue).
    pub colors: Option<Vec<[u8; 3]>>,
    /// 1-based line of each face in a text file, to point error messages at it.
    pub face_lines: Option<Vec<u32>>,
}

impl RawMesh {
    pub fn stored(&self) -> Stored {
        self.stored.unwrap_or(Stored::F64)
    }

    /// "file:line" of face `t` when known, else "file: face t".
    pub fn face_position(&self, file: &str, t: usize) -> String {
        match self.face_lines.as_ref().and_then(|l| l.get(t)) {
            Some(line) => format!("{file}:{line}: face {t}"),
            None => format!("{file}: face {t}"),
        }
    }
}

/// File formats, chosen by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Off,
    Obj,
    Ply,
}

impl Format {
    /// From the extension (case-insensitive).
    pub fn from_path(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "off" | "coff" => Some(Format::Off),
            "obj" => Some(Format::Obj),
            "ply" => Some(Format::Ply),
            _ => None,
        }
    }

    /// From the first bytes, for inputs with an unknown extension.
    fn sniff(data: &[u8]) -> Option<Format> {
        let head = &data[..data.len().min(64)];
        if head.starts_with(b"ply") {
            return Some(Format::Ply);
        }
        let first = head.split(|&b| b == b'\n').next().unwrap_or(&[]);
        let word = String::from_utf8_lossy(first).trim().to_string();
        if word.ends_with("OFF") || word.starts_with("OFF") || word.starts_with("COFF") {
            return Some(Format::Off);
        }
        None
    }
}

/// An empty vector with room for `n` elements; large ones ask Linux for
/// transparent huge pages (see `meshseal::topology::hint_huge_pages`: filling
/// a fresh buffer of tens of MB otherwise costs one page fault per 4 KiB).
pub(crate) fn big_vec<T>(n: usize) -> Vec<T> {
    let v: Vec<T> = Vec::with_capacity(n);
    meshseal::topology::hint_huge_pages(&v);
    v
}

/// Read a mesh; errors are one line naming the file and the position.
///
/// The first megabyte is read first: a smaller file is then parsed from it;
/// a binary PLY of a usual layout is parsed while the rest is read through
/// one buffer of that size (no copy of the whole file, whose fresh memory
/// cost about as much as the parsing: 46 -> 25 ms for 43 MB); anything else
/// is read whole and parsed from memory, which is also how every error is
/// reported.
pub fn read_mesh(path: &Path) -> Result<RawMesh, String> {
    use std::io::{Read as _, Seek as _};
    let name = path.display().to_string();
    let cannot = |e: std::io::Error| format!("{name}: cannot read: {e}");
    let mut file = std::fs::File::open(path).map_err(cannot)?;
    let meta = file.metadata().map_err(cannot)?;
    let mut head = Vec::with_capacity(ply::fast::BUFFER);
    (&mut file)
        .take(ply::fast::BUFFER as u64)
        .read_to_end(&mut head)
        .map_err(cannot)?;
    let format = Format::from_path(path)
        .or_else(|| Format::sniff(&head))
        .ok_or_else(|| format!("{name}: unknown mesh format (use a .off, .obj or .ply file)"))?;
    if head.len() < ply::fast::BUFFER {
        return parse_mesh(&head, format, &name);
    }
    let streamed = format == Format::Ply && meta.is_file();
    if streamed {
        if let Some(mesh) = ply::read_binary(&mut file, &head, meta.len()) {
            return Ok(mesh);
        }
        // The reader has moved on: read everything again.
        file.rewind().map_err(cannot)?;
    }
    // One byte more than the size, so that reaching the end needs no regrowth.
    let mut data = big_vec((meta.len() as usize).saturating_add(1));
    if !streamed {
        data.extend_from_slice(&head);
    }
    drop(head);
    file.read_to_end(&mut data).map_err(cannot)?;
    parse_mesh(&data, format, &name)
}

/// Parse bytes of a known format; `name` is used in messages.
pub fn parse_mesh(data: &[u8], format: Format, name: &str) -> Result<RawMesh, String> {
    match format {
        Format::Off => off::parse(data, name),
        Format::Obj => obj::parse(data, name),
        Format::Ply => ply::parse(data, name),
    }
}

/// What to write.
pub struct MeshOut<'a> {
    pub positions: &'a [[f64; 3]],
    pub triangles: &'a [[u32; 3]],
    pub stored: Stored,
    pub colors: Option<&'a [[u8; 3]]>,
}

/// Options of the writers.
#[derive(Clone, Copy, Debug, Default)]
pub struct WriteOptions {
    /// PLY as ascii instead of binary little endian.
    pub ply_ascii: bool,
}

/// Write a mesh in the format of `path`'s extension.
pub fn write_mesh(path: &Path, mesh: &MeshOut, opts: WriteOptions) -> Result<(), String> {
    let name = path.display().to_string();
    let format = Format::from_path(path).ok_or_else(|| {
        format!("{name}: unknown output format (use a .off, .obj or .ply file name)")
    })?;
    let bytes = encode_mesh(mesh, format, opts);
    std::fs::write(path, bytes).map_err(|e| format!("{name}: cannot write: {e}"))
}

/// Encode a mesh in memory.
pub fn encode_mesh(mesh: &MeshOut, format: Format, opts: WriteOptions) -> Vec<u8> {
    match format {
        Format::Off => off::encode(mesh),
        Format::Obj => obj::encode(mesh),
        Format::Ply => ply::encode(mesh, opts.ply_ascii),
    }
}

/// Append a coordinate with the shortest text that parses back to the same
/// value at `stored` precision. Rust's `{}` and `{:e}` both give the shortest
/// round-trip digits; `{}` never uses an exponent, so extreme magnitudes use
/// `{:e}` to stay short.
pub(crate) fn push_coord(out: &mut String, x: f64, stored: Stored) {
    let a = x.abs();
    let plain = a == 0.0 || (1e-5..1e16).contains(&a);
    let _ = match (stored, plain) {
        (Stored::F32, true) => write!(out, "{}", x as f32),
        (Stored::F32, false) => write!(out, "{:e}", x as f32),
        (Stored::F64, true) => write!(out, "{x}"),
        (Stored::F64, false) => write!(out, "{x:e}"),
    };
}

/// Parses the coordinates of a text file and decides its storage precision.
///
/// A coordinate counts as float32 when its text is a decimal rendering of a
/// float32 value: either the exact value, or the same number as the shortest
/// text of the nearest float32 (what `{}` prints, and what `%g`-style writers
/// with up to 7 significant digits print). Reading such a file back as the
/// float32 values recovers exactly what was written; reading "0.1" as f64
/// would not. One coordinate that is not (e.g. 17 significant digits) makes the
/// whole file float64.
pub(crate) struct CoordReader {
    f64s: Vec<[f64; 3]>,
    f32s: Vec<[f32; 3]>,
    all_f32: bool,
    scratch: String,
}

impl CoordReader {
    pub fn new(reserve: usize) -> CoordReader {
        let n = reserve.min(MAX_RESERVE);
        CoordReader {
            f64s: Vec::with_capacity(n),
            f32s: Vec::with_capacity(n),
            all_f32: true,
            scratch: String::new(),
        }
    }

    /// Parse three tokens; the error is a message without position.
    pub fn push(&mut self, toks: [&[u8]; 3]) -> Result<(), String> {
        let mut p64 = [0.0f64; 3];
        let mut p32 = [0.0f32; 3];
        for k in 0..3 {
            let s = as_str(toks[k]);
            let x64 = s.and_then(|s| s.parse::<f64>().ok());
            let (s, x64) = match (s, x64) {
                (Some(s), Some(x)) if x.is_finite() => (s, x),
                (Some(s), Some(_)) => {
                    return Err(format!("coordinate '{s}' is not a finite number"))
                }
                _ => {
                    return Err(format!(
                        "'{}' is not a number",
                        String::from_utf8_lossy(toks[k])
                    ))
                }
            };
            p64[k] = x64;
            if self.all_f32 {
                match self.f32_of(s, x64) {
                    Some(x32) => p32[k] = x32,
                    None => {
                        self.all_f32 = false;
                        self.f32s = Vec::new();
                    }
                }
            }
        }
        self.f64s.push(p64);
        if self.all_f32 {
            self.f32s.push(p32);
        }
        Ok(())
    }

    /// The float32 value of the text `s` (whose f64 value is `x64`) when the
    /// text is a decimal rendering of it (see the type's documentation).
    fn f32_of(&mut self, s: &str, x64: f64) -> Option<f32> {
        // The exact value of a float32: its nearest float32 is itself.
        if x64 as f32 as f64 == x64 {
            return Some(x64 as f32);
        }
        let x32: f32 = s.parse().ok()?;
        if !x32.is_finite() {
            return None;
        }
        // At most 6 significant digits, in the normal range: no other decimal
        // of 6 digits or fewer lies within a float32 step of it (relative
        // spacing above 1e-6 against 2^-23), so the text is the shortest
        // rendering of x32 and the check below would succeed.
        if x32.abs() >= f32::MIN_POSITIVE && significant_digits(s.as_bytes()) <= 6 {
            return Some(x32);
        }
        self.scratch.clear();
        let _ = write!(self.scratch, "{x32:e}");
        (self.scratch.parse::<f64>().ok() == Some(x64)).then_some(x32)
    }

    pub fn len(&self) -> usize {
        self.f64s.len()
    }

    /// The positions at the decided precision.
    pub fn finish(self) -> (Vec<[f64; 3]>, Stored) {
        if self.all_f32 && !self.f64s.is_empty() {
            let p = self
                .f32s
                .iter()
                .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64])
                .collect();
            (p, Stored::F32)
        } else {
            (self.f64s, Stored::F64)
        }
    }
}

/// Digits of a decimal number's mantissa from the first non-zero one (an
/// upper bound of its significant digits: trailing zeros count).
fn significant_digits(s: &[u8]) -> usize {
    let mut n = 0;
    for &b in s {
        match b {
            b'e' | b'E' => break,
            b'1'..=b'9' => n += 1,
            b'0' if n > 0 => n += 1,
            _ => {}
        }
    }
    n
}

/// A token as text: ASCII without a second look, else checked UTF-8.
pub(crate) fn as_str(tok: &[u8]) -> Option<&str> {
    if tok.is_ascii() {
        // SAFETY: ASCII bytes are valid UTF-8.
        Some(unsafe { std::str::from_utf8_unchecked(tok) })
    } else {
        std::str::from_utf8(tok).ok()
    }
}

/// Lines of a text file: (1-based number, content before any `#`, trimmed).
pub(crate) fn text_lines(data: &[u8], comments: bool) -> impl Iterator<Item = (u32, &[u8])> {
    data.split(|&b| b == b'\n')
        .enumerate()
        .map(move |(i, line)| {
            let line = if comments {
                match line.iter().position(|&b| b == b'#') {
                    Some(p) => &line[..p],
                    None => line,
                }
            } else {
                line
            };
            (i as u32 + 1, trim(line))
        })
}

pub(crate) fn trim(mut s: &[u8]) -> &[u8] {
    while let [first, rest @ ..] = s {
        if first.is_ascii_whitespace() {
            s = rest;
        } else {
            break;
        }
    }
    while let [rest @ .., last] = s {
        if last.is_ascii_whitespace() {
            s = rest;
        } else {
            break;
        }
    }
    s
}

pub(crate) fn tokens(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|b| b.is_ascii_whitespace())
        .filter(|t| !t.is_empty())
}

pub(crate) fn lossy(b: &[u8]) -> String {
    let s = String::from_utf8_lossy(b);
    if s.chars().count() > 40 {
        format!("{}...", s.chars().take(40).collect::<String>())
    } else {
        s.into_owned()
    }
}

/// Parse a non-negative integer token (as `u64::from_str`; plain digits
/// without a second pass).
pub(crate) fn parse_count(tok: &[u8]) -> Option<u64> {
    if !tok.is_empty() && tok.len() <= 19 && tok.iter().all(u8::is_ascii_digit) {
        return Some(tok.iter().fold(0u64, |n, &d| n * 10 + (d - b'0') as u64));
    }
    std::str::from_utf8(tok).ok()?.parse::<u64>().ok()
}

/// The first three tokens and how many there were (up to 3), without
/// allocating.
pub(crate) fn first_three<'a>(toks: impl Iterator<Item = &'a [u8]>) -> ([&'a [u8]; 3], usize) {
    let mut t: [&[u8]; 3] = [&[]; 3];
    let mut n = 0;
    for (slot, tok) in t.iter_mut().zip(toks) {
        *slot = tok;
        n += 1;
    }
    (t, n)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn out(stored: Stored) -> (Vec<[f64; 3]>, Vec<[u32; 3]>, Stored) {
        let p = vec![
            [0.1f32 as f64, -2.5, 1e-7f32 as f64],
            [3.0e20f32 as f64, 0.0, -0.0],
            [(1.0f32 / 3.0) as f64, 7.0, 123456.79f32 as f64],
        ];
        let p = match stored {
            Stored::F32 => p,
            Stored::F64 => vec![
                [0.1, -2.5, 1e-7],
                [3.0e20, 1.0 / 3.0, -0.0],
                [std::f64::consts::PI, 7.0, 2.0],
            ],
        };
        (p, vec![[0, 1, 2]], stored)
    }

    #[test]
    fn round_trip_every_format_and_precision() {
        for stored in [Stored::F32, Stored::F64] {
            let (p, t, s) = out(stored);
            let colors = vec![[255u8, 0, 0], [255, 255, 255], [1, 2, 3]];
            for format in [Format::Off, Format::Obj, Format::Ply] {
                for ply_ascii in [false, true] {
                    let m = MeshOut {
                        positions: &p,
                        triangles: &t,
                        stored: s,
                        colors: Some(&colors),
                    };
                    let bytes = encode_mesh(&m, format, WriteOptions { ply_ascii });
                    let back = parse_mesh(&bytes, format, "x").unwrap();
                    assert_eq!(back.positions, p, "{format:?} {stored:?}");
                    assert_eq!(back.triangles, t);
                    assert_eq!(back.stored(), stored, "{format:?} ascii={ply_ascii}");
                    if format == Format::Ply {
                        assert_eq!(back.colors.as_deref(), Some(&colors[..]));
                    }
                }
            }
        }
    }

    #[test]
    fn f32_detection_of_text() {
        let mut r = CoordReader::new(1);
        r.push([b"0.722566", b"-0.009364", b"1"]).unwrap();
        r.push([b"0.1", b"0.100000001490116119384765625", b"1e-3"])
            .unwrap();
        let (p, s) = r.finish();
        assert_eq!(s, Stored::F32);
        assert_eq!(p[1][0], 0.1f32 as f64);
        assert_eq!(p[1][1], 0.1f32 as f64);
        let mut r = CoordReader::new(1);
        r.push([b"0.1", b"0.30000000000000004", b"1"]).unwrap();
        assert_eq!(
            r.finish(),
            (vec![[0.1, 0.30000000000000004, 1.0]], Stored::F64)
        );
        let mut r = CoordReader::new(1);
        assert!(r.push([b"nan", b"0", b"0"]).unwrap_err().contains("finite"));
        assert!(r
            .push([b"1,5", b"0", b"0"])
            .unwrap_err()
            .contains("not a number"));
    }

    /// The shortcuts of `f32_of` (exact float32 values, texts of at most 6
    /// significant digits) decide as the full check would: the text's value
    /// is that of the shortest rendering of its nearest float32.
    #[test]
    fn f32_shortcuts_agree_with_the_full_check() {
        let full = |s: &str| -> bool {
            let x64: f64 = s.parse().unwrap();
            let x32: f32 = s.parse().unwrap();
            x32.is_finite()
                && (x32 as f64 == x64 || format!("{x32:e}").parse::<f64>().ok() == Some(x64))
        };
        let mut r = CoordReader::new(1);
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut checked = 0;
        for i in 0..60_000u32 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let x = f32::from_bits(state as u32);
            if !x.is_finite() {
                continue;
            }
            let y = (state >> 32) as f64 / 4e9 * 10f64.powi((i % 13) as i32 - 6);
            for s in [
                format!("{x}"),
                format!("{x:e}"),
                format!("{x:.5e}"),
                format!("{x:.6e}"),
                format!("{x:.8e}"),
                format!("{y:.5}"),
                format!("{y:.6e}"),
                format!("{y:.7e}"),
                format!("{}", y as f32),
                format!("{y}"),
            ] {
                let x64: f64 = s.parse().unwrap();
                if !x64.is_finite() {
                    continue;
                }
                assert_eq!(r.f32_of(&s, x64).is_some(), full(&s), "{s}");
                checked += 1;
            }
        }
        assert!(checked > 500_000);
    }

    #[test]
    fn shortest_text() {
        let mut s = String::new();
        push_coord(&mut s, 0.1f32 as f64, Stored::F32);
        s.push(' ');
        push_coord(&mut s, 0.1, Stored::F64);
        s.push(' ');
        push_coord(&mut s, 1e-30, Stored::F64);
        assert_eq!(s, "0.1 0.1 1e-30");
    }
}
