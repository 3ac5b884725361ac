//! Paper scheme embedding: theta first (its nearest code word fixes the symbol s_i), then r
//! (and phi) constrained to s_i. The coefficient c_i is rotated about the
//! midpoint of e_i in the plane of (c_i, e_i) and rescaled; only odd vertices
//! move. Each new position is rounded to the target precision and decoded again
//! exactly as [`crate::verify`] would; an edge that fails gets another placement
//! (exact code word, a neighbouring code word, a neighbouring grid point).

use super::{displacement, grid_neighbours, round3, stored_input};
use crate::codebook::{lattices, EdgeLattices, R_MAX};
use crate::error::{Error, Result};
use crate::keys::{DerivedKeys, KeySet};
use crate::mesh::Mesh;
use crate::params::{Params, Precision, Primitives, Scheme};
use crate::primitives::{acute_angle, bin_of, frame, measure, EdgeFrame};
use crate::progress::Tracker;
use crate::quantizer::compensate;
use crate::report::{SealStats, Steps};
use crate::subdivision::decompose_parts_threads;
use crate::topology::Topology;
use crate::wavelet::v3;
use glam::DVec3;

/// Largest r the seal targets, safely below the verifier's [`R_MAX`].
const R_CAP: f64 = 0.9 * R_MAX;

/// A decoded value must sit at least this fraction of half a cell inside its cell.
const SEAL_MARGIN: f64 = 0.02;

/// Seal `mesh` in place with the paper's code book (parameters already checked).
pub(super) fn seal(
    mesh: &mut Mesh,
    keys: &KeySet,
    params: &Params,
    tracker: &mut Tracker,
) -> Result<SealStats> {
    let target = params.target_precision;
    let input = mesh.positions();
    let pos = stored_input(mesh, target)?;
    let tris = mesh.triangles();
    tracker.phase(0.0, 0.1)?;
    let threads = crate::parallel::thread_count(params.threads);
    let topo = Topology::build_threads(pos.len(), tris, threads)?;
    tracker.phase(0.1, 0.25)?;
    let dec = decompose_parts_threads(&pos, tris, &topo, threads)?;
    tracker.phase(0.25, 0.3)?;
    let derived = keys.derive(params);
    let want_phi = params.primitives == Primitives::Three;
    let step_level = if params.step_levels > 1 {
        choose_level(&pos, &dec, params)
    } else {
        0
    };
    let params = &params.level(step_level);

    let place = |edge: &crate::CoarseEdge| {
        let f = frame(&pos, edge, params, want_phi, &|_| 0.0);
        let c = v3(pos[edge.odd as usize]) - f.mid;
        place_edge(c, &f, &derived, params).ok_or_else(|| {
            Error::SealFailed(format!(
                "no placement of odd vertex {} (coarse edge {}-{}) decodes after rounding to {:?}: \
                 the coordinates are too large for the edge length at this precision",
                edge.odd, edge.a, edge.b, target
            ))
        })
    };
    tracker.phase(0.3, 1.0)?;
    let placed = crate::parallel::map_tracked(
        &dec.edges,
        crate::parallel::thread_count(params.threads),
        place,
        tracker,
    )?;
    let mut out = pos.clone();
    let mut resealed = 0;
    let mut with_phi = 0;
    // The first failing edge in edge order, whatever the thread count.
    for (edge, placed) in dec.edges.iter().zip(placed) {
        let placed = placed?;
        out[edge.odd as usize] = placed.position;
        resealed += placed.retried as usize;
        with_phi += placed.phi as usize;
    }

    let diagonal = mesh.diagonal();
    let (max, rms, mean) = displacement(input, &out, diagonal);
    let stats = SealStats {
        scheme: Scheme::Paper,
        identity: 0,
        anonymous: false,
        translation_budget: 0.0,
        cell_size: params.step_r / params.symbols as f64,
        sensitivity: 0.0,
        payload_len: 0,
        header_edges: 0,
        payload_edges: 0,
        symmetric_edges: 0,
        edges_sealed: dec.edges.len(),
        edges_resealed: resealed,
        edges_reach_limited: 0,
        edges_with_phi: with_phi,
        max_displacement: max,
        rms_displacement: rms,
        mean_displacement: mean,
        diagonal,
        precision: target,
        primitives: params.primitives,
        step_level,
        steps: Steps::of(params),
        tie_broken_components: dec.tie_broken_components,
        twin_edges_separated: 0,
        twin_edges_left: 0,
    };
    mesh.set_positions(out, target)?;
    Ok(stats)
}

/// Cells of r must be at least this many times the r tolerance on
/// [`BUDGET_QUANTILE`] of the edges.
const BUDGET_RATIO: f64 = 4.0;
const BUDGET_QUANTILE: f64 = 0.9;

/// The step-ladder level as a real number: its floor is the level. It is a
/// function of the coarse mesh M1 alone (even vertices, which sealing never
/// moves) and is similarity-invariant, so the verifier recomputes it blindly.
///
/// The budget assumes the mesh lies around the origin (|p| <= R, R the largest
/// distance of an even vertex from the evens' centroid: rotation-invariant,
/// unlike a bounding box): the r tolerance of edge i is then at most about
/// `4 * tolerance_factor * u * R / L_i` (u the unit round-off of float32, the
/// usual storage, whatever the target precision). The level is the finest at which an r cell (step_r 2^-k / M) is
/// at least [`BUDGET_RATIO`] times that on [`BUDGET_QUANTILE`] of the edges.
pub(crate) fn ladder_position(
    pos: &[[f64; 3]],
    dec: &crate::Decomposition,
    params: &Params,
) -> f64 {
    if params.step_levels <= 1 || dec.edges.is_empty() {
        return 0.0;
    }
    let evens: Vec<DVec3> = pos
        .iter()
        .zip(&dec.is_even)
        .filter(|(_, &e)| e)
        .map(|(p, _)| v3(*p))
        .collect();
    let centroid = evens.iter().copied().sum::<DVec3>() / evens.len() as f64;
    let radius = evens
        .iter()
        .map(|p| (*p - centroid).length())
        .fold(0.0, f64::max);
    let mut lens: Vec<f64> = dec
        .edges
        .iter()
        .map(|e| crate::primitives::normalization_length(pos, e, params, &|_| 0.0).0)
        .collect();
    let i = ((lens.len() - 1) as f64 * (1.0 - BUDGET_QUANTILE)) as usize;
    let (_, l_q, _) = lens.select_nth_unstable_by(i, f64::total_cmp);
    // Always the float32 budget: the verifier may not know which precision the
    // seal targeted (an f64 seal is then simply stronger than it needs to be).
    let tol = 4.0 * params.tolerance_factor * Precision::F32.unit_roundoff() * radius / *l_q;
    let cell = params.step_r / params.symbols as f64;
    let x = (cell / (BUDGET_RATIO * tol)).log2();
    if x.is_finite() {
        x.clamp(0.0, (params.step_levels - 1) as f64 + 0.5)
    } else {
        0.0
    }
}

fn choose_level(pos: &[[f64; 3]], dec: &crate::Decomposition, params: &Params) -> u32 {
    ladder_position(pos, dec, params).floor() as u32
}

struct Placed {
    position: [f64; 3],
    retried: bool,
    phi: bool,
}

/// A unit vector orthogonal to unit `ehat`, for coefficients with no plane of their own.
fn fallback_perp(ehat: DVec3, f: &EdgeFrame) -> DVec3 {
    let n = f.n_perp.length();
    if n > 1e-9 {
        return f.n_perp / n;
    }
    let a = ehat.abs();
    let axis = if a.x <= a.y && a.x <= a.z {
        DVec3::X
    } else if a.y <= a.z {
        DVec3::Y
    } else {
        DVec3::Z
    };
    ehat.cross(axis).normalize()
}

fn place_edge(c: DVec3, f: &EdgeFrame, keys: &DerivedKeys, params: &Params) -> Option<Placed> {
    let prec = params.target_precision;
    let lat = lattices(bin_of(f.gr, params), keys, params);
    let ehat = f.e / f.len_e;
    let along = c.dot(ehat);
    let es = if along >= 0.0 { ehat } else { -ehat };
    let c_perp = c - ehat * along;
    let cp = c_perp.length();
    let w = if cp > 1e-12 * f.l {
        c_perp / cp
    } else {
        fallback_perp(ehat, f)
    };
    let theta = acute_angle(c, f.e);
    let r = c.length() / f.l;
    let use_phi = f.normals_ok;
    let (nhat, bhat, side, phi0) = if use_phi {
        let nhat = f.n_perp / f.n_perp.length();
        let bhat = ehat.cross(nhat);
        let side = if w.dot(bhat) >= 0.0 { 1.0 } else { -1.0 };
        (nhat, bhat, side, w.dot(nhat).clamp(-1.0, 1.0).acos())
    } else {
        (DVec3::ZERO, DVec3::ZERO, 1.0, 0.0)
    };

    let m = params.symbols as i64;
    let j0 = lat.theta.nearest(theta);
    // (theta code word, r code word shift in periods, exact code words?)
    // The last two are the fallback for an edge whose phi cell is too fine for
    // the rounding at this placement: c nearly along e (the smallest theta code
    // words), so |c_perp| < kappa L and phi is not used, by seal or verifier.
    let lo = lat.theta.j_lo;
    let attempts: [(i64, i64, bool); 9] = [
        (j0, 0, false),
        (j0, 0, true),
        (j0, 1, true),
        (j0, -1, true),
        (j0 + 1, 0, true),
        (j0 - 1, 0, true),
        (j0, 2, true),
        (lo, 0, true),
        (lo + 1, 0, true),
    ];
    for (n, &(jt, shift, exact)) in attempts.iter().enumerate() {
        if jt < lat.theta.j_lo || jt > lat.theta.j_hi {
            continue;
        }
        let use_phi = use_phi && n < 7;
        let alpha = |a: f64| if exact { 1.0 } else { a };
        let s = keys.theta.symbol_of_class[lat.theta.class(jt) as usize];
        let t_new = compensate(theta, lat.theta.value(jt), alpha(params.alpha_theta));
        // r never ends above R_MAX: a coefficient beyond it takes an exact
        // code word below it (the verifier refuses larger r).
        let too_big = r > R_CAP;
        let jr = lat.r.nearest_of_class(
            r.min(R_CAP),
            keys.r.class_of_symbol[s as usize],
            params.r_floor,
        ) + shift * m;
        if lat.r.value(jr) < params.r_floor.max(0.0) || lat.r.value(jr) > R_CAP {
            continue;
        }
        let r_new = if too_big {
            lat.r.value(jr)
        } else {
            compensate(r, lat.r.value(jr), alpha(params.alpha_r))
                .max(lat.r.value(jr).min(r.max(0.0)))
        };
        let (dir, jp) = if use_phi {
            let jp = lat
                .phi
                .nearest_of_class(phi0, keys.phi.class_of_symbol[s as usize], 0.0);
            let p_new = compensate(phi0, lat.phi.value(jp), alpha(params.alpha_phi));
            (nhat * p_new.cos() + bhat * (side * p_new.sin()), jp)
        } else {
            (w, 0)
        };
        let c_new = (es * t_new.cos() + dir * t_new.sin()) * (r_new * f.l);
        let p = round3((f.mid + c_new).to_array(), prec);
        let ok = |q: [f64; 3]| decodes(v3(q) - f.mid, f, &lat, jt, jr, jp, use_phi, params);
        if ok(p) {
            return Some(Placed {
                position: p,
                retried: n > 0,
                phi: use_phi,
            });
        }
        // Neighbouring grid points.
        if let Some(q) = grid_neighbours(p, prec).find(|&q| ok(q)) {
            return Some(Placed {
                position: q,
                retried: true,
                phi: use_phi,
            });
        }
    }
    None
}

/// Does coefficient `c` decode (strictly, with a margin) to the intended code words?
#[allow(clippy::too_many_arguments)]
fn decodes(
    c: DVec3,
    f: &EdgeFrame,
    lat: &EdgeLattices,
    jt: i64,
    jr: i64,
    jp: i64,
    phi: bool,
    params: &Params,
) -> bool {
    let ms = measure(c, 0.0, f, params);
    let kt = lat.theta.nearest(ms.theta);
    let kr = lat.r.nearest(ms.r);
    if kt != jt
        || kr != jr
        || lat.theta.margin(ms.theta, kt) < SEAL_MARGIN
        || lat.r.margin(ms.r, kr) < SEAL_MARGIN
    {
        return false;
    }
    if phi && ms.phi_strict {
        let Some((v, _, _)) = ms.phi else {
            return false;
        };
        let kp = lat.phi.nearest(v);
        if kp != jp || lat.phi.margin(v, kp) < SEAL_MARGIN {
            return false;
        }
    }
    true
}
