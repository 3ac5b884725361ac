//! Input decoding shared by the fuzz targets, and the encoder that writes the
//! seed corpora (`cargo run --example seed_corpus`).
//!
//! # Buffer format (targets `mesh_buffers` and `seal_verify`)
//! ```text
//! byte 0      flags: bit 0 = coordinates are f64 (else f32)
//!                    bits 1-2 = parameter set (0 calibrated, 1 calibrated with two
//!                    primitives, 2 paper, 3 calibrated with an f64 target)
//! bytes 1..5  vertex count n, u32 little endian (clamped to what the data holds)
//! then        3 n coordinates, little endian f32 or f64
//! then        vertex indices, u32 little endian, 3 per triangle (a partial
//!             triangle at the end is dropped)
//! ```
//! Every byte string decodes to something, so libFuzzer's mutations of a seed
//! (a real semi-regular mesh) give near-valid meshes: an index off by a bit, a
//! coordinate turned NaN, a face cut in half.

use meshseal::{Mesh, Params, Precision, Primitives};

/// A decoded buffer input.
pub struct Buffers {
    pub f64: bool,
    pub params: Params,
    /// Flat coordinates, 3 per vertex (widened to f64 for f32 input).
    pub xyz: Vec<f64>,
    /// Flat coordinates as given, for f32 input.
    pub xyz32: Vec<f32>,
    pub indices: Vec<u32>,
}

impl Buffers {
    /// The mesh the library builds from these buffers (or its error).
    pub fn mesh(&self) -> meshseal::Result<Mesh> {
        if self.f64 {
            Mesh::from_flat_f64(&self.xyz, &self.indices)
        } else {
            Mesh::from_flat_f32(&self.xyz32, &self.indices)
        }
    }
}

/// The parameter set of flag bits 1-2.
pub fn params_of(code: u8) -> Params {
    match code & 3 {
        0 => Params::calibrated(),
        1 => Params {
            primitives: Primitives::Two,
            ..Params::calibrated()
        },
        2 => Params::paper(),
        _ => Params {
            target_precision: Precision::F64,
            ..Params::calibrated()
        },
    }
}

/// Decode any byte string (see the module docs).
pub fn decode(data: &[u8]) -> Buffers {
    let flags = data.first().copied().unwrap_or(0);
    let f64 = flags & 1 != 0;
    let params = params_of(flags >> 1);
    let declared = data
        .get(1..5)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
        .unwrap_or(0);
    let rest = data.get(5..).unwrap_or(&[]);
    let size = if f64 { 24 } else { 12 };
    let n = declared.min(rest.len() / size);
    let (coords, idx) = rest.split_at(n * size);
    let mut xyz = Vec::with_capacity(n * 3);
    let mut xyz32 = Vec::new();
    if f64 {
        for c in coords.chunks_exact(8) {
            xyz.push(f64::from_le_bytes(c.try_into().unwrap()));
        }
    } else {
        xyz32.reserve(n * 3);
        for c in coords.chunks_exact(4) {
            let v = f32::from_le_bytes(c.try_into().unwrap());
            xyz32.push(v);
            xyz.push(v as f64);
        }
    }
    let indices: Vec<u32> = idx
        .chunks_exact(12)
        .flat_map(|t| t.chunks_exact(4))
        .map(|b| u32::from_le_bytes(b.try_into().unwrap()))
        .collect();
    Buffers {
        f64,
        params,
        xyz,
        xyz32,
        indices,
    }
}

/// Encode a mesh in the buffer format (f32 when every coordinate is f32-exact).
pub fn encode(mesh: &Mesh, params_code: u8) -> Vec<u8> {
    let f32_exact = mesh.effective_precision() == Precision::F32;
    let mut out = vec![(!f32_exact) as u8 | (params_code & 3) << 1];
    out.extend_from_slice(&(mesh.vertex_count() as u32).to_le_bytes());
    for p in mesh.positions() {
        for &c in p {
            if f32_exact {
                out.extend_from_slice(&(c as f32).to_le_bytes());
            } else {
                out.extend_from_slice(&c.to_le_bytes());
            }
        }
    }
    for t in mesh.triangles() {
        for &i in t {
            out.extend_from_slice(&i.to_le_bytes());
        }
    }
    out
}

/// A little-endian byte reader that yields zeros past the end.
pub struct Reader<'a> {
    data: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    pub fn new(data: &'a [u8]) -> Self {
        Reader { data, at: 0 }
    }
    pub fn u8(&mut self) -> u8 {
        let b = self.data.get(self.at).copied().unwrap_or(0);
        self.at += 1;
        b
    }
    pub fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }
    pub fn u64(&mut self) -> u64 {
        self.u32() as u64 | (self.u32() as u64) << 32
    }
    pub fn f64(&mut self) -> f64 {
        f64::from_bits(self.u64())
    }
    /// A fraction in [0, 1) from 16 bits.
    pub fn unit(&mut self) -> f64 {
        (self.u8() as u32 | (self.u8() as u32) << 8) as f64 / 65536.0
    }
    pub fn secret(&mut self) -> [u8; 32] {
        let mut s = [0u8; 32];
        for b in &mut s {
            *b = self.u8();
        }
        s
    }
}

/// Shuffle vertices and faces and rotate each face's indices (a seeded LCG:
/// the fuzzer controls the seed).
pub fn shuffle(mesh: &Mesh, seed: u64) -> Mesh {
    let mut state = seed | 1;
    let mut next = |n: usize| {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 33) as usize) % n.max(1)
    };
    let perm = |n: usize, next: &mut dyn FnMut(usize) -> usize| {
        let mut p: Vec<u32> = (0..n as u32).collect();
        for i in (1..n).rev() {
            p.swap(i, next(i + 1));
        }
        p
    };
    let vp = perm(mesh.vertex_count(), &mut next);
    let fp = perm(mesh.face_count(), &mut next);
    let mut pos = vec![[0.0; 3]; mesh.vertex_count()];
    for (v, p) in mesh.positions().iter().enumerate() {
        pos[vp[v] as usize] = *p;
    }
    let mut tris = vec![[0u32; 3]; mesh.face_count()];
    for (f, t) in mesh.triangles().iter().enumerate() {
        let k = next(3);
        let t = [vp[t[0] as usize], vp[t[1] as usize], vp[t[2] as usize]];
        tris[fp[f] as usize] = [t[k], t[(k + 1) % 3], t[(k + 2) % 3]];
    }
    Mesh::new(pos, tris, mesh.precision()).expect("a shuffle of a valid mesh is valid")
}

/// p -> s R p + t with R from a (not necessarily unit) quaternion, stored at
/// `prec`; None when a coordinate overflows.
pub fn similarity(mesh: &Mesh, q: [f64; 4], s: f64, t: [f64; 3], prec: Precision) -> Option<Mesh> {
    let n = (q.iter().map(|x| x * x).sum::<f64>()).sqrt();
    let [x, y, z, w] = if n > 1e-6 {
        [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
    } else {
        [0.0, 0.0, 0.0, 1.0]
    };
    let r = meshseal::shapes::rotation_from_quaternion([x, y, z, w]);
    let pos = mesh
        .positions()
        .iter()
        .map(|p| {
            let mut o = [0.0; 3];
            for i in 0..3 {
                o[i] = prec.round(s * (r[i][0] * p[0] + r[i][1] * p[1] + r[i][2] * p[2]) + t[i]);
            }
            o
        })
        .collect();
    let mut m = mesh.clone();
    m.set_positions(pos, prec).ok()?;
    Some(m)
}

/// The file-reader targets: parse, check, write, parse again.
pub fn check_reader(data: &[u8], format: meshseal_cli::io::Format) {
    use meshseal_cli::io::{encode_mesh, parse_mesh, MeshOut, WriteOptions};
    let raw = match parse_mesh(data, format, "fuzz") {
        Ok(raw) => raw,
        Err(msg) => {
            assert!(!msg.is_empty(), "an error without a message");
            return;
        }
    };
    if let Some(c) = &raw.colors {
        assert_eq!(c.len(), raw.positions.len(), "one colour per vertex");
    }
    if let Some(l) = &raw.face_lines {
        assert_eq!(l.len(), raw.triangles.len(), "one line per face");
    }
    // What the library makes of it (any error is fine, a panic is not).
    if let Ok(mesh) = Mesh::new(raw.positions.clone(), raw.triangles.clone(), Precision::F64) {
        let _ = meshseal::info(&mesh);
    }
    // Round trip through the writer of the same format.
    if !raw.positions.iter().flatten().all(|c| c.is_finite()) {
        return;
    }
    for ply_ascii in [false, true] {
        let out = MeshOut {
            positions: &raw.positions,
            triangles: &raw.triangles,
            stored: raw.stored(),
            colors: raw.colors.as_deref(),
        };
        let bytes = encode_mesh(&out, format, WriteOptions { ply_ascii });
        let back = parse_mesh(&bytes, format, "round trip").expect("a written mesh reads back");
        assert_eq!(
            back.triangles, raw.triangles,
            "triangles change in a round trip"
        );
        assert_eq!(
            back.positions, raw.positions,
            "positions change in a round trip"
        );
        assert_eq!(
            back.stored(),
            raw.stored(),
            "the stored precision changes in a round trip"
        );
        if format != meshseal_cli::io::Format::Ply {
            break;
        }
    }
}
