//! Twins: coarse edges whose descriptors read each other's code book.
//!
//! An edge's code book, and the value it carries, are keyed functions of its
//! descriptor key: the shape of its two coarse triangles on a grid about as
//! fine as a copy's error at the translation budget allows. Where two edges'
//! shapes agree within a grid step (regular remeshes of flat CAD faces,
//! symmetric meshes), one edge's reading includes the other's key, and a
//! keyless forger who copies one sealed coefficient into the other edge
//! finds it valid there. The attacker can rank donors by the public features
//! alone (only the grid offsets are keyed), so such pairs are found.
//!
//! The seal finds the pairs in the reading it makes of its placed mesh at
//! the budget ([`find`]). A pair matters where the two sealed coefficients
//! differ by a cell or more: equal ones (exactly congruent edges with equal
//! coefficients, as on a regular grid) are placed in one cell, where a copy
//! is no edit. It then moves the coarse (even) vertices of one edge of each
//! pair by several of that edge's finest descriptor steps, in a keyed
//! direction, the odd vertices staying where they are ([`separate`]), and
//! seals the moved mesh again, placing every coefficient anew. The
//! features of the moved edges then differ by several steps, and so do
//! their keys and code books. A forger who moves the vertices back changes
//! the descriptors of every edge around them, which then read other code
//! books (the even-vertex moves of the adversary suite). Where the first
//! [`ROUNDS`] leave many twins (shapes that crowd a few descriptor steps),
//! up to [`EXTRA_ROUNDS`] more move them further each, within a distortion
//! budget ([`within_budget`]). The verifier is unchanged: it reads
//! descriptors as before.

use crate::params::Precision;
use crate::siphash::Sip;
use crate::subdivision::CoarseEdge;
use crate::topology::NONE;

/// A twin's coarse vertices move this many of its finest descriptor steps,
/// over that feature's conditioning (a feature's worst-case change per unit
/// of relative vertex move): a random direction changes each feature by a
/// fraction of its bound, so the bound times this is several steps.
pub(super) const JITTER_STEPS: f64 = 10.0;

/// Nor more than this many of the edge's coefficient cells (the seal's own
/// move of an odd vertex is a fraction of one; a twin's grid steps are a few
/// cells where the best feature is well conditioned).
pub(super) const MAX_CELLS: f64 = 6.0;

/// Rounds that move twins apart (each seals the moved mesh again and looks
/// anew); what is left after the last is sealed as it is, and counted. A
/// pass that repairs over-read edges moves its placement's twins too, in
/// one of these rounds.
pub(super) const ROUNDS: u32 = 3;

/// Further rounds, each moving the twins still left further (by
/// [`REACH_GROWTH`] per round), made only while the seal's projected
/// distortion stays within [`EXTRA_RMS`] ([`within_budget`]) and the twins
/// are worth it ([`worth_moving`]). Where many edges share a few shapes (a
/// dense near-regular mesh), a move of the first rounds' reach mostly lands
/// in another edge's key: on a 655K-vertex icosphere each of the first
/// three rounds separated only a fifth of its twins and 234K of its 491K
/// edges kept one, so that a keyless forger's copies from the closest
/// descriptor passed at 10.6 / M^2 in place and 53 / M^2 at the budget.
/// With these rounds it keeps 1.7K (RMS 4.3e-5 -> 8.0e-5 of the diagonal),
/// and the copies pass at 1.1 and 1.5 / M^2 (SECURITY.md; 31.7K twins and
/// 5.9 / M^2 at the budget while odd vertices followed [`separate`]'s moves).
pub(super) const EXTRA_ROUNDS: u32 = 6;

/// Growth of the reach per extra round (see [`reach_growth`]): a round
/// whose moves would leave the budget ends the rounds, so small steps use
/// more of it (while odd vertices followed the moves, growth 2 stopped
/// that icosphere at 103K twins, RMS 5.7e-5; growth sqrt 2 at 31.7K, RMS
/// 7.7e-5).
pub(super) const REACH_GROWTH: f64 = std::f64::consts::SQRT_2;

/// The RMS displacement, over the bounding-box diagonal, that an extra
/// round may take the seal to (the acceptance bound at the origin is 1e-4;
/// a seal already beyond it, far from the origin, makes no extra round).
pub(super) const EXTRA_RMS: f64 = 8e-5;

/// A round count beyond every round: no more twins' moves.
pub(super) const NO_ROUNDS: u32 = u32::MAX;

/// Whether twins' round `round` (0 first) may be made: the first
/// [`ROUNDS`] always, the extra ones where a complete seal was made (whose
/// distortion [`within_budget`] projects).
pub(super) fn more_rounds(round: u32, sealed: bool) -> bool {
    round < ROUNDS || (round < ROUNDS + EXTRA_ROUNDS && sealed)
}

/// Whether `twins` of `edges` are worth moving in twins' round `round`:
/// always in the first rounds (where any are left); in an extra one, only
/// where they are more than one edge in 2^`bits` (M^2), the share of edges
/// that an edit passes by chance, so that fewer twins add less to what a
/// keyless forger gets than blind edits do (on the bench's 1.1M-vertex
/// mesh six extra rounds took 2675 twins to 12 for 12 s more of seal; with
/// this rule two take them to 769, below its 823, and the rounds stop).
pub(super) fn worth_moving(round: u32, twins: usize, edges: usize, bits: u32) -> bool {
    twins > 0 && (round < ROUNDS || twins > edges >> bits)
}

/// The sum of the squared moves from `from` to `to`.
pub(super) fn squared_moves(from: &[[f64; 3]], to: &[[f64; 3]]) -> f64 {
    from.iter()
        .zip(to)
        .map(|(a, b)| (0..3).map(|k| (a[k] - b[k]) * (a[k] - b[k])).sum::<f64>())
        .sum()
}

/// Whether the moves of twins' round `round` to `moved` keep the seal
/// within budget: always in the first rounds; in an extra one, where the
/// last complete seal's RMS displacement (over `diagonal`) plus the squared
/// moves added since the positions it sealed stays within [`EXTRA_RMS`].
/// (`last`: that RMS and the squared moves of its positions from `stored`.)
pub(super) fn within_budget(
    round: u32,
    last: Option<(f64, f64)>,
    stored: &[[f64; 3]],
    moved: &[[f64; 3]],
    diagonal: f64,
) -> bool {
    if round < ROUNDS {
        return true;
    }
    let Some((rms, then)) = last else {
        return false;
    };
    let n = stored.len().max(1) as f64;
    let added = (squared_moves(stored, moved) - then).max(0.0) / (n * diagonal * diagonal);
    (rms * rms + added).sqrt() <= EXTRA_RMS
}

/// The reach of twins' round `round`, over the first rounds' (1 for
/// those, then [`REACH_GROWTH`] times the last).
pub(super) fn reach_growth(round: u32) -> f64 {
    let k = round
        .saturating_add(1)
        .saturating_sub(ROUNDS)
        .min(EXTRA_ROUNDS);
    REACH_GROWTH.powi(k as i32)
}

/// Rounds per phase (before the first twins' move, and after each), counted
/// apart from the twins' (an over-read edge is found while a level is tried,
/// before the placement's twins are known, and before they were counted
/// together it used up a twins' round: fandisk_remesh_51k then kept 1438
/// twins instead of 1059), in which edges that the placed mesh over-reads at
/// the budget (every feature near a grid line), or a few that found no
/// decidable cell, are moved instead of sealing the whole mesh at a coarser
/// level or refusing it. A move changes the features of the edges around
/// the moved vertices too, and on a large mesh each round leaves a few new
/// ones (the bench's 1.1M-vertex mesh at budget 2: 17, 6, 5, 1, 1, 1 edges in
/// successive rounds), and so does each twins' move (7-15 edges after moving
/// 10K twins). With six rounds for the whole seal, the third twins' move of
/// that mesh found none left (two random identities of two: 4942 and 4964
/// twins kept instead of about 2800).
pub(super) const OVER_READ_ROUNDS: u32 = 8;

/// Every key the verifier may read of edge `i`, handed to the sink; false
/// where that is more than it tries.
pub(super) type Readings<'a> = dyn Fn(usize, &mut dyn FnMut(u64)) -> bool + Sync + 'a;

/// The twins and the over-read edges of one placement. Twins: for every
/// pair of distinct edges where one's reading at the budget includes the
/// other's exact key and whose sealed coefficients `differ`, the later one
/// of the two (where they agree, a copy of one into the other is no edit).
/// Over-read: every edge with more readings than the verifier tries (every
/// feature near a grid line: moved off them, it reads a few). `exact[i]` is edge i's key where it has
/// one; `readings(i, out)` hands every key the verifier may read for edge i
/// to `out`, and says whether that is all. Both lists sorted.
pub(super) fn find(
    exact: &[Option<u64>],
    threads: usize,
    readings: &Readings,
    differ: &(dyn Fn(usize, usize) -> bool + Sync),
) -> (Vec<usize>, Vec<usize>) {
    let owners = Owners::new(exact);
    let owners = &owners;
    let parts = crate::parallel::map_ranges(exact.len(), threads, |range| {
        let (mut found, mut over) = (Vec::new(), Vec::new());
        // The keys of a block of edges are looked up together, apart from
        // the enumeration that finds them: the table is larger than the
        // caches, and independent lookups in a tight loop overlap their
        // misses (one at a time, interleaved with the enumeration, they took
        // a sixth of a seal's time).
        let mut read: Vec<(u64, u32)> = Vec::with_capacity(LOOKUP_BLOCK);
        let mut slots: Vec<usize> = Vec::with_capacity(LOOKUP_BLOCK);
        let mut look_up = |read: &mut Vec<(u64, u32)>, found: &mut Vec<usize>| {
            slots.clear();
            slots.extend(read.iter().map(|&(k, _)| owners.slot(k)));
            for (&(_, i), &s) in read.iter().zip(&slots) {
                // Of a pair the later moves. Every owner of a key but the
                // first reads that key itself, and so moves on its own
                // reading: a reader needs only the first owner other than
                // itself, O(1) per key read however many edges share it.
                if let Some(j) = owners.first_other_at(s, i) {
                    if differ(i as usize, j as usize) {
                        found.push(i.max(j) as usize);
                    }
                }
            }
            read.clear();
        };
        for i in range {
            let complete = readings(i, &mut |k| read.push((k, i as u32)));
            if !complete {
                over.push(i);
            }
            if read.len() >= LOOKUP_BLOCK {
                look_up(&mut read, &mut found);
            }
        }
        look_up(&mut read, &mut found);
        (found, over)
    });
    let (mut twins, mut over) = (Vec::new(), Vec::new());
    for (t, o) in parts {
        twins.extend(t);
        over.extend(o);
    }
    twins.sort_unstable();
    twins.dedup();
    (twins, over)
}

/// The two first owners of each exact key: an open-addressing table indexed
/// by the key's low bits (keys are keyed hashes, uniform already), one
/// cache line per lookup where a sorted list would take twenty.
struct Owners {
    slots: Vec<(u64, u32, u32)>,
    mask: usize,
}

const EMPTY: u32 = u32::MAX;

/// Keys read per block of lookups in [`find`] (at least; an edge's keys
/// stay in one block).
const LOOKUP_BLOCK: usize = 1024;

impl Owners {
    fn new(exact: &[Option<u64>]) -> Owners {
        let size = (2 * exact.len()).next_power_of_two().max(16);
        let mut table = Owners {
            slots: vec![(0, EMPTY, EMPTY); size],
            mask: size - 1,
        };
        for (i, k) in exact.iter().enumerate() {
            if let Some(k) = *k {
                let s = table.slot(k);
                let entry = &mut table.slots[s];
                if entry.1 == EMPTY {
                    *entry = (k, i as u32, EMPTY);
                } else if entry.2 == EMPTY {
                    entry.2 = i as u32;
                }
            }
        }
        table
    }

    /// The slot holding `key`, or the empty one where it would go.
    fn slot(&self, key: u64) -> usize {
        let mut s = key as usize & self.mask;
        loop {
            let (k, first, _) = self.slots[s];
            if first == EMPTY || k == key {
                return s;
            }
            s = (s + 1) & self.mask;
        }
    }

    /// The first owner other than `me` of the key in slot `s` ([`Owners::slot`]).
    fn first_other_at(&self, s: usize, me: u32) -> Option<u32> {
        let (_, first, second) = self.slots[s];
        [first, second].into_iter().find(|&o| o != EMPTY && o != me)
    }
}

/// Move the coarse vertices of each twin `(edge, reach)` by a keyed random
/// vector of length between half and all of `reach` (the largest reach of
/// the twins sharing a vertex), rounded to `target`. Returns how many
/// coarse vertices moved.
///
/// The odd vertices stay: the pass that follows places every coefficient
/// anew, so an odd vertex's displacement from the stored mesh is its own
/// placement's, not its edge's move as well. Where odd vertices followed
/// the mean move of their edge's end points (so that coefficients stayed),
/// each coarse vertex's move was paid again by its six odd neighbours at
/// about half its length, some 2.5 times the squared move, and the extra
/// rounds' distortion budget ran out early: on the 655K-vertex icosphere of
/// the adversary suite, 31.7K twins were left at RMS 7.7e-5 of the
/// diagonal; with the odd vertices staying, 1.7K at 8.0e-5 (and the
/// closest-descriptor copies at the budget went 5.9 -> 1.5 / M^2).
/// Twins whose equal coefficients shared a cell and still share a code
/// book after the move now differ and are moved again in the next round.
pub(super) fn separate(
    pos: &mut [[f64; 3]],
    edges: &[CoarseEdge],
    twins: &[(usize, f64)],
    key: (u64, u64),
    round: u32,
    target: Precision,
) -> usize {
    let mut reach: Vec<(u32, f64)> = Vec::with_capacity(4 * twins.len());
    for &(i, r) in twins {
        let e = &edges[i];
        for v in [e.a, e.b, e.opp[0], e.opp[1]] {
            if v != NONE && r.is_finite() && r > 0.0 {
                reach.push((v, r));
            }
        }
    }
    reach.sort_unstable_by(|a, b| a.0.cmp(&b.0).then(b.1.total_cmp(&a.1)));
    reach.dedup_by_key(|x| x.0);
    for &(v, r) in &reach {
        pos[v as usize] = shifted(pos[v as usize], keyed_move(key, v, round, r), target);
    }
    reach.len()
}

/// The keyed move of coarse vertex `v` in draw `round`: a random direction,
/// half to all of `reach` long.
pub(super) fn keyed_move(key: (u64, u64), v: u32, round: u32, reach: f64) -> [f64; 3] {
    let d = direction(key, v, round);
    let len = reach * (0.5 + 0.5 * d[3]);
    [d[0] * len, d[1] * len, d[2] * len]
}

/// `p` moved by `d`, rounded to `target`.
pub(super) fn shifted(p: [f64; 3], d: [f64; 3], target: Precision) -> [f64; 3] {
    super::round3([p[0] + d[0], p[1] + d[1], p[2] + d[2]], target)
}

/// A keyed unit vector for vertex `v` in round `round` (uniform on the
/// sphere) and a keyed fraction in [0, 1).
fn direction(key: (u64, u64), v: u32, round: u32) -> [f64; 4] {
    let s = Sip::new(key.0, key.1).absorb(v as u64).absorb(round as u64);
    let unit = |j: u64| (s.absorb(j).finish() >> 11) as f64 * f64::powi(2.0, -53);
    let z = 2.0 * unit(0) - 1.0;
    let a = std::f64::consts::TAU * unit(1);
    let r = (1.0 - z * z).max(0.0).sqrt();
    [r * a.cos(), r * a.sin(), z, unit(2)]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn edge(a: u32, b: u32, odd: u32, opp: [u32; 2]) -> CoarseEdge {
        CoarseEdge {
            a,
            b,
            odd,
            tris: [0, if opp[1] == NONE { NONE } else { 1 }],
            opp,
        }
    }

    #[test]
    fn a_reading_of_another_edges_key_makes_the_later_edge_a_twin() {
        // Edge 0 and 2 share key 7; edge 1 reads 7 besides its own 8; edge 3
        // reads only its own key.
        let exact = [Some(7), Some(8), Some(7), Some(9), None];
        let reads: [&[u64]; 5] = [&[7], &[8, 7], &[7], &[9], &[9]];
        let reader = |i: usize, out: &mut dyn FnMut(u64)| {
            reads[i].iter().for_each(|&k| out(k));
            true
        };
        let (twins, over) = find(&exact, 2, &reader, &|_, _| true);
        // 1 reads 0's and 2's key, 2 shares 0's, 4 (no key of its own) reads 3's.
        assert_eq!(twins, vec![1, 2, 4]);
        assert!(over.is_empty());
        // Where their coefficients agree, no pair is a twin.
        assert_eq!(
            find(&exact, 2, &reader, &|_, _| false).0,
            Vec::<usize>::new()
        );
        // One edge alone has no twin, whatever it reads; it is over-read
        // where it reads more than the verifier tries.
        let alone = find(
            &[Some(1)],
            1,
            &|_, out| {
                out(1);
                true
            },
            &|_, _| true,
        );
        assert_eq!(alone, (vec![], vec![]));
        assert_eq!(
            find(&[Some(1)], 1, &|_, _| false, &|_, _| true),
            (vec![], vec![0])
        );
        // Many edges sharing one key: all but the first are twins.
        let many = vec![Some(5); 1000];
        let (twins, _) = find(
            &many,
            2,
            &|_, out| {
                out(5);
                true
            },
            &|_, _| true,
        );
        assert_eq!(twins, (1..1000).collect::<Vec<_>>());
    }

    #[test]
    fn extra_rounds_reach_further_and_only_within_the_distortion_budget() {
        // The first rounds move every time, at the base reach; the extra
        // ones reach further each, and only after a complete seal.
        for r in 0..ROUNDS {
            assert!(more_rounds(r, false));
            assert_eq!(reach_growth(r), 1.0);
        }
        assert!(!more_rounds(ROUNDS, false));
        assert!(more_rounds(ROUNDS, true));
        assert!(!more_rounds(ROUNDS + EXTRA_ROUNDS, true));
        assert!(!more_rounds(NO_ROUNDS, true));
        for r in ROUNDS..ROUNDS + EXTRA_ROUNDS {
            assert!(reach_growth(r) > reach_growth(r - 1));
        }
        assert!(reach_growth(NO_ROUNDS).is_finite());
        // Ten vertices on a diagonal of 1: the last seal moved them by RMS
        // 5e-5 over their first positions' moves of 3e-5 each.
        let stored = vec![[0.0; 3]; 10];
        let at = |d: f64| vec![[d, 0.0, 0.0]; 10];
        let then = squared_moves(&stored, &at(3e-5));
        assert!((then - 10.0 * 9e-10).abs() < 1e-18);
        let last = Some((5e-5, then));
        // Moves of 3e-5 -> 6e-5 add 27e-10 per vertex: sqrt(25 + 27) = 7.2e-5.
        assert!(within_budget(ROUNDS, last, &stored, &at(6e-5), 1.0));
        // -> 7e-5 adds 40e-10: sqrt(65) = 8.06e-5, over EXTRA_RMS.
        assert!(!within_budget(ROUNDS, last, &stored, &at(7e-5), 1.0));
        // The same moves on a larger mesh are a smaller share of it.
        assert!(within_budget(ROUNDS, last, &stored, &at(7e-5), 2.0));
        // The first rounds are always within; an extra one without a
        // complete seal to project from never is.
        assert!(within_budget(0, None, &stored, &at(1.0), 1.0));
        assert!(!within_budget(ROUNDS, None, &stored, &at(0.0), 1.0));
    }

    #[test]
    fn separation_moves_the_twins_coarse_vertices_alone() {
        let mut pos: Vec<[f64; 3]> = (0..8).map(|i| [i as f64, 0.5, -1.0]).collect();
        let before = pos.clone();
        let edges = [edge(0, 1, 4, [2, 3]), edge(1, 2, 5, [0, NONE])];
        let moved = separate(&mut pos, &edges, &[(1, 0.5)], (1, 2), 0, Precision::F64);
        assert_eq!(moved, 3);
        let sub = |p: [f64; 3], q: [f64; 3]| [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
        let len = |d: [f64; 3]| (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        for v in 0..8 {
            let d = len(sub(pos[v], before[v]));
            match v {
                0..=2 => assert!(
                    (0.25 - 1e-12..=0.5 + 1e-12).contains(&d),
                    "vertex {v} moved {d}"
                ),
                // The odd vertices stay (the next pass places them), and
                // so does every vertex of no twin.
                _ => assert_eq!(d, 0.0, "vertex {v} is no coarse vertex of the twin"),
            }
        }
        // Another round, or another key, moves them elsewhere.
        let mut again = vec![[0.0; 3]; 8];
        separate(&mut again, &edges, &[(1, 0.5)], (1, 2), 1, Precision::F64);
        assert_ne!(again[0], pos[0]);
    }
}
