//! Indexed triangle mesh: positions kept in f64 in the caller's vertex order,
//! with the precision they were stored at. Construction runs the cheap checks;
//! topological checks (manifoldness, orientation) run in [`crate::topology`].

use crate::error::{Error, Result};
use crate::params::Precision;

/// Largest coordinate magnitude accepted.
pub const MAX_COORDINATE: f64 = 1e30;

/// A validated indexed triangle mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    positions: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
    precision: Precision,
}

impl Mesh {
    /// Positions in f64 with their storage precision, triangles as index triples.
    ///
    /// Errors: [`Error::EmptyMesh`], [`Error::TooLarge`], [`Error::NonFiniteCoordinate`],
    /// [`Error::IndexOutOfRange`], [`Error::DegenerateFace`], [`Error::UnreferencedVertex`]
    /// (unreferenced vertices are refused: they would carry no seal).
    pub fn new(
        positions: Vec<[f64; 3]>,
        triangles: Vec<[u32; 3]>,
        precision: Precision,
    ) -> Result<Mesh> {
        if positions.is_empty() || triangles.is_empty() {
            return Err(Error::EmptyMesh);
        }
        if positions.len() >= u32::MAX as usize || triangles.len() >= (u32::MAX / 4) as usize {
            return Err(Error::TooLarge(format!(
                "{} vertices and {} triangles: at most 2^32-2 vertices and 2^30-1 triangles",
                positions.len(),
                triangles.len()
            )));
        }
        // One branch-free pass for the usual case (NaN fails the comparison,
        // infinities exceed the bound); the first offending vertex otherwise.
        let all_in_range = positions.iter().fold(true, |ok, p| {
            ok & (p[0].abs() <= MAX_COORDINATE)
                & (p[1].abs() <= MAX_COORDINATE)
                & (p[2].abs() <= MAX_COORDINATE)
        });
        if !all_in_range {
            return Err(Self::coordinate_error(&positions));
        }
        let n = positions.len();
        let mut used = vec![false; n];
        for (t, tri) in triangles.iter().enumerate() {
            for &i in tri {
                if i as usize >= n {
                    return Err(Error::IndexOutOfRange {
                        triangle: t,
                        index: i,
                        vertex_count: n,
                    });
                }
                used[i as usize] = true;
            }
            if tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0] {
                return Err(Error::DegenerateFace { triangle: t });
            }
        }
        if let Some(v) = used.iter().position(|u| !u) {
            return Err(Error::UnreferencedVertex { vertex: v });
        }
        Ok(Mesh {
            positions,
            triangles,
            precision,
        })
    }

    /// The error for the first non-finite coordinate, else the first too large.
    #[cold]
    fn coordinate_error(positions: &[[f64; 3]]) -> Error {
        if let Some(v) = positions
            .iter()
            .position(|p| !p.iter().all(|c| c.is_finite()))
        {
            return Error::NonFiniteCoordinate { vertex: v };
        }
        // Beyond this the rounding bounds of verification overflow: refuse.
        let v = positions
            .iter()
            .position(|p| p.iter().any(|c| c.abs() > MAX_COORDINATE))
            .unwrap_or(0);
        Error::TooLarge(format!(
            "vertex {v} has a coordinate beyond {MAX_COORDINATE:e}"
        ))
    }

    /// From float32 positions (precision F32).
    pub fn from_f32(positions: &[[f32; 3]], triangles: &[[u32; 3]]) -> Result<Mesh> {
        let p = positions
            .iter()
            .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64])
            .collect();
        Mesh::new(p, triangles.to_vec(), Precision::F32)
    }

    /// From float64 positions (precision F64).
    pub fn from_f64(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> Result<Mesh> {
        Mesh::new(positions.to_vec(), triangles.to_vec(), Precision::F64)
    }

    /// From flat interleaved buffers: xyz (3 per vertex) and indices (3 per triangle).
    pub fn from_flat_f32(xyz: &[f32], indices: &[u32]) -> Result<Mesh> {
        let (p, t) = flat(xyz, indices)?;
        Mesh::from_f32(p, t)
    }

    /// From flat interleaved buffers: xyz (3 per vertex) and indices (3 per triangle).
    pub fn from_flat_f64(xyz: &[f64], indices: &[u32]) -> Result<Mesh> {
        let (p, t) = flat(xyz, indices)?;
        Mesh::from_f64(p, t)
    }

    pub fn positions(&self) -> &[[f64; 3]] {
        &self.positions
    }

    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    pub fn face_count(&self) -> usize {
        self.triangles.len()
    }

    /// The precision the positions were given in.
    pub fn precision(&self) -> Precision {
        self.precision
    }

    /// The precision verification assumes: F32 when the positions were given in
    /// f32, or when every f64 coordinate is exactly representable in f32 (data
    /// that was stored in float32 and widened on the way), unless that float32
    /// data reads like 6-digit text (below); `Digits(N)` when the coordinates
    /// read like text with N significant digits (6..=15: N is the fewest digits
    /// that reproduce every coordinate of an evenly spread sample of up to
    /// 4096); F64 otherwise.
    ///
    /// Float32 data reads like 6-digit text when every sampled coordinate is the
    /// float32 nearest to a 6-significant-digit decimal and at least one is not
    /// that decimal exactly (small integers and halves, exact in both, stay
    /// F32): a file written with 6 digits (OpenMesh's default `write_mesh`, a
    /// C++ stream's default) and read into float32. It reads like 7-digit
    /// text (vcglib's and MeshLab's default, whose rounding of up to 5e-7 is
    /// twice the float32 bound at the default `tolerance_factor` 4) when every
    /// sampled coordinate is the float32 nearest to a 7-digit decimal and at
    /// least 16 of them could have shown otherwise (their float32 spacing a
    /// quarter of the decimal's or finer, and needing all 7 digits): each of
    /// those fits by chance with probability at most 1/4, so unrelated float32
    /// data with independent coordinates passes with at most about 4^-16 (an
    /// argument, not a measurement).
    ///
    /// Assuming a coarser precision than the data has only widens the
    /// verifier's tolerance boxes, which can make edges undecidable but never
    /// valid, so a crafted mix of coordinates buys an attacker nothing.
    pub fn effective_precision(&self) -> Precision {
        crate::stored::effective_precision(&self.positions, self.precision)
    }

    /// The precision verification reads this copy at, and its bound on each
    /// vertex's error for `tolerance_factor` `factor`: the effective
    /// precision's ([`Precision::error_model`]), with the rounding of fixed
    /// decimals where the coordinates read as such (OpenMesh's OBJ writer:
    /// half a unit of the last decimal on each coordinate, whatever |p|).
    pub fn stored_error(&self, factor: f64) -> (Precision, crate::params::VertexError) {
        crate::stored::copy_error(&self.positions, self.precision, factor)
    }

    /// Replace all positions (same count), keeping the connectivity.
    pub fn set_positions(&mut self, positions: Vec<[f64; 3]>, precision: Precision) -> Result<()> {
        if positions.len() != self.positions.len() {
            return Err(Error::InvalidArgument(format!(
                "{} positions given for a mesh of {} vertices",
                positions.len(),
                self.positions.len()
            )));
        }
        if let Some(v) = positions
            .iter()
            .position(|p| !p.iter().all(|c| c.is_finite()))
        {
            return Err(Error::NonFiniteCoordinate { vertex: v });
        }
        self.positions = positions;
        self.precision = precision;
        Ok(())
    }

    /// Positions converted to f32 (rounded to nearest).
    pub fn positions_f32(&self) -> Vec<[f32; 3]> {
        self.positions
            .iter()
            .map(|p| [p[0] as f32, p[1] as f32, p[2] as f32])
            .collect()
    }

    /// Axis-aligned bounding box (min, max).
    pub fn bbox(&self) -> ([f64; 3], [f64; 3]) {
        bbox_of(self.positions.iter())
    }

    /// Length of the bounding-box diagonal.
    pub fn diagonal(&self) -> f64 {
        let (lo, hi) = self.bbox();
        ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2) + (hi[2] - lo[2]).powi(2)).sqrt()
    }
}

pub(crate) fn bbox_of<'a>(points: impl Iterator<Item = &'a [f64; 3]>) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

type Triples<'a, T> = (&'a [[T; 3]], &'a [[u32; 3]]);

fn flat<'a, T>(xyz: &'a [T], indices: &'a [u32]) -> Result<Triples<'a, T>> {
    if xyz.len() % 3 != 0 || indices.len() % 3 != 0 {
        return Err(Error::InvalidArgument(format!(
            "flat buffers hold 3 values per vertex and per triangle: got {} coordinates and {} indices",
            xyz.len(),
            indices.len()
        )));
    }
    // SAFETY: [T; 3] has the alignment of T and three times its size, and the
    // lengths were checked to be multiples of 3.
    let p = unsafe { std::slice::from_raw_parts(xyz.as_ptr().cast::<[T; 3]>(), xyz.len() / 3) };
    let t = unsafe {
        std::slice::from_raw_parts(indices.as_ptr().cast::<[u32; 3]>(), indices.len() / 3)
    };
    Ok((p, t))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tet() -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        (
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, 0.0, 1.0],
            ],
            vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]],
        )
    }

    #[test]
    fn cheap_checks() {
        let (p, t) = tet();
        assert!(Mesh::new(p.clone(), t.clone(), Precision::F64).is_ok());
        assert_eq!(
            Mesh::new(vec![], t.clone(), Precision::F64),
            Err(Error::EmptyMesh)
        );
        let mut bad = t.clone();
        bad[2][1] = 9;
        assert!(matches!(
            Mesh::new(p.clone(), bad, Precision::F64),
            Err(Error::IndexOutOfRange {
                triangle: 2,
                index: 9,
                ..
            })
        ));
        let mut bad = t.clone();
        bad[1] = [0, 0, 3];
        assert_eq!(
            Mesh::new(p.clone(), bad, Precision::F64),
            Err(Error::DegenerateFace { triangle: 1 })
        );
        let mut badp = p.clone();
        badp[3][1] = f64::NAN;
        assert_eq!(
            Mesh::new(badp, t.clone(), Precision::F64),
            Err(Error::NonFiniteCoordinate { vertex: 3 })
        );
        let mut extra = p.clone();
        extra.push([5.0, 5.0, 5.0]);
        assert_eq!(
            Mesh::new(extra, t, Precision::F64),
            Err(Error::UnreferencedVertex { vertex: 4 })
        );
    }

    #[test]
    fn flat_buffers_and_precision() {
        let m = Mesh::from_flat_f64(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0], &[0, 1, 2])
            .unwrap();
        assert_eq!(m.effective_precision(), Precision::F32);
        // Short decimals read like text (the fewest digits from 6 up).
        let m = Mesh::from_flat_f64(&[0.1, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0], &[0, 1, 2])
            .unwrap();
        assert_eq!(m.effective_precision(), Precision::Digits(6));
        let m = Mesh::from_flat_f64(
            &[0.1234567, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0],
            &[0, 1, 2],
        )
        .unwrap();
        assert_eq!(m.effective_precision(), Precision::Digits(7));
        // Float32 data read from 6-digit text (OpenMesh's default writer).
        let m = Mesh::from_flat_f32(
            &[0.123457, 0.0, 0.0, 1.0, 0.5, 0.0, 0.0, 1.25, -4.56789],
            &[0, 1, 2],
        )
        .unwrap();
        assert_eq!(m.effective_precision(), Precision::Digits(6));
        // 7-digit text in float32 (vcglib's default) stays f32.
        let m = Mesh::from_flat_f32(
            &[0.1234567, 0.0, 0.0, 1.0, 0.5, 0.0, 0.0, 1.25, -4.567891],
            &[0, 1, 2],
        )
        .unwrap();
        assert_eq!(m.effective_precision(), Precision::F32);
        let x = 0.1 + f64::EPSILON;
        let m =
            Mesh::from_flat_f64(&[x, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0], &[0, 1, 2]).unwrap();
        assert_eq!(m.effective_precision(), Precision::F64);
        assert!(Mesh::from_flat_f32(&[0.0; 8], &[0, 1, 2]).is_err());
    }
}
