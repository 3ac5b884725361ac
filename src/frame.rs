//! The canonical frame of a coarse edge, from the coarse mesh M1 alone, the
//! coordinates of its wavelet coefficient in that frame, its local shape
//! descriptor, and error bounds for all of them (keyed scheme).
//!
//! # Orientation from geometry, not from face winding
//! Each component of M1 gets a sign sigma from the signed volume of its coarse
//! triangles about the centroid of its even vertices: the *canonical winding* is
//! the mesh's winding times sigma. Reversing every face flips both, so the
//! canonical winding (and everything below) does not change; a mirror image
//! flips the volume but not the winding, so its frames come out mirrored and its
//! coefficients land in other cells. Where the volume is too small to be sure
//! (a flat open patch), the verifier tries both signs for the component.
//!
//! # The frame
//! Of the (one or two) coarse triangles of the edge, T* is the larger one (a
//! geometric choice, so no vertex or face order enters). e is the edge as T*
//! traverses it in canonical winding, n the canonical unit normal of T*, and
//! b = e x n. The coefficient c = p_odd - (p_a + p_b)/2 has coordinates
//! u = (c.e, c.n, c.b) / L, L the local mean length of the edge. Signed
//! coordinates in a full frame leave no symmetry: negating c, mirroring it
//! across any plane through or normal to e, or turning it about e changes u.
//! When the two triangles have the same area within the error bound, both
//! frames are candidates.
//!
//! # The descriptor
//! The angles of T* at its two ends, those of the other triangle, and the
//! signed dihedral angle between the two canonical normals: five numbers for
//! the five degrees of freedom of the shape of two triangles on an edge, so
//! every move of one of the four vertices changes some feature to first order
//! (a move out of a flat patch changes the angles only to second order, the
//! dihedral angle to first). Similarity-invariant, from even vertices only
//! (placing the coefficients never changes them; the seal moves only twins'
//! coarse vertices, before it places, see `seal/twins.rs`). The code book
//! hashes their keyed quantisation, so edges of different shape get
//! unrelated code books.

use crate::subdivision::{CoarseEdge, Decomposition};
use crate::topology::NONE;
use crate::wavelet::v3;
use glam::DVec3;

/// The vertex error, over L, at which `kappa` is evaluated (small: first order).
const KAPPA_PROBE: f64 = 1e-6;

/// Descriptor features: 5 inside, 2 on a boundary.
pub const FEATURES: usize = 5;

/// A descriptor feature beyond +-this is left out of the descriptor (see
/// [`crate::codebook::KeyedBook::desc_keys`]): the signed dihedral angle wraps
/// at +-pi (two triangles folded onto each other), where a reading could land
/// on either side; the angles never come near it.
pub const FEATURE_LIMIT: [f64; FEATURES] = [
    f64::INFINITY,
    f64::INFINITY,
    f64::INFINITY,
    f64::INFINITY,
    std::f64::consts::PI - 0.5,
];

/// One candidate frame of an edge and the coefficient in it.
#[derive(Clone, Copy, Debug)]
pub struct EdgeFrame {
    /// e, n, b.
    pub axes: [DVec3; 3],
    pub mid: DVec3,
    /// Normalisation length.
    pub l: f64,
    /// Coefficient coordinates over L.
    pub u: [f64; 3],
    /// Half-widths of the box that holds the exact coordinates.
    pub err: [f64; 3],
    /// The same half-widths for another coefficient u in this frame:
    /// `err_base + |u| err_axis[k] + |u_k| err_length` (see [`EdgeFrame::err_at`]).
    pub err_base: f64,
    pub err_axis: [f64; 3],
    pub err_length: f64,
    /// Conditioning: the largest half-width of the box, in units of L, when
    /// every vertex may be off by L (first order). Similarity-invariant, so
    /// the seal and the verifier agree on it; it scales the edge's cells.
    pub kappa: f64,
    /// The terms of `kappa` at another coefficient (see [`EdgeFrame::kappa_at`]).
    pub kappa_axis: [f64; 3],
    pub kappa_length: f64,
    /// Each descriptor feature's error bound when every vertex is off by a
    /// small relative error, over that error: its own conditioning, which
    /// sizes its own grid (see [`crate::codebook::KeyedBook::desc_keys`]).
    pub feature_cond: [f64; FEATURES],
    /// Descriptor features (angles in radians, a length ratio) and their error bounds.
    pub features: [f64; FEATURES],
    pub feature_err: [f64; FEATURES],
    pub feature_count: usize,
    /// A degenerate (needle-thin) edge: no normal, so the frame is e and the
    /// direction of c's part orthogonal to e; u = (c.e, |c_perp|, FLAT_Z).
    /// Turning c about e is not seen on such an edge (counted in reports).
    pub flat: bool,
    /// The normal conditioning of the frame's triangle: its normal's direction
    /// error over the relative vertex error (similarity-invariant). It says,
    /// with the level, whether the edge is read flat
    /// ([`crate::codebook::flat_readings`]).
    pub n_cond: f64,
    /// A frame on the triangle the seal takes at these exact positions (the
    /// strictly larger one, or the first on an exact tie). Of its readings
    /// (full and flat, in the band where both exist) the seal takes the one
    /// [`crate::codebook::flat_readings`] names at the level: the one whose
    /// cell value votes for the header.
    pub primary: bool,
}

/// The third coordinate of a flat frame (a constant away from every frame plane).
pub const FLAT_Z: f64 = 3.3;
/// A triangle whose normal direction error exceeds this many times the relative
/// vertex error has no usable normal: its edges get a flat frame.
pub const FLAT_CONDITION: f64 = 100.0;
/// Below this normal conditioning an edge is never read flat; between it and
/// [`FLAT_CONDITION`] it is read flat at the levels whose vertex error turns
/// its normal too far ([`crate::codebook::flat_readings`]).
pub const FLAT_BAND: f64 = 20.0;
/// Both frames of an edge are made within this ratio of [`FLAT_BAND`] and
/// of [`FLAT_CONDITION`]: the verifier reads both within a window about
/// either threshold that follows the level's vertex error (rounding moves a
/// conditioning by about itself times that error), up to
/// [`crate::codebook::MAX_GATE`] (less than this).
pub const FLAT_FRAMES: f64 = 1.25;

impl EdgeFrame {
    /// The position of the odd vertex whose coordinates are `u`.
    pub fn position(&self, u: [f64; 3]) -> DVec3 {
        let z = if self.flat { 0.0 } else { u[2] };
        self.mid + (self.axes[0] * u[0] + self.axes[1] * u[1] + self.axes[2] * z) * self.l
    }

    /// The half-widths of the box of coefficient `u` under this frame's vertex errors.
    pub fn err_at(&self, u: [f64; 3]) -> [f64; 3] {
        self.box_model().err_at(u)
    }

    /// The terms of [`EdgeFrame::err_at`] alone: what the seal keeps of an
    /// edge's frame at the budget (a tenth of the frame's size).
    pub fn box_model(&self) -> BoxModel {
        BoxModel {
            err: self.err,
            err_base: self.err_base,
            err_axis: self.err_axis,
            err_length: self.err_length,
            flat: self.flat,
        }
    }
}

/// A frame's box half-widths as a function of the coefficient (see
/// [`EdgeFrame::err_at`]), without the frame.
#[derive(Clone, Copy, Debug)]
pub struct BoxModel {
    /// The half-widths at the frame's own coefficient.
    pub err: [f64; 3],
    pub err_base: f64,
    pub err_axis: [f64; 3],
    pub err_length: f64,
    pub flat: bool,
}

impl BoxModel {
    /// The half-widths of the box of coefficient `u`.
    #[inline]
    pub fn err_at(&self, u: [f64; 3]) -> [f64; 3] {
        let z = if self.flat { 0.0 } else { u[2] };
        let norm = (u[0] * u[0] + u[1] * u[1] + z * z).sqrt();
        let mut e = [0.0; 3];
        for k in 0..3 {
            e[k] = if self.flat && k == 2 {
                0.0
            } else {
                self.err_base + norm * self.err_axis[k] + u[k].abs() * self.err_length
            };
        }
        e
    }
}

impl EdgeFrame {
    /// The conditioning of the coefficient `u` in this frame: the largest
    /// half-width of its box, over L, when every vertex may be off by a small
    /// relative error (first order), over that error. It grows with |u|
    /// (turning a longer coefficient moves it further), so an edge's cells
    /// follow its own coefficient instead of a reference norm, and the seal
    /// checks it again where it places u.
    pub fn kappa_at(&self, u: [f64; 3]) -> f64 {
        let z = if self.flat { 0.0 } else { u[2] };
        let norm = (u[0] * u[0] + u[1] * u[1] + z * z).sqrt();
        let axes = if self.flat { 2 } else { 3 };
        (0..axes)
            .map(|k| 2.0 + norm * self.kappa_axis[k] + u[k].abs() * self.kappa_length)
            .fold(0.0, f64::max)
    }

    /// How fast [`EdgeFrame::kappa_at`] may grow per unit of |u|.
    pub fn kappa_growth(&self) -> f64 {
        let axes = if self.flat { 2 } else { 3 };
        self.kappa_axis[..axes]
            .iter()
            .fold(0.0f64, |a, &b| a.max(b))
            + self.kappa_length
    }

    /// Coordinates of an odd-vertex position (no error bound).
    pub fn coords(&self, p: DVec3) -> [f64; 3] {
        let c = p - self.mid;
        if self.flat {
            let x = c.dot(self.axes[0]);
            return [x / self.l, (c - self.axes[0] * x).length() / self.l, FLAT_Z];
        }
        [
            c.dot(self.axes[0]) / self.l,
            c.dot(self.axes[1]) / self.l,
            c.dot(self.axes[2]) / self.l,
        ]
    }
}

/// Direction error (radians, bounded) of a vector of length `len` whose ends are off by `d`.
#[inline]
fn dir_err(len: f64, d: f64) -> f64 {
    if len > 2.0 * d {
        d / (len - d)
    } else {
        f64::INFINITY
    }
}

/// Angle at p between the rays to q and r, and its error bound.
#[inline]
fn angle_at(p: DVec3, q: DVec3, r: DVec3, dp: f64, dq: f64, dr: f64) -> (f64, f64) {
    let (x, y) = (q - p, r - p);
    let a = x.cross(y).length().atan2(x.dot(y));
    (a, angle_err(p, q, r, dp, dq, dr))
}

/// The error bound of [`angle_at`] alone (no atan2).
#[inline]
fn angle_err(p: DVec3, q: DVec3, r: DVec3, dp: f64, dq: f64, dr: f64) -> f64 {
    let (x, y) = (q - p, r - p);
    dir_err(x.length(), dp + dq) + dir_err(y.length(), dp + dr)
}

/// The local mean length: mean of the distinct coarse edges of the edge's
/// incident coarse triangles (five inside, three on a boundary), and its error.
pub fn local_length(
    pos: &[[f64; 3]],
    edge: &CoarseEdge,
    delta: &impl Fn(u32) -> f64,
) -> (f64, f64) {
    let (l, dl, _) = local_length_of(pos, edge, delta);
    (l, dl)
}

/// [`local_length`] and how many lengths it averages (3 or 5).
fn local_length_of(
    pos: &[[f64; 3]],
    edge: &CoarseEdge,
    delta: &impl Fn(u32) -> f64,
) -> (f64, f64, usize) {
    let (pa, pb) = (v3(pos[edge.a as usize]), v3(pos[edge.b as usize]));
    let (da, db) = (delta(edge.a), delta(edge.b));
    let mut lens = [0.0f64; 5];
    let mut errs = [0.0f64; 5];
    lens[0] = (pb - pa).length();
    errs[0] = da + db;
    let mut n = 1;
    for &o in edge.opp.iter().filter(|&&o| o != NONE) {
        let po = v3(pos[o as usize]);
        let dx = delta(o);
        lens[n] = (po - pa).length();
        errs[n] = dx + da;
        lens[n + 1] = (po - pb).length();
        errs[n + 1] = dx + db;
        n += 2;
    }
    // Sorted sums: the float result does not depend on which triangle came first.
    let (ls, es) = (&mut lens[..n], &mut errs[..n]);
    ls.sort_unstable_by(f64::total_cmp);
    es.sort_unstable_by(f64::total_cmp);
    (
        ls.iter().sum::<f64>() / n as f64,
        es.iter().sum::<f64>() / n as f64,
        n,
    )
}

/// Direction errors of a frame's axes built on `t` (e, n, b; a flat frame's
/// second axis is as good as e and it has no third).
fn axis_errors(t: &Tri, flat: bool) -> [f64; 3] {
    let e_err = dir_err((t.s1.0 - t.s0.0).length(), t.s0.1 + t.s1.1);
    if flat {
        [e_err, e_err, 0.0]
    } else {
        [e_err, t.n_err, e_err + t.n_err]
    }
}

struct Tri {
    /// Canonical traversal of the edge (s0 -> s1) and the opposite vertex.
    s0: (DVec3, f64),
    s1: (DVec3, f64),
    o: (DVec3, f64),
    /// Canonical unit normal and its direction error.
    n: DVec3,
    n_err: f64,
    area: f64,
    area_err: f64,
}

/// Coarse triangle `k` of `edge` under two error bounds (the copy's, and
/// the conditioning probe's): the geometry once, each bound on it (the same
/// values as two separate readings, bit for bit).
fn triangles(
    pos: &[[f64; 3]],
    edge: &CoarseEdge,
    k: usize,
    sigma: f64,
    delta: &impl Fn(u32) -> f64,
    probe: &impl Fn(u32) -> f64,
) -> (Tri, Tri) {
    let (a, b, o) = (edge.a, edge.b, edge.opp[k]);
    // Mesh winding: tris[0] traverses a -> b, tris[1] traverses b -> a.
    let (u, w) = if k == 0 { (a, b) } else { (b, a) };
    let (pu, pw, po) = (
        v3(pos[u as usize]),
        v3(pos[w as usize]),
        v3(pos[o as usize]),
    );
    let nm = (pw - pu).cross(po - pu);
    let len = nm.length();
    // Side lengths (a difference and its negation have one length).
    let (l_uw, l_uo, l_wo) = ((pw - pu).length(), (po - pu).length(), (po - pw).length());
    let one = |delta: &dyn Fn(u32) -> f64| {
        let (du, dw, d_o) = (delta(u), delta(w), delta(o));
        // The bound of |dN| over the three ways to write N = (p - b) x (q - b):
        // the largest, so that it does not depend on which corner comes first
        // (re-winding the faces changes that, and kappa must not change).
        // Corner b, then p and q: (db + dp) |q - b| + |p - b| (dq + db) + (db + dp)(dq + db).
        let bound = |db: f64, dp: f64, dq: f64, l_bq: f64, l_bp: f64| {
            (db + dp) * l_bq + l_bp * (dq + db) + (db + dp) * (dq + db)
        };
        let dn = bound(du, dw, d_o, l_uo, l_uw)
            .max(bound(dw, d_o, du, l_uw, l_wo))
            .max(bound(d_o, du, dw, l_wo, l_uo));
        let (pu, pw, po) = ((pu, du), (pw, dw), (po, d_o));
        let (s0, s1) = if sigma > 0.0 { (pu, pw) } else { (pw, pu) };
        Tri {
            s0,
            s1,
            o: po,
            n: if len > 0.0 {
                nm * (sigma / len)
            } else {
                DVec3::ZERO
            },
            n_err: dir_err(len, dn),
            area: 0.5 * len,
            area_err: 0.5 * dn,
        }
    };
    (one(delta), one(probe))
}

/// The candidate frames of `edge` in a component of sign `sigma` (+1 or -1),
/// with every vertex off its exact position by at most `delta(v)`. Pushes one
/// frame, or two when the triangles' areas tie within the error bound.
pub fn edge_frames(
    pos: &[[f64; 3]],
    edge: &CoarseEdge,
    sigma: f64,
    delta: &impl Fn(u32) -> f64,
    out: &mut Vec<EdgeFrame>,
) {
    // The lengths do not depend on the error bounds, and under the probe's
    // equal bounds every averaged error is twice the probe: the same sums
    // as three calls of `local_length`, bit for bit, from one.
    let (l, dl, n) = local_length_of(pos, edge, delta);
    let l0 = l;
    let unit = |_: u32| KAPPA_PROBE * l0;
    let probe = KAPPA_PROBE * l0;
    let unit_dl = [probe + probe; 5][..n].iter().sum::<f64>() / n as f64;
    let (t0, u0) = triangles(pos, edge, 0, sigma, delta, &unit);
    let (t1, u1) =
        match (edge.tris[1] != NONE).then(|| triangles(pos, edge, 1, sigma, delta, &unit)) {
            Some((t, u)) => (Some(t), Some(u)),
            None => (None, None),
        };
    let (pa, pb) = (v3(pos[edge.a as usize]), v3(pos[edge.b as usize]));
    let mid = (pa + pb) * 0.5;
    let c = v3(pos[edge.odd as usize]) - mid;
    let dc = delta(edge.odd) + 0.5 * (delta(edge.a) + delta(edge.b));
    let box_err =
        |main: &Tri, dc: f64, l: f64, dl: f64, axes: &[DVec3; 3], flat: bool| -> [f64; 3] {
            let axis_err = axis_errors(main, flat);
            let l_lo = l - dl;
            let mut err = [0.0; 3];
            for k in 0..3 {
                let (cl, x) = (c.length(), c.dot(axes[k]).abs());
                err[k] = if flat && k == 2 {
                    0.0
                } else if l_lo > 0.0 && axis_err[k].is_finite() {
                    (dc + cl * axis_err[k].min(2.0) + x * dl / l) / l_lo
                } else {
                    f64::INFINITY
                };
            }
            err
        };
    let push = |main: &Tri,
                other: Option<(&Tri, &Tri)>,
                main_u: &Tri,
                flat: bool,
                out: &mut Vec<EdgeFrame>| {
        let ev = main.s1.0 - main.s0.0;
        let elen = ev.length();
        let e = if elen > 0.0 { ev / elen } else { DVec3::ZERO };
        let axes = if flat {
            let perp = c - e * c.dot(e);
            let n = if perp.length() > 1e-12 * l {
                perp.normalize()
            } else {
                e.any_orthonormal_vector()
            };
            [e, n, e.cross(n)]
        } else {
            [e, main.n, e.cross(main.n)]
        };
        let err = box_err(main, dc, l, dl, &axes, flat);
        let (err_base, err_axis, err_length) = {
            let ae = axis_errors(main, flat);
            let l_lo = l - dl;
            if l_lo > 0.0 {
                (dc / l_lo, ae.map(|a| a.min(2.0) * l / l_lo), dl / l_lo)
            } else {
                (f64::INFINITY, [f64::INFINITY; 3], f64::INFINITY)
            }
        };
        // kappa's terms: `box_err` of the unit-probe triangle (every vertex
        // off by KAPPA_PROBE L), over the probe.
        let (kappa_axis, kappa_length) = {
            let ae = axis_errors(main_u, flat);
            (
                ae.map(|a| {
                    if a.is_finite() {
                        a.min(2.0) / KAPPA_PROBE
                    } else {
                        f64::INFINITY
                    }
                }),
                unit_dl / (l0 * KAPPA_PROBE),
            )
        };
        let u = if flat {
            let x = c.dot(e);
            [x / l, (c - e * x).length() / l, FLAT_Z]
        } else {
            [c.dot(axes[0]) / l, c.dot(axes[1]) / l, c.dot(axes[2]) / l]
        };
        let mut features = [0.0; FEATURES];
        let mut feature_err = [0.0; FEATURES];
        let (f0, e0) = angle_at(
            main.s0.0, main.s1.0, main.o.0, main.s0.1, main.s1.1, main.o.1,
        );
        let (f1, e1) = angle_at(
            main.s1.0, main.s0.0, main.o.0, main.s1.1, main.s0.1, main.o.1,
        );
        features[0] = f0;
        features[1] = f1;
        feature_err[0] = e0;
        feature_err[1] = e1;
        let mut count = 2;
        // The features' conditioning: their error bounds when every vertex
        // is off by the probe, over the probe (similarity-invariant).
        let mut feature_cond = [0.0; FEATURES];
        let (s0, s1, o) = (main_u.s0, main_u.s1, main_u.o);
        feature_cond[0] = angle_err(s0.0, s1.0, o.0, s0.1, s1.1, o.1) / KAPPA_PROBE;
        feature_cond[1] = angle_err(s1.0, s0.0, o.0, s1.1, s0.1, o.1) / KAPPA_PROBE;
        if let Some((_, tu)) = other {
            let (s0, s1, o) = (tu.s0, tu.s1, tu.o);
            feature_cond[2] = angle_err(s1.0, s0.0, o.0, s1.1, s0.1, o.1) / KAPPA_PROBE;
            feature_cond[3] = angle_err(s0.0, s1.0, o.0, s0.1, s1.1, o.1) / KAPPA_PROBE;
            feature_cond[4] = (main_u.n_err + tu.n_err) / KAPPA_PROBE;
        }
        if let Some((t, _)) = other {
            // The other triangle traverses the edge the other way: its s1 is main's s0.
            let (f2, e2) = angle_at(t.s1.0, t.s0.0, t.o.0, t.s1.1, t.s0.1, t.o.1);
            let (f3, e3) = angle_at(t.s0.0, t.s1.0, t.o.0, t.s0.1, t.s1.1, t.o.1);
            features[2] = f2;
            features[3] = f3;
            feature_err[2] = e2;
            feature_err[3] = e3;
            // Signed dihedral: the turn from main's normal to the other's about e.
            let turn = main.n.cross(t.n).dot(e).atan2(main.n.dot(t.n));
            features[4] = turn;
            feature_err[4] = main.n_err + t.n_err;
            count = 5;
        }
        out.push(EdgeFrame {
            axes,
            mid,
            l,
            u,
            err,
            err_base,
            err_axis,
            err_length,
            kappa: 0.0,
            kappa_axis,
            kappa_length,
            feature_cond,
            features,
            feature_err,
            feature_count: count,
            flat,
            n_cond: main_u.n_err / KAPPA_PROBE,
            primary: false,
        });
    };
    // Flat when the normal of the frame's triangle is ill-conditioned (its
    // direction error over the relative vertex error); both readings near the
    // threshold and in the band where the level decides.
    let flats_of = |u: &Tri| -> &'static [bool] {
        let cond = u.n_err / KAPPA_PROBE;
        if cond > FLAT_CONDITION * FLAT_FRAMES {
            &[true]
        } else if cond < FLAT_BAND / FLAT_FRAMES {
            &[false]
        } else {
            &[false, true]
        }
    };
    let first = out.len();
    // Which main triangle the seal (no tolerance) takes.
    let main_is_t0 = t1.as_ref().map_or(true, |t1| t0.area >= t1.area);
    // At most two main triangles times two readings.
    let mut primary_of = PrimaryOf([false; 4], 0);
    match (&t1, &u1) {
        (Some(t1), Some(u1)) => {
            let tie = (t0.area - t1.area).abs() <= t0.area_err + t1.area_err;
            if tie || t0.area > t1.area {
                let flats = flats_of(&u0);
                for &flat in flats {
                    push(&t0, Some((t1, u1)), &u0, flat, out);
                    primary_of.push(main_is_t0);
                }
            }
            if tie || t1.area > t0.area {
                let flats = flats_of(u1);
                for &flat in flats {
                    push(t1, Some((&t0, &u0)), u1, flat, out);
                    primary_of.push(!main_is_t0);
                }
            }
        }
        _ => {
            let flats = flats_of(&u0);
            for &flat in flats {
                push(&t0, None, &u0, flat, out);
                primary_of.push(true);
            }
        }
    }
    for (f, &p) in out[first..].iter_mut().zip(&primary_of.0[..primary_of.1]) {
        f.primary = p;
        f.kappa = f.kappa_at(f.u);
    }
}

/// Whether an edge is read in two frames whatever the level: on two coarse
/// triangles of equal area within the error bound. (Where its normal's
/// conditioning sits near a flat threshold, the level decides:
/// [`crate::codebook::flat_readings`].)
pub fn read_twice(frames: &[EdgeFrame]) -> bool {
    frames.iter().any(|f| !f.primary)
}

/// Which of an edge's frames is the seal's reading, in push order (no heap).
struct PrimaryOf([bool; 4], usize);

impl PrimaryOf {
    fn push(&mut self, p: bool) {
        self.0[self.1] = p;
        self.1 += 1;
    }
}

/// Each component's scale (indexed like `orientations`'s components) and its
/// window, from one pass over the coarse edge lengths.
///
/// The scale is the interquartile mean of the component's coarse edge
/// lengths, a statistic of the whole component that one vertex moves by
/// little. The sum is exact (fixed point), so the value does not depend on
/// the order of the edges: a reordered copy reads the same scale bit for bit.
///
/// The window says how far a local edit may move the scale, relative: the
/// verifier reads every edge's scale steps within it, so that an edit here
/// does not change how edges elsewhere are judged. Changing k of a
/// component's lengths (a vertex spike changes a few, [`EDIT_RANKS`] bounds
/// them, damaged vertices add to it) moves each order statistic l_(r) to
/// somewhere in [l_(r-k), l_(r+k)], so the mean of ranks lo..hi moves by at
/// most 2k (l_(hi-1+k) - l_(lo-k)) / (hi - lo): a bound that shrinks with the
/// component's size whatever the distribution (a median's moves by k ranks
/// jump across a gap between the length clusters of a regular mesh: the old
/// median's window was 4.5% on a 164K-vertex icosphere). Floored at
/// `scale_window(usize::MAX)` (rounding), capped at `scale_window(1)` (0.5
/// where the decomposition is damaged), and capped where the component is
/// too small for the bound.
///
/// Also each component's *base* window: the window of the same lengths read
/// as undamaged (k = [`EDIT_RANKS`], capped at `scale_window(1)`), the one
/// the seal saw. The verifier asks for a strong cell
/// ([`crate::codebook::EdgeBook::strong`]) where that window reads two scale
/// steps. The steps that damage alone adds (the window beyond the base one)
/// are read too, but a valid cell there makes an edge undecidable, never
/// valid: each is one more code book a forger who damages the mesh could try,
/// and an untouched edge whose scale the damage moved across a step is
/// neither proven changed nor proven intact.
pub fn component_scales(
    pos: &[[f64; 3]],
    dec: &Decomposition,
    tri_comp: &[u32],
    count: usize,
) -> ComponentScales {
    let damaged: usize = dec.damage.iter().map(|d| d.vertices.len()).sum();
    let k = EDIT_RANKS + damaged;
    let floor = crate::codebook::scale_window(usize::MAX);
    let cap = if damaged > 0 {
        0.5
    } else {
        crate::codebook::scale_window(1)
    };
    let mut lens: Vec<Vec<f64>> = vec![Vec::new(); count];
    for e in &dec.edges {
        let l = (v3(pos[e.a as usize]) - v3(pos[e.b as usize])).length();
        lens[tri_comp[e.tris[0] as usize] as usize].push(l);
    }
    let undamaged_cap = crate::codebook::scale_window(1);
    let mut out = ComponentScales {
        lambda: Vec::with_capacity(count),
        window: Vec::with_capacity(count),
        base_window: Vec::with_capacity(count),
    };
    for mut l in lens {
        let scale = interquartile_mean(&mut l);
        let window = window_of(&mut l, scale, k).clamp(floor, cap);
        let base = if damaged > 0 {
            window_of(&mut l, scale, EDIT_RANKS).clamp(floor, undamaged_cap)
        } else {
            window
        };
        out.lambda.push(scale);
        out.window.push(window);
        out.base_window.push(base);
    }
    out
}

/// Per component: its scale, its window, and its base window
/// ([`component_scales`]).
pub struct ComponentScales {
    pub lambda: Vec<f64>,
    pub window: Vec<f64>,
    pub base_window: Vec<f64>,
}

/// Lengths a local edit may change, for [`component_scales`]'s window.
pub const EDIT_RANKS: usize = 30;

/// The ranks lo..hi of the middle half of n sorted values (at least one).
fn quartile_ranks(n: usize) -> (usize, usize) {
    let lo = n / 4;
    (lo, (n - lo).max(lo + 1))
}

/// The interquartile mean of `l` (reordered), exact; 1 for no lengths.
fn interquartile_mean(l: &mut [f64]) -> f64 {
    if l.is_empty() {
        return 1.0;
    }
    let (lo, hi) = quartile_ranks(l.len());
    // Partition: ranks below lo, then lo..hi, then the rest.
    l.select_nth_unstable_by(lo, f64::total_cmp);
    let mid = &mut l[lo..];
    if hi - lo < mid.len() {
        mid.select_nth_unstable_by(hi - lo, f64::total_cmp);
    }
    let mid = &l[lo..hi];
    let unit = mid.iter().copied().fold(0.0f64, f64::max);
    if !(unit > 0.0 && unit.is_finite()) {
        return if unit.is_finite() { 1.0 } else { unit };
    }
    // Each length in units of 2^-52 of the largest: exact in i64, the sum
    // exact in i128 (up to 2^64 values).
    const ONE: f64 = 4_503_599_627_370_496.0; // 2^52
    let sum: i128 = mid.iter().map(|&x| (x / unit * ONE).round() as i128).sum();
    let mean = sum as f64 / ONE / (hi - lo) as f64 * unit;
    if mean > 0.0 {
        mean
    } else {
        1.0
    }
}

/// The relative bound on how far changing `k` of the lengths `l` (reordered)
/// moves their interquartile mean `scale`; infinite where there are too few.
fn window_of(l: &mut [f64], scale: f64, k: usize) -> f64 {
    let n = l.len();
    let (lo, hi) = quartile_ranks(n);
    if scale <= 0.0 || lo < k || hi + k > n {
        return f64::INFINITY;
    }
    let top = *l.select_nth_unstable_by(hi - 1 + k, f64::total_cmp).1;
    let bottom = *l[..hi - 1 + k]
        .select_nth_unstable_by(lo - k, f64::total_cmp)
        .1;
    2.0 * k as f64 * (top - bottom) / (hi - lo) as f64 / scale
}

/// Sign of each coarse-triangle component: +1, -1, or 0 where the signed volume
/// cannot be told from zero under the error bound. Also returns the component of
/// each coarse triangle.
pub fn orientations(
    pos: &[[f64; 3]],
    dec: &Decomposition,
    delta: &(impl Fn(u32) -> f64 + Sync),
) -> (Vec<u32>, Vec<i8>) {
    orientations_threads(pos, dec, delta, 1)
}

/// [`orientations`] on up to `threads` threads, bit for bit: the threads
/// compute each triangle's terms, and the sums are taken in triangle order
/// on the calling thread as before (at a million vertices the terms were
/// about 22 of its 37 ms, then the longest serial step of a verify).
pub fn orientations_threads(
    pos: &[[f64; 3]],
    dec: &Decomposition,
    delta: &(impl Fn(u32) -> f64 + Sync),
    threads: usize,
) -> (Vec<u32>, Vec<i8>) {
    let nt = dec.coarse_triangles.len();
    // Components of coarse triangles through shared coarse edges (union-find).
    let mut parent: Vec<u32> = (0..nt as u32).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            let q = p[x as usize];
            p[x as usize] = p[q as usize];
            x = q;
        }
        x
    }
    for e in &dec.edges {
        if e.tris[1] != NONE {
            let (x, y) = (find(&mut parent, e.tris[0]), find(&mut parent, e.tris[1]));
            if x != y {
                parent[x.max(y) as usize] = x.min(y);
            }
        }
    }
    let mut comp = vec![0u32; nt];
    let mut index = vec![u32::MAX; nt];
    let mut count = 0u32;
    for t in 0..nt {
        let r = find(&mut parent, t as u32) as usize;
        if index[r] == u32::MAX {
            index[r] = count;
            count += 1;
        }
        comp[t] = index[r];
    }
    let k = count as usize;
    // Centroid of each component's corners (each corner once per triangle: a
    // weighted centroid, still translation- and rotation-covariant).
    let mut g = vec![DVec3::ZERO; k];
    let mut w = vec![0.0f64; k];
    let mut dg = vec![0.0f64; k];
    for (t, tri) in dec.coarse_triangles.iter().enumerate() {
        for &v in tri {
            g[comp[t] as usize] += v3(pos[v as usize]);
            dg[comp[t] as usize] = dg[comp[t] as usize].max(delta(v));
        }
        w[comp[t] as usize] += 3.0;
    }
    for c in 0..k {
        g[c] /= w[c];
    }
    // Each triangle's signed volume about its component's centroid, and
    // that volume's error bound.
    let terms = |t: usize| -> (f64, f64) {
        let c = comp[t] as usize;
        let tri = dec.coarse_triangles[t];
        let [a, b, d] = tri.map(|v| v3(pos[v as usize]) - g[c]);
        let [da, db, dd] = tri.map(|v| delta(v) + dg[c]);
        let (la, lb, ld) = (a.length(), b.length(), d.length());
        let bound = da * lb * ld
            + db * la * ld
            + dd * la * lb
            + (da * db * ld + da * dd * lb + db * dd * la)
            + da * db * dd;
        (a.dot(b.cross(d)), bound)
    };
    let parts = crate::parallel::map_ranges(nt, threads, |r| r.map(terms).collect::<Vec<_>>());
    let mut vol = vec![0.0f64; k];
    let mut bound = vec![0.0f64; k];
    for (t, (v, b)) in parts.into_iter().flatten().enumerate() {
        let c = comp[t] as usize;
        vol[c] += v;
        bound[c] += b;
    }
    let sign = (0..k)
        .map(|c| {
            // A factor 2 for the summation's own rounding.
            if vol[c].abs() <= 2.0 * bound[c] + 1e-12 * bound[c].max(f64::MIN_POSITIVE) {
                0
            } else if vol[c] > 0.0 {
                1
            } else {
                -1
            }
        })
        .collect();
    (comp, sign)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The triangle as it was read before `triangles` shared its geometry
    /// between the two bounds.
    fn triangle_as_was(
        pos: &[[f64; 3]],
        edge: &CoarseEdge,
        k: usize,
        sigma: f64,
        delta: &impl Fn(u32) -> f64,
    ) -> Tri {
        let (a, b, o) = (edge.a, edge.b, edge.opp[k]);
        let (u, w) = if k == 0 { (a, b) } else { (b, a) };
        let pu = (v3(pos[u as usize]), delta(u));
        let pw = (v3(pos[w as usize]), delta(w));
        let po = (v3(pos[o as usize]), delta(o));
        let nm = (pw.0 - pu.0).cross(po.0 - pu.0);
        let len = nm.length();
        let bound = |b: (DVec3, f64), p: (DVec3, f64), q: (DVec3, f64)| {
            (b.1 + p.1) * (q.0 - b.0).length()
                + (p.0 - b.0).length() * (q.1 + b.1)
                + (b.1 + p.1) * (q.1 + b.1)
        };
        let dn = bound(pu, pw, po)
            .max(bound(pw, po, pu))
            .max(bound(po, pu, pw));
        let (s0, s1) = if sigma > 0.0 { (pu, pw) } else { (pw, pu) };
        Tri {
            s0,
            s1,
            o: po,
            n: if len > 0.0 {
                nm * (sigma / len)
            } else {
                DVec3::ZERO
            },
            n_err: dir_err(len, dn),
            area: 0.5 * len,
            area_err: 0.5 * dn,
        }
    }

    fn bits(t: &Tri) -> Vec<u64> {
        let v = |x: DVec3| [x.x, x.y, x.z];
        let mut out: Vec<f64> = Vec::new();
        for p in [t.s0, t.s1, t.o] {
            out.extend(v(p.0));
            out.push(p.1);
        }
        out.extend(v(t.n));
        out.extend([t.n_err, t.area, t.area_err]);
        out.iter().map(|x| x.to_bits()).collect()
    }

    /// `triangles` reads each coarse triangle's geometry once for both
    /// bounds: the same triangles as two readings, bit for bit.
    #[test]
    fn one_geometry_gives_both_bounds_bit_for_bit() {
        let mesh = crate::shapes::icosphere(3, 0.05, 7);
        let dec = crate::decompose(&mesh).unwrap();
        let pos = mesh.positions();
        let delta = |v: u32| 1e-7 * (1.0 + v as f64 % 7.0);
        let probe = |v: u32| 1e-3 * (2.0 + v as f64 % 3.0);
        for e in &dec.edges {
            for k in 0..2 {
                if e.tris[k] == NONE {
                    continue;
                }
                for sigma in [1.0, -1.0] {
                    let (t, u) = triangles(pos, e, k, sigma, &delta, &probe);
                    assert_eq!(bits(&t), bits(&triangle_as_was(pos, e, k, sigma, &delta)));
                    assert_eq!(bits(&u), bits(&triangle_as_was(pos, e, k, sigma, &probe)));
                }
            }
        }
    }

    /// `edge_frames` reads one `local_length` for three: the lengths do not
    /// depend on the bounds, and equal bounds average to themselves.
    #[test]
    fn one_local_length_gives_the_three_it_replaces() {
        let mesh = crate::shapes::icosphere(3, 0.05, 7);
        let dec = crate::decompose(&mesh).unwrap();
        let pos = mesh.positions();
        let delta = |v: u32| 1e-7 * (1.0 + v as f64 % 7.0);
        for e in &dec.edges {
            let (l, _, n) = local_length_of(pos, e, &delta);
            assert_eq!(l.to_bits(), local_length(pos, e, &|_| 0.0).0.to_bits());
            let probe = KAPPA_PROBE * l;
            let unit_dl = [probe + probe; 5][..n].iter().sum::<f64>() / n as f64;
            assert_eq!(
                unit_dl.to_bits(),
                local_length(pos, e, &|_| probe).1.to_bits()
            );
        }
    }
}
