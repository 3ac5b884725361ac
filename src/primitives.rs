//! The similarity-invariant primitives of a coarse edge and their error bounds.
//!
//! * theta: acute angle between c_i and the line of e_i, in [0, pi/2].
//! * r: |c_i| / L_i, L_i from [`Normalization`].
//! * gr: |e_i| over the summed lengths of the medians through e_i's midpoint in
//!   its incident coarse triangles (M1 only, so sealing never changes it).
//! * phi (three-primitive mode): unsigned angle in [0, pi] between the part of
//!   c_i orthogonal to e_i and the mean of the incident coarse triangles'
//!   winding-oriented unit normals (also orthogonalised). Skipped where that
//!   mean is short (a fold) or c_i is nearly parallel to e_i.
//!
//! Every quantity comes with an interval that holds the value of the *exact*
//! positions when each vertex may be off by `delta(v)` (precision-aware
//! verification); with delta = 0 the intervals collapse to the values.

use crate::params::{Normalization, Params};
use crate::subdivision::{CoarseEdge, Decomposition};
use crate::topology::NONE;
use crate::wavelet::{predict, v3};
use glam::DVec3;

/// phi is used only where the orthogonalised normal mean is at least this long.
pub const PHI_MIN_NORMAL: f64 = 0.5;
/// phi is used only where each incident triangle's normal direction is known
/// within this angle (radians) under the tolerance.
pub const PHI_MAX_NORMAL_ERROR: f64 = 0.1;

/// What sealing never changes: the edge's frame from even vertices.
#[derive(Clone, Copy, Debug)]
pub struct EdgeFrame {
    pub mid: DVec3,
    pub e: DVec3,
    pub len_e: f64,
    /// Normalisation length L.
    pub l: f64,
    pub gr: f64,
    /// Sum of incident coarse unit normals, orthogonalised to e (zero if undefined).
    pub n_perp: DVec3,
    /// Whether phi is usable by the normals (strict, or robustly under the tolerance).
    pub normals_ok: bool,
    /// Error bounds (0 when strict).
    pub d_mid: f64,
    pub d_e: f64,
    pub d_l: f64,
    pub d_ndir: f64,
    pub gr_lo: f64,
    pub gr_hi: f64,
}

/// Measured primitives of one edge, with intervals.
#[derive(Clone, Copy, Debug)]
pub struct Measure {
    pub theta: f64,
    pub theta_lo: f64,
    pub theta_hi: f64,
    pub r: f64,
    pub r_lo: f64,
    pub r_hi: f64,
    /// phi, if phi is usable for this edge (strict or robustly).
    pub phi: Option<(f64, f64, f64)>,
    /// Strict usability of phi (what a seal at this placement would decide).
    pub phi_strict: bool,
}

#[inline]
fn unit_normal(a: DVec3, b: DVec3, x: DVec3) -> (DVec3, f64) {
    let n = (b - a).cross(x - a);
    let len = n.length();
    (if len > 0.0 { n / len } else { DVec3::ZERO }, len)
}

/// The normalisation length L of a coarse edge and its error bound under the
/// per-vertex error `delta` (even vertices only: sealing never changes it).
pub fn normalization_length(
    pos: &[[f64; 3]],
    edge: &CoarseEdge,
    params: &Params,
    delta: &impl Fn(u32) -> f64,
) -> (f64, f64) {
    let (pa, pb) = (v3(pos[edge.a as usize]), v3(pos[edge.b as usize]));
    let (da, db) = (delta(edge.a), delta(edge.b));
    let len_e = (pb - pa).length();
    let d_e = da + db;
    match params.normalization {
        Normalization::EdgeLength => (len_e, d_e),
        Normalization::LocalMean => crate::frame::local_length(pos, edge, delta),
    }
}

/// Frame of coarse edge `edge` under per-vertex position error `delta`.
pub fn frame(
    pos: &[[f64; 3]],
    edge: &CoarseEdge,
    params: &Params,
    want_phi: bool,
    delta: &impl Fn(u32) -> f64,
) -> EdgeFrame {
    let (pa, pb) = (v3(pos[edge.a as usize]), v3(pos[edge.b as usize]));
    let (da, db) = (delta(edge.a), delta(edge.b));
    let mid = predict(pa, pb);
    let e = pb - pa;
    let len_e = e.length();
    let d_mid = 0.5 * (da + db);
    let d_e = da + db;

    // Opposite vertices. Every sum below is either of two terms or over sorted
    // values, so the floats do not depend on which triangle came first.
    let mut opp_buf = [(0u32, DVec3::ZERO); 2];
    let mut n_opp = 0;
    for &o in &edge.opp {
        if o != NONE {
            opp_buf[n_opp] = (o, v3(pos[o as usize]));
            n_opp += 1;
        }
    }
    let opp = &opp_buf[..n_opp];

    let (l, d_l) = normalization_length(pos, edge, params, delta);

    // gr = |e| / sum of median lengths.
    let mut medians = [0.0f64; 2];
    let mut d_s = 0.0;
    for (i, &(o, po)) in opp.iter().enumerate() {
        medians[i] = (po - mid).length();
        d_s += delta(o) + d_mid;
    }
    let s = if opp.len() == 2 {
        medians[0].min(medians[1]) + medians[0].max(medians[1])
    } else {
        medians[0]
    };
    let (gr, gr_lo, gr_hi) = if s > 0.0 {
        let gr = len_e / s;
        let lo = (len_e - d_e).max(0.0) / (s + d_s);
        let hi = if s > d_s {
            (len_e + d_e) / (s - d_s)
        } else {
            f64::INFINITY
        };
        (gr, lo.min(gr), hi.max(gr))
    } else {
        (
            f64::INFINITY,
            (len_e - d_e).max(0.0) / d_s.max(f64::MIN_POSITIVE),
            f64::INFINITY,
        )
    };

    // Normals (phi and the seal's fallback plane).
    let mut nsum = DVec3::ZERO;
    let mut angle_err = [0.0f64; 2];
    let mut degenerate = false;
    let ehat = if len_e > 0.0 { e / len_e } else { DVec3::ZERO };
    let d_ehat = if len_e > d_e {
        (d_e / len_e).min(1.0).asin()
    } else {
        std::f64::consts::PI
    };
    for (k, &tri) in edge.tris.iter().enumerate() {
        if tri == NONE {
            continue;
        }
        // Winding: tris[0] traverses a -> b, tris[1] traverses b -> a.
        let (u, w) = if k == 0 { (pa, pb) } else { (pb, pa) };
        let (du, dw) = if k == 0 { (da, db) } else { (db, da) };
        let (o, po) = (edge.opp[k], v3(pos[edge.opp[k] as usize]));
        let (n, len) = unit_normal(u, w, po);
        if len == 0.0 {
            degenerate = true;
        }
        let dx = delta(o);
        let dn =
            (w - u).length() * (dx + du) + (po - u).length() * (du + dw) + (du + dw) * (dx + du);
        angle_err[k] = if len > dn {
            (dn / len).min(1.0).asin()
        } else {
            std::f64::consts::PI
        };
        nsum += n;
    }
    let n_perp = nsum - ehat * nsum.dot(ehat);
    let np_len = n_perp.length();
    let d_ndir = if np_len > 0.0 {
        (angle_err[0] + angle_err[1]) / np_len + 2.0 * d_ehat
    } else {
        std::f64::consts::PI
    };
    let np_lower = np_len - (angle_err[0] + angle_err[1]) - 2.0 * d_ehat * nsum.length();
    let normals_ok = want_phi
        && !degenerate
        && np_lower >= PHI_MIN_NORMAL
        && angle_err[0] <= PHI_MAX_NORMAL_ERROR
        && angle_err[1] <= PHI_MAX_NORMAL_ERROR;

    EdgeFrame {
        mid,
        e,
        len_e,
        l,
        gr,
        n_perp,
        normals_ok,
        d_mid,
        d_e,
        d_l,
        d_ndir,
        gr_lo,
        gr_hi,
    }
}

/// Acute angle between c and the line of e, in [0, pi/2].
#[inline]
pub fn acute_angle(c: DVec3, e: DVec3) -> f64 {
    c.cross(e).length().atan2(c.dot(e).abs())
}

/// Measure the primitives of coefficient `c` (odd vertex error `d_odd`) in `f`.
pub fn measure(c: DVec3, d_odd: f64, f: &EdgeFrame, params: &Params) -> Measure {
    use std::f64::consts::{FRAC_PI_2, PI};
    let d_c = d_odd + f.d_mid;
    let len_c = c.length();
    let theta = acute_angle(c, f.e);
    let t_c = if len_c > d_c {
        (d_c / len_c).asin()
    } else {
        FRAC_PI_2
    };
    let t_e = if f.len_e > f.d_e {
        (f.d_e / f.len_e).asin()
    } else {
        FRAC_PI_2
    };
    let t = t_c + t_e;
    let r = len_c / f.l;
    let r_lo = (len_c - d_c).max(0.0) / (f.l + f.d_l);
    let r_hi = if f.l > f.d_l {
        (len_c + d_c) / (f.l - f.d_l)
    } else {
        f64::INFINITY
    };

    let mut phi = None;
    let mut phi_strict = false;
    if f.normals_ok {
        let ehat = f.e / f.len_e;
        let c_perp = c - ehat * c.dot(ehat);
        let cp = c_perp.length();
        let kappa = phi_min_ratio(params) * f.l;
        phi_strict = cp >= kappa;
        // Tilting e by t_e moves the projection of c off it by up to 2 |c| t_e.
        let d_cp = d_c + 2.0 * len_c * t_e;
        if cp - d_cp >= kappa * (1.0 + f.d_l / f.l.max(f64::MIN_POSITIVE)) + 0.0 {
            let value = c_perp.cross(f.n_perp).length().atan2(c_perp.dot(f.n_perp));
            let tp = if cp > d_cp {
                (d_cp / cp).min(1.0).asin()
            } else {
                PI
            } + f.d_ndir;
            phi = Some((value, (value - tp).max(0.0), (value + tp).min(PI)));
        }
    }
    Measure {
        theta,
        theta_lo: (theta - t).max(0.0),
        theta_hi: (theta + t).min(FRAC_PI_2),
        r,
        r_lo: r_lo.min(r),
        r_hi: r_hi.max(r),
        phi,
        phi_strict,
    }
}

/// phi needs |c_perp| >= this ratio times L.
pub fn phi_min_ratio(params: &Params) -> f64 {
    params.r_floor.max(1e-3)
}

/// Frames of every edge of a decomposition.
pub fn frames(
    pos: &[[f64; 3]],
    dec: &Decomposition,
    params: &Params,
    want_phi: bool,
    delta: &impl Fn(u32) -> f64,
) -> Vec<EdgeFrame> {
    dec.edges
        .iter()
        .map(|e| frame(pos, e, params, want_phi, delta))
        .collect()
}

/// Bin of the dither tables for a gr value (clamped to the end bins).
#[inline]
pub fn bin_of(gr: f64, params: &Params) -> usize {
    let t = (gr - params.gr_min) / (params.gr_max - params.gr_min);
    let b = (t * params.bins as f64).floor();
    if b.is_nan() || b < 0.0 {
        0
    } else if b >= params.bins as f64 {
        params.bins as usize - 1
    } else {
        b as usize
    }
}
