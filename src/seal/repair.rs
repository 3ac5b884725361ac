//! Local trials for the few edges a placement left over-read at the budget
//! or without a decidable cell. Such an edge is moved (its coarse vertices,
//! the odd vertices following so that coefficients stay) and the mesh is
//! sealed again; but a move changes the features of every edge that reads a
//! moved vertex, and in a flat region, where most edges are near their
//! limits, one of those often fails in turn. The failure then wanders from
//! round to round (the bench's 1.1M-vertex mesh: 18, 2, 1, 1, 1 over-read
//! edges in successive rounds around one flat patch) and can use up the
//! rounds. So each edge's move is drawn up to [`TRIES`] times, and the
//! first draw under which every edge reading a moved vertex keys, places
//! and reads within the verifier's bound is kept. The trial uses the pass's
//! scales and code word; the next pass checks everything again.

use super::twins::{keyed_move, shifted};
use crate::params::Precision;
use crate::subdivision::CoarseEdge;
use crate::topology::NONE;

/// Draws of one edge's move before the first is kept anyway.
pub(super) const TRIES: u32 = 8;

/// Each vertex's coarse edges: those whose frames read it (both ends, both
/// opposite coarse vertices and the odd vertex).
pub(super) struct Incidence {
    start: Vec<u32>,
    edges: Vec<u32>,
}

impl Incidence {
    pub(super) fn new(vertices: usize, edges: &[CoarseEdge]) -> Incidence {
        let read = |e: &CoarseEdge| [e.a, e.b, e.opp[0], e.opp[1], e.odd];
        let mut start = vec![0u32; vertices + 1];
        for e in edges {
            for v in read(e).into_iter().filter(|&v| v != NONE) {
                start[v as usize + 1] += 1;
            }
        }
        for v in 0..vertices {
            start[v + 1] += start[v];
        }
        let mut next = start.clone();
        let mut list = vec![0u32; start[vertices] as usize];
        for (i, e) in edges.iter().enumerate() {
            for v in read(e).into_iter().filter(|&v| v != NONE) {
                list[next[v as usize] as usize] = i as u32;
                next[v as usize] += 1;
            }
        }
        Incidence { start, edges: list }
    }

    /// The edges that read vertex `v`.
    pub(super) fn of(&self, v: u32) -> &[u32] {
        &self.edges[self.start[v as usize] as usize..self.start[v as usize + 1] as usize]
    }
}

/// The new positions of one draw (`salt`) of edge `i`'s move by up to
/// `reach`: its coarse vertices by a keyed vector of half to all of the
/// reach, and the odd vertex of every edge with a moved end by the mean of
/// its ends' moves (its coefficient stays), rounded to `target`.
#[allow(clippy::too_many_arguments)]
pub(super) fn edge_move(
    pos: &[[f64; 3]],
    edges: &[CoarseEdge],
    incidence: &Incidence,
    i: usize,
    reach: f64,
    key: (u64, u64),
    salt: u32,
    target: Precision,
) -> Vec<(u32, [f64; 3])> {
    let e = &edges[i];
    let mut delta: Vec<(u32, [f64; 3])> = Vec::with_capacity(4);
    for v in [e.a, e.b, e.opp[0], e.opp[1]] {
        if v != NONE && !delta.iter().any(|d| d.0 == v) {
            delta.push((v, keyed_move(key, v, salt, reach)));
        }
    }
    let of = |v: u32| delta.iter().find(|d| d.0 == v).map(|d| d.1);
    let mut out: Vec<(u32, [f64; 3])> = Vec::with_capacity(24);
    let moved = |v: u32, d: [f64; 3]| (v, shifted(pos[v as usize], d, target));
    for &(v, d) in &delta {
        out.push(moved(v, d));
        for &j in incidence.of(v) {
            let f = &edges[j as usize];
            if (f.a == v || f.b == v) && !out.iter().any(|o| o.0 == f.odd) {
                let d = odd_follows(f, of).expect("an end of f moved");
                out.push(moved(f.odd, d));
            }
        }
    }
    out
}

/// The move of edge `e`'s odd vertex when its coarse vertices move by
/// `moved` (None: not moved): the mean of its ends' moves, so that its
/// coefficient stays (the trial judges the moved edges with the placement
/// it has). None where neither end moves.
fn odd_follows(e: &CoarseEdge, moved: impl Fn(u32) -> Option<[f64; 3]>) -> Option<[f64; 3]> {
    let (da, db) = (moved(e.a), moved(e.b));
    if da.is_none() && db.is_none() {
        return None;
    }
    let (da, db) = (da.unwrap_or([0.0; 3]), db.unwrap_or([0.0; 3]));
    Some([0, 1, 2].map(|k| 0.5 * (da[k] + db[k])))
}

/// Put `moves` into `pos`; returns what they replaced, last first, so that
/// swapping that in undoes them.
pub(super) fn swap_in(pos: &mut [[f64; 3]], moves: &[(u32, [f64; 3])]) -> Vec<(u32, [f64; 3])> {
    let mut old: Vec<(u32, [f64; 3])> = moves
        .iter()
        .map(|&(v, p)| (v, std::mem::replace(&mut pos[v as usize], p)))
        .collect();
    old.reverse();
    old
}

/// The draw of try `t` in pass `round` (apart from the twins' draws, which
/// use the round alone).
pub(super) fn salt(round: u32, t: u32) -> u32 {
    round | ((t + 1) << 16)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn edge(a: u32, b: u32, odd: u32, opp: [u32; 2]) -> CoarseEdge {
        CoarseEdge {
            a,
            b,
            odd,
            opp,
            tris: [0, NONE],
        }
    }

    #[test]
    fn a_move_keeps_the_coefficients_of_the_edges_it_touches() {
        // Two coarse edges sharing vertex 1; moving edge 0 moves 0, 1 and 2.
        let edges = [edge(0, 1, 4, [2, NONE]), edge(1, 3, 5, [2, NONE])];
        let pos = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.5, 1.0, 0.0],
            [2.0, 0.0, 0.0],
            [0.5, 0.1, 0.0],
            [1.5, 0.1, 0.0],
        ];
        let inc = Incidence::new(pos.len(), &edges);
        assert_eq!(inc.of(1), &[0, 1]);
        assert_eq!(inc.of(3), &[1]);
        let moves = edge_move(
            &pos,
            &edges,
            &inc,
            0,
            0.01,
            (1, 2),
            salt(0, 0),
            Precision::F64,
        );
        let mut moved = pos.clone();
        for &(v, p) in &moves {
            moved[v as usize] = p;
        }
        let vs: Vec<u32> = moves.iter().map(|m| m.0).collect();
        for v in [0, 1, 2, 4, 5] {
            assert!(vs.contains(&v), "{v} not moved: {vs:?}");
        }
        assert!(!vs.contains(&3));
        for e in &edges {
            let c = |p: &[[f64; 3]]| {
                let (a, b, o) = (p[e.a as usize], p[e.b as usize], p[e.odd as usize]);
                [0, 1, 2].map(|k| o[k] - 0.5 * (a[k] + b[k]))
            };
            let (before, after) = (c(&pos), c(&moved));
            for k in 0..3 {
                assert!((before[k] - after[k]).abs() < 1e-12);
            }
        }
        // Another draw moves elsewhere.
        let other = edge_move(
            &pos,
            &edges,
            &inc,
            0,
            0.01,
            (1, 2),
            salt(0, 1),
            Precision::F64,
        );
        assert_ne!(moves[0].1, other[0].1);
    }
}
