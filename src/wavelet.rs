//! Lazy wavelet with midpoint prediction: c_i = p_o - (p_a + p_b) / 2 for the odd
//! vertex o of coarse edge e_i = (a, b), and its exact inverse.

use crate::subdivision::Decomposition;
use glam::DVec3;

#[inline]
pub(crate) fn v3(p: [f64; 3]) -> DVec3 {
    DVec3::from_array(p)
}

/// Midpoint prediction of an odd vertex from its coarse edge.
#[inline]
pub fn predict(pa: DVec3, pb: DVec3) -> DVec3 {
    (pa + pb) * 0.5
}

/// Analysis: one coefficient per coarse edge (same order as `dec.edges`).
pub fn analyze(positions: &[[f64; 3]], dec: &Decomposition) -> Vec<[f64; 3]> {
    dec.edges
        .iter()
        .map(|e| {
            let m = predict(v3(positions[e.a as usize]), v3(positions[e.b as usize]));
            (v3(positions[e.odd as usize]) - m).to_array()
        })
        .collect()
}

/// Synthesis: rebuild the odd vertices from the even ones and the coefficients.
/// Even vertices are copied; odd vertices become prediction + coefficient.
pub fn synthesize(
    positions: &[[f64; 3]],
    dec: &Decomposition,
    coeffs: &[[f64; 3]],
) -> Vec<[f64; 3]> {
    let mut out = positions.to_vec();
    for (e, c) in dec.edges.iter().zip(coeffs) {
        let m = predict(v3(positions[e.a as usize]), v3(positions[e.b as usize]));
        out[e.odd as usize] = (m + v3(*c)).to_array();
    }
    out
}
