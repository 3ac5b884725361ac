//! Every valid 1-to-4 labeling of every component in one pass over the faces.
//!
//! A face has four states (0 central, 1 + m a corner with its even vertex at
//! corner m; its role is state + 1), and across each fine edge the state of
//! one face fixes the other's by a permutation of the four (see
//! [`super::partial`]). So relative to the component's lowest face (the seed
//! of the strict propagation), each face's state is a permutation of the
//! seed's state, the same for all four hypotheses at once. A union-find over
//! the faces in index order (as [`Topology::face_components`]) carries these
//! permutations; an edge inside one set, and each face's local constraints
//! (a vertex it makes odd must be able to be odd, no central face on a
//! border, no odd-odd edge on a border), leave a mask of the seed states
//! still consistent. That mask is exactly the set of hypotheses the strict
//! propagation accepts: it checks every edge in both directions and the same
//! local constraints, and vertex labels agree around a vertex whenever they
//! agree across each edge of its (single) fan.
//!
//! Permutations are indices into [`PERMS`] (24 of them) with small tables for
//! composition, inversion, fixed points and the transfer of masks.

use super::UNSET;
use crate::topology::{prefetch, Topology, NONE};

/// The 24 permutations of four states, `p[s]` the image of s.
const PERMS: [[u8; 4]; 24] = perms();

const fn perms() -> [[u8; 4]; 24] {
    let mut out = [[0u8; 4]; 24];
    let mut n = 0;
    let mut a = 0;
    while a < 4 {
        let mut b = 0;
        while b < 4 {
            let mut c = 0;
            while c < 4 {
                let d = 6 - a - b - c;
                if a != b && a != c && b != c && d < 4 && d != a && d != b && d != c {
                    out[n] = [a as u8, b as u8, c as u8, d as u8];
                    n += 1;
                }
                c += 1;
            }
            b += 1;
        }
        a += 1;
    }
    out
}

const fn index_of(p: [u8; 4]) -> u8 {
    let mut i = 0;
    while i < 24 {
        let q = PERMS[i];
        if q[0] == p[0] && q[1] == p[1] && q[2] == p[2] && q[3] == p[3] {
            return i as u8;
        }
        i += 1;
    }
    panic!("not a permutation")
}

/// Below this many faces per thread a second thread costs more than it saves
/// (unit tests split small meshes too).
const MIN_FACES_PER_THREAD: usize = if cfg!(test) { 16 } else { 1 << 14 };

/// The identity's index.
const ID: u8 = 0;

/// `COMPOSE[a][b]`: apply b, then a.
const COMPOSE: [[u8; 24]; 24] = {
    let mut t = [[0u8; 24]; 24];
    let mut a = 0;
    while a < 24 {
        let mut b = 0;
        while b < 24 {
            let (pa, pb) = (PERMS[a], PERMS[b]);
            t[a][b] = index_of([
                pa[pb[0] as usize],
                pa[pb[1] as usize],
                pa[pb[2] as usize],
                pa[pb[3] as usize],
            ]);
            b += 1;
        }
        a += 1;
    }
    t
};

const INVERSE: [u8; 24] = {
    let mut t = [0u8; 24];
    let mut a = 0;
    while a < 24 {
        let p = PERMS[a];
        let mut q = [0u8; 4];
        let mut s = 0;
        while s < 4 {
            q[p[s] as usize] = s as u8;
            s += 1;
        }
        t[a] = index_of(q);
        a += 1;
    }
    t
};

/// `FIXED[a]`: bit s set where a fixes s.
const FIXED: [u8; 24] = {
    let mut t = [0u8; 24];
    let mut a = 0;
    while a < 24 {
        let mut s = 0;
        while s < 4 {
            if PERMS[a][s] as usize == s {
                t[a] |= 1 << s;
            }
            s += 1;
        }
        a += 1;
    }
    t
};

/// `PULL[a][m]`: bit s set where bit `a[s]` of m is set (a mask over the
/// states of a face whose state is a(s), read back in the gauge of s).
const PULL: [[u8; 16]; 24] = {
    let mut t = [[0u8; 16]; 24];
    let mut a = 0;
    while a < 24 {
        let mut m = 0;
        while m < 16 {
            let mut s = 0;
            while s < 4 {
                if (m >> PERMS[a][s]) & 1 == 1 {
                    t[a][m] |= 1 << s;
                }
                s += 1;
            }
            m += 1;
        }
        a += 1;
    }
    t
};

/// `TRANSPORT[k][eg]`: the state map across edge k of a face into the
/// neighbour whose shared edge is its edge eg (as `partial::transport`).
const TRANSPORT: [[u8; 3]; 3] = {
    let mut t = [[0u8; 3]; 3];
    let mut k = 0;
    while k < 3 {
        let mut eg = 0;
        while eg < 3 {
            let mut p = [0u8; 4];
            p[0] = 1 + ((eg + 2) % 3) as u8;
            p[1 + (k + 2) % 3] = 0;
            p[1 + k] = 1 + ((eg + 1) % 3) as u8;
            p[1 + (k + 1) % 3] = 1 + eg as u8;
            t[k][eg] = index_of(p);
            eg += 1;
        }
        k += 1;
    }
    t
};

/// The state of a face for seed state s, given its permutation index.
#[inline]
pub(super) fn state(perm: u8, s: u8) -> u8 {
    PERMS[perm as usize][s as usize]
}

/// Components and their valid labelings.
pub(super) struct Labels {
    /// Component of each face, numbered in order of their lowest face (the
    /// numbering of [`Topology::face_components`]).
    pub comp: Vec<u32>,
    /// Per face: its state as a permutation of its component's seed state.
    pub perm: Vec<u8>,
    /// Per component: bit s set where seed state s is a valid labeling.
    pub valid: Vec<u8>,
    /// Per component: its one valid seed state, or [`LISTED`].
    pub chosen: Vec<u8>,
    /// Per face: its role where its component has one valid labeling, else
    /// `UNSET`.
    pub role: Vec<u8>,
}

/// A component with no valid labeling or several: its roles come from its
/// list of faces (the tie rule, or the partial labeler).
pub(super) const LISTED: u8 = u8::MAX;

/// The allowed states of face f alone (bit s).
#[inline]
fn local_mask(t: [u32; 3], a: [u32; 3], can_be_odd: &[bool]) -> u8 {
    let ok = [
        can_be_odd[t[0] as usize],
        can_be_odd[t[1] as usize],
        can_be_odd[t[2] as usize],
    ];
    let mut m = 0u8;
    if ok[0] && ok[1] && ok[2] && a[0] != NONE && a[1] != NONE && a[2] != NONE {
        m |= 1;
    }
    for c in 0..3 {
        if ok[(c + 1) % 3] && ok[(c + 2) % 3] && a[(c + 1) % 3] != NONE {
            m |= 1 << (1 + c);
        }
    }
    m
}

/// The root of x and x's permutation relative to it (path halving, which
/// keeps `parent[x] <= x`), in arrays that start at face `lo` (every face
/// on the path is at or above it).
#[inline]
fn find(parent: &mut [u32], rel: &mut [u8], lo: u32, mut x: u32) -> (u32, u8) {
    // Invariant: state(start) = perm(state(x)).
    let mut perm = ID;
    loop {
        let p = parent[(x - lo) as usize];
        if p == x {
            return (x, perm);
        }
        let pp = parent[(p - lo) as usize];
        if pp == p {
            return (p, COMPOSE[perm as usize][rel[(x - lo) as usize] as usize]);
        }
        let r = COMPOSE[rel[(x - lo) as usize] as usize][rel[(p - lo) as usize] as usize];
        rel[(x - lo) as usize] = r;
        parent[(x - lo) as usize] = pp;
        perm = COMPOSE[perm as usize][r as usize];
        x = pp;
    }
}

/// The union-find state of a range of faces `lo..lo + parent.len()`:
/// parent[f] <= f; rel[f]: f's state as a permutation of its parent's;
/// mask[r] for a root: its consistent states so far.
struct Sets<'a> {
    lo: u32,
    parent: &'a mut [u32],
    rel: &'a mut [u8],
    mask: &'a mut [u8],
}

/// Which corner of `h` is v (the shared edge of h starts there), branch-free.
#[inline(always)]
fn corner(h: [u32; 3], v: u32) -> usize {
    (h[1] == v) as usize + 2 * (h[2] == v) as usize
}

impl Sets<'_> {
    /// Joins the edge between f (its edge k) and g: links their roots, or
    /// narrows the root's mask when they already share one.
    #[inline]
    fn join(&mut self, tris: &[[u32; 3]], f: u32, k: usize, g: u32) {
        let tp = TRANSPORT[k][corner(tris[g as usize], tris[f as usize][(k + 1) % 3])];
        let (rf, pf) = find(self.parent, self.rel, self.lo, f);
        let (rg, pg) = find(self.parent, self.rel, self.lo, g);
        self.link(rf, pf, tp, rg, pg);
    }

    /// The edge whose transport is tp, between a face at permutation pf of
    /// root rf and one at pg of root rg.
    #[inline(always)]
    fn link(&mut self, rf: u32, pf: u8, tp: u8, rg: u32, pg: u8) {
        let lo = self.lo;
        // state(rg) = x(state(rf))
        let x = COMPOSE[INVERSE[pg as usize] as usize][COMPOSE[tp as usize][pf as usize] as usize];
        let (rfi, rgi) = ((rf - lo) as usize, (rg - lo) as usize);
        if rf == rg {
            self.mask[rfi] &= FIXED[x as usize];
        } else if rg < rf {
            let xi = INVERSE[x as usize];
            self.parent[rfi] = rg;
            self.rel[rfi] = xi;
            self.mask[rgi] &= PULL[xi as usize][self.mask[rfi] as usize];
        } else {
            self.parent[rgi] = rf;
            self.rel[rgi] = x;
            self.mask[rfi] &= PULL[x as usize][self.mask[rgi] as usize];
        }
    }

    /// Every face of the range in order: the edges to lower faces of the
    /// range, and each face's own constraints. Returns the edges to faces
    /// below the range (as `f << 2 | k`), in order, to be joined after.
    fn sweep(&mut self, tris: &[[u32; 3]], topo: &Topology, can_be_odd: &[bool]) -> Vec<u32> {
        const AHEAD: usize = 12;
        let lo = self.lo as usize;
        let hi = lo + self.parent.len();
        let mut below = Vec::new();
        for f in lo..hi {
            if let Some(ahead) = topo.adj.get(f + AHEAD) {
                for &g in ahead {
                    prefetch(tris, g as usize);
                    prefetch(self.parent, (g as usize).wrapping_sub(lo));
                }
            }
            let t = tris[f];
            let a = topo.adj[f];
            // f's root and permutation: f is untouched until its own edges
            // are joined here (edges to higher faces are joined from them).
            let (mut rf, mut pf) = (f as u32, ID);
            for k in 0..3 {
                let g = a[k];
                if g == NONE || g as usize >= f {
                    continue;
                }
                if (g as usize) < lo {
                    below.push((f as u32) << 2 | k as u32);
                    continue;
                }
                let tp = TRANSPORT[k][corner(tris[g as usize], t[(k + 1) % 3])];
                let (rg, pg) = find(self.parent, self.rel, self.lo, g);
                self.link(rf, pf, tp, rg, pg);
                if rg < rf {
                    // f's root joined rg's.
                    pf = COMPOSE[pf as usize][self.rel[rf as usize - lo] as usize];
                    rf = rg;
                }
            }
            // f's own constraints, in the gauge of its current root (moved
            // along with the root's mask when the root joins another).
            let local = local_mask(t, a, can_be_odd);
            self.mask[rf as usize - lo] &= PULL[pf as usize][local as usize];
        }
        below
    }
}

/// Every component's valid labelings (see the module doc), on up to
/// `threads` threads: the same result for every thread count.
///
/// Each thread sweeps its own range of faces (joining edges inside it);
/// then the edges between ranges are joined in order on the calling thread.
/// The roots (lowest faces), the masks, and the states of every valid
/// labeling do not depend on the order edges are joined in (a state that
/// every edge agrees with is the same along any path from the seed), so
/// neither does anything taken from them.
pub(super) fn labels(
    tris: &[[u32; 3]],
    topo: &Topology,
    can_be_odd: &[bool],
    threads: usize,
) -> Labels {
    let nf = tris.len();
    assert!(nf < 1 << 31, "face indices need the top bit");
    let threads = threads.min(nf / MIN_FACES_PER_THREAD).max(1);
    let mut parent: Vec<u32> = Vec::with_capacity(nf);
    crate::topology::hint_huge_pages(&parent);
    parent.extend(0..nf as u32);
    let mut rel = vec![ID; nf];
    let mut mask = vec![0xFu8; nf];
    let cuts: Vec<usize> = (0..=threads).map(|i| nf * i / threads).collect();
    let below: Vec<Vec<u32>> = {
        let mut parts = Vec::with_capacity(threads);
        let (mut p, mut r, mut m) = (&mut parent[..], &mut rel[..], &mut mask[..]);
        for i in 0..threads {
            let n = cuts[i + 1] - cuts[i];
            let (p0, p1) = std::mem::take(&mut p).split_at_mut(n);
            let (r0, r1) = std::mem::take(&mut r).split_at_mut(n);
            let (m0, m1) = std::mem::take(&mut m).split_at_mut(n);
            (p, r, m) = (p1, r1, m1);
            parts.push(std::sync::Mutex::new(Some(Sets {
                lo: cuts[i] as u32,
                parent: p0,
                rel: r0,
                mask: m0,
            })));
        }
        crate::parallel::each(threads, |i| {
            let mut sets = parts[i].lock().unwrap().take().unwrap();
            sets.sweep(tris, topo, can_be_odd)
        })
    };
    let mut sets = Sets {
        lo: 0,
        parent: &mut parent,
        rel: &mut rel,
        mask: &mut mask,
    };
    for fk in below.iter().flatten() {
        let (f, k) = (fk >> 2, (fk & 3) as usize);
        sets.join(tris, f, k, topo.adj[f as usize][k]);
    }
    // In face order every parent is already final: number the roots, give
    // every face its permutation relative to its root, and its role where
    // its component has exactly one valid labeling.
    let mut valid: Vec<u8> = Vec::new();
    let mut chosen: Vec<u8> = Vec::new();
    let mut perm = rel;
    let mut comp = parent;
    let mut role = mask;
    for f in 0..nf {
        let p = comp[f] as usize;
        let (c, pf) = if p == f {
            let m = role[f];
            valid.push(m);
            chosen.push(if m.count_ones() == 1 {
                m.trailing_zeros() as u8
            } else {
                LISTED
            });
            ((valid.len() - 1) as u32, ID)
        } else {
            // p < f: comp[p] and perm[p] are final.
            (comp[p], COMPOSE[perm[f] as usize][perm[p] as usize])
        };
        comp[f] = c;
        perm[f] = pf;
        let s = chosen[c as usize];
        role[f] = if s == LISTED { UNSET } else { state(pf, s) + 1 };
    }
    Labels {
        comp,
        perm,
        valid,
        chosen,
        role,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables() {
        for a in 0..24 {
            assert_eq!(COMPOSE[a][INVERSE[a] as usize], ID);
            assert_eq!(COMPOSE[ID as usize][a], a as u8);
            for s in 0..4u8 {
                let p = PERMS[a];
                assert_eq!(PERMS[INVERSE[a] as usize][p[s as usize] as usize], s);
            }
        }
        assert_eq!(PERMS[ID as usize], [0, 1, 2, 3]);
    }
}
