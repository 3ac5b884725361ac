//! Edge and vertex adjacency of a triangle mesh, built with counting sorts (no
//! hash maps), and the manifold / orientation checks that need it.
//!
//! Everything here is linear in the number of corners whatever the valences:
//! a valid mesh goes through [`Topology::build`]'s fast path (one counting sort
//! of the corners by vertex, then each vertex's list on its own, with scans
//! bounded by [`SMALL_VALENCE`] or, above it, index maps); anything irregular
//! goes to a construction that sorts the half-edges by (low end, high end,
//! opposite vertex) with three counting sorts and names the problem.

use crate::error::{Error, Result};
use std::ops::Range;

/// Marks "no face" (a boundary) in adjacency arrays.
pub const NONE: u32 = u32::MAX;

/// Up to this valence a vertex's list is paired by scanning it (at most
/// `SMALL_VALENCE^2` comparisons, in registers); above it, through maps from
/// a neighbour to its entry, so the work per vertex stays linear in its valence.
const SMALL_VALENCE: usize = 16;

/// Below this many corners per thread a second thread costs more than it
/// saves (unit tests split small meshes too).
const MIN_CORNERS_PER_THREAD: usize = if cfg!(test) { 16 } else { 1 << 16 };

/// Face adjacency of a manifold, consistently oriented triangle mesh.
pub struct Topology {
    /// Vertex -> incident faces, CSR: faces of v are `vf[vf_start[v]..vf_start[v+1]]`,
    /// in increasing face order.
    pub vf_start: Vec<u32>,
    pub vf: Vec<u32>,
    /// `adj[f][k]`: the face across edge k of f (from corner k to corner k+1), or NONE.
    pub adj: Vec<[u32; 3]>,
}

impl Topology {
    /// Build adjacency; refuses duplicate faces, edges shared by more than two
    /// faces, inconsistent orientation and non-manifold vertices.
    ///
    /// When a mesh has several problems, the one reported does not depend on
    /// the face order: a duplicate face first (the lowest edge, then opposite
    /// vertex, holding two faces with the same three vertices), else an edge
    /// with more than two faces, else an edge traversed twice in the same
    /// direction (the lowest such edge each time), else the lowest
    /// non-manifold vertex. Time and memory are linear in the number of faces
    /// plus vertices, whatever the valences. Indices must be below
    /// `vertex_count` (as [`crate::Mesh`] guarantees); others panic.
    pub fn build(vertex_count: usize, tris: &[[u32; 3]]) -> Result<Topology> {
        Self::build_threads(vertex_count, tris, 1)
    }

    /// [`Topology::build`] on up to `threads` threads (the calling thread
    /// included; meshes under about 20K faces per thread use fewer): the
    /// same result, bit for bit, for every thread count. Irregular meshes
    /// are checked and reported on the calling thread alone.
    pub fn build_threads(
        vertex_count: usize,
        tris: &[[u32; 3]],
        threads: usize,
    ) -> Result<Topology> {
        match Self::build_fast(vertex_count, tris, threads) {
            Some(topo) => {
                debug_assert!(topo.adj == Self::build_checked(vertex_count, tris).unwrap().adj);
                Ok(topo)
            }
            None => Self::build_checked(vertex_count, tris),
        }
    }

    /// The fast path; `None` when the mesh is not a valid manifold, consistently
    /// oriented mesh (or might not be).
    ///
    /// One counting sort puts, per vertex v, an entry per incident face (in
    /// face order): the face and corner (`vf`, as `f << 2 | k` until the end)
    /// and the next and previous vertex of v in that face. Then each vertex's
    /// list alone gives: edge v -> next of entry i pairs with the entry j whose
    /// prev is that next (`succ[i] = j`, the next face around v); succ must be
    /// injective (else a directed edge v -> x occurs twice); and the faces
    /// around v form one fan (succ is one cycle through all entries, or one
    /// path from the entry without predecessor to the one without successor).
    /// A closed fan of two faces means two faces on the same three vertices (a
    /// duplicate face).
    fn build_fast(vertex_count: usize, tris: &[[u32; 3]], threads: usize) -> Option<Topology> {
        // Face and corner share one u32 (f << 2 | k) below.
        if tris.len() >= (1usize << 30) || vertex_count >= NONE as usize {
            return None;
        }
        let total = tris.len() * 3;
        let threads = threads.min(total / MIN_CORNERS_PER_THREAD).max(1);
        // Each pass below works on ranges of vertices, one per thread (a
        // thread streams all the faces and keeps the corners at its own
        // vertices), and writes only what belongs to them: the result does
        // not depend on the thread count.
        //
        // Counts per vertex, then inclusive prefix sums (the end of each list);
        // the scatter walks the faces backwards decrementing them, so the lists
        // come out in increasing face order and `vf_start[v]` ends as v's start.
        let mut vf_start = vec![0u32; vertex_count + 1];
        hint_huge_pages(&vf_start);
        let by_vertex: Vec<Range<usize>> = (0..threads)
            .map(|i| vertex_count * i / threads..vertex_count * (i + 1) / threads)
            .collect();
        let counts = Shared::new(&mut vf_start);
        let ok = crate::parallel::each(threads, |i| {
            let r = &by_vertex[i];
            let mut ok = true;
            for t in tris {
                // Out-of-range indices go to the checked path (which panics
                // as before).
                ok &= (t[0] != t[1]) & (t[1] != t[2]) & (t[2] != t[0]);
                ok &= (t[0].max(t[1]).max(t[2]) as usize) < vertex_count;
                for &v in t {
                    let v = v as usize;
                    if threads == 1 {
                        // One thread owns every vertex; an index out of
                        // range goes to the sentinel (and the checked path).
                        // SAFETY: no other thread.
                        unsafe { *counts.at(v.min(vertex_count)) += 1 };
                    } else if r.contains(&v) {
                        // SAFETY: v is in this thread's range, which no
                        // other thread touches.
                        unsafe { *counts.at(v) += 1 };
                    }
                }
            }
            ok
        });
        if ok.contains(&false) {
            return None;
        }
        let mut acc = 0u32;
        for c in vf_start[..vertex_count].iter_mut() {
            acc += *c;
            *c = acc;
        }
        vf_start[vertex_count] = acc;
        // Ranges of about equal corner counts for the scatter and the pairing.
        let ranges = split_by_corners(&vf_start[..vertex_count], threads);
        // Zeroed by the system on first touch (calloc'd), with the hint asked
        // before that touch.
        let mut vf = vec![0u32; total];
        hint_huge_pages(&vf);
        // (next, prev) vertex of v in the face of each entry (eight entries
        // of padding, so every list can be read as a window of 8).
        let mut np = vec![[0u32; 2]; total + 8];
        hint_huge_pages(&np);
        {
            let ends = Shared::new(&mut vf_start);
            let out = Shared::new(&mut vf);
            let out_np = Shared::new(&mut np);
            crate::parallel::each(threads, |i| {
                let r = &ranges[i];
                for (f, t) in tris.iter().enumerate().rev() {
                    for k in (0..3).rev() {
                        let v = t[k] as usize;
                        if threads == 1 || r.contains(&v) {
                            // SAFETY: v is in this thread's range, and so are
                            // the slots of v's list.
                            unsafe {
                                let end = ends.at(v);
                                *end -= 1;
                                *out.at(*end as usize) = (f as u32) << 2 | k as u32;
                                *out_np.at(*end as usize) = [t[NEXT[k]], t[PREV[k]]];
                            }
                        }
                    }
                }
            });
        }
        let mut adj = Vec::with_capacity(tris.len());
        hint_huge_pages(&adj);
        adj.resize(tris.len(), [NONE; 3]);
        {
            let out = Shared::new(&mut adj);
            let lists = Shared::new(&mut vf);
            let (vf_start, np) = (&vf_start, &np);
            let ok = crate::parallel::each(threads, |i| {
                let mut big = BigValence::default();
                for v in ranges[i].clone() {
                    let (s, e) = (vf_start[v] as usize, vf_start[v + 1] as usize);
                    // SAFETY: v's list belongs to this thread's range.
                    let fks = unsafe { lists.slice(s..e) };
                    let window: &[[u32; 2]; 8] = np[s..s + 8].try_into().unwrap();
                    if !pair_vertex(vertex_count, fks, &np[s..e], window, &out, &mut big) {
                        return false;
                    }
                }
                true
            });
            if ok.contains(&false) {
                return None;
            }
        }
        Some(Topology { vf_start, vf, adj })
    }

    /// The checked construction: linear in the corners whatever the valences,
    /// and names the problem of an invalid mesh (see [`Topology::build`] for
    /// which one when there are several). [`Topology::build`] falls back to it
    /// whenever its fast path sees anything irregular.
    ///
    /// Half-edges are sorted by (low end, high end, opposite vertex) with
    /// three stable counting sorts (so faces stay in increasing order within
    /// equal keys): the faces on one undirected edge are then contiguous, and
    /// two faces on the same three vertices are neighbours.
    fn build_checked(vertex_count: usize, tris: &[[u32; 3]]) -> Result<Topology> {
        let mut vf_start = vec![0u32; vertex_count + 1];
        for t in tris {
            for &v in t {
                vf_start[v as usize + 1] += 1;
            }
        }
        for v in 0..vertex_count {
            vf_start[v + 1] += vf_start[v];
        }
        let mut fill = vf_start.clone();
        let mut vf = vec![0u32; tris.len() * 3];
        for (f, t) in tris.iter().enumerate() {
            for &v in t {
                vf[fill[v as usize] as usize] = f as u32;
                fill[v as usize] += 1;
            }
        }
        drop(fill);

        // Half-edge h = 3 f + k goes from corner k to corner k + 1 of face f:
        // one record (low end, high end, opposite vertex, h) each.
        #[derive(Clone, Copy)]
        struct Half {
            lo: u32,
            hi: u32,
            opp: u32,
            h: usize,
        }
        let nh = tris.len() * 3;
        let mut order: Vec<Half> = (0..nh)
            .map(|h| {
                let t = &tris[h / 3];
                let (u, v) = (t[h % 3], t[(h + 1) % 3]);
                Half {
                    lo: u.min(v),
                    hi: u.max(v),
                    opp: t[(h + 2) % 3],
                    h,
                }
            })
            .collect();
        let mut tmp = order.clone();
        let mut count = vec![0usize; vertex_count + 1];
        let keys: [fn(&Half) -> u32; 3] = [|r| r.opp, |r| r.hi, |r| r.lo];
        for key in keys {
            count.iter_mut().for_each(|c| *c = 0);
            for r in &order {
                count[key(r) as usize + 1] += 1;
            }
            for v in 0..vertex_count {
                count[v + 1] += count[v];
            }
            for r in &order {
                let c = &mut count[key(r) as usize];
                tmp[*c] = *r;
                *c += 1;
            }
            std::mem::swap(&mut order, &mut tmp);
        }
        drop(tmp);
        drop(count);
        // Groups of half-edges on one undirected edge (a, b): [start, end) in `order`.
        let mut groups: Vec<(usize, usize, u32, u32)> = Vec::new();
        let mut i = 0;
        while i < nh {
            let s = i;
            let (a, b) = (order[s].lo, order[s].hi);
            while i < nh && order[i].lo == a && order[i].hi == b {
                i += 1;
            }
            groups.push((s, i, a, b));
        }
        for &(s, e, _, _) in &groups {
            for i in s + 1..e {
                let (g, h) = (order[i - 1], order[i]);
                if g.opp == h.opp {
                    return Err(Error::DuplicateFace {
                        first: g.h / 3,
                        second: h.h / 3,
                    });
                }
            }
        }
        if let Some(&(_, _, a, b)) = groups.iter().find(|&&(s, e, _, _)| e - s > 2) {
            return Err(Error::NonManifoldEdge { a, b });
        }
        let forward = |h: usize| tris[h / 3][h % 3] < tris[h / 3][(h + 1) % 3];
        if let Some(&(_, _, a, b)) = groups
            .iter()
            .find(|&&(s, e, _, _)| e - s == 2 && forward(order[s].h) == forward(order[s + 1].h))
        {
            return Err(Error::InconsistentOrientation { a, b });
        }
        let mut adj = vec![[NONE; 3]; tris.len()];
        for &(s, e, _, _) in &groups {
            if e - s == 2 {
                let (g, h) = (order[s].h, order[s + 1].h);
                adj[g / 3][g % 3] = (h / 3) as u32;
                adj[h / 3][h % 3] = (g / 3) as u32;
            }
        }
        let topo = Topology { vf_start, vf, adj };
        topo.check_vertex_fans(tris)?;
        Ok(topo)
    }

    /// Faces incident to vertex v.
    #[inline]
    pub fn faces_of(&self, v: u32) -> &[u32] {
        &self.vf[self.vf_start[v as usize] as usize..self.vf_start[v as usize + 1] as usize]
    }

    /// Every vertex's faces must form one fan (walk around it and count).
    fn check_vertex_fans(&self, tris: &[[u32; 3]]) -> Result<()> {
        let n = self.vf_start.len() - 1;
        for v in 0..n as u32 {
            let faces = self.faces_of(v);
            let Some(&f0) = faces.first() else { continue };
            let corner = |f: u32| tris[f as usize].iter().position(|&x| x == v).unwrap();
            // Walk forward across the edge leaving v, then backward if we hit a border.
            let mut count = 1usize;
            let mut f = f0;
            let mut closed = false;
            loop {
                let g = self.adj[f as usize][corner(f)];
                if g == NONE {
                    break;
                }
                if g == f0 {
                    closed = true;
                    break;
                }
                count += 1;
                f = g;
                if count > faces.len() {
                    break;
                }
            }
            if !closed {
                let mut f = f0;
                loop {
                    let g = self.adj[f as usize][(corner(f) + 2) % 3];
                    if g == NONE || g == f0 {
                        break;
                    }
                    count += 1;
                    f = g;
                    if count > faces.len() {
                        break;
                    }
                }
            }
            if count != faces.len() {
                return Err(Error::NonManifoldVertex { vertex: v });
            }
        }
        Ok(())
    }

    /// Connected components of faces (through shared edges): component id per face
    /// and the number of components, numbered in order of their lowest face.
    ///
    /// Union-find over the faces in index order (neighbours are mostly close in
    /// index, so this streams through `adj`), then a numbering pass in face
    /// order: the same ids as a flood fill started at each lowest unvisited face.
    pub fn face_components(&self) -> (Vec<u32>, usize) {
        let nf = self.adj.len();
        if nf >= 1 << 31 {
            return self.face_components_dfs();
        }
        // parent[f] <= f always (the root of a set is its lowest face).
        let mut parent: Vec<u32> = Vec::with_capacity(nf);
        hint_huge_pages(&parent);
        parent.extend(0..nf as u32);
        fn root(parent: &mut [u32], mut x: u32) -> u32 {
            while parent[x as usize] != x {
                let p = parent[x as usize];
                parent[x as usize] = parent[p as usize];
                x = p;
            }
            x
        }
        for f in 0..nf {
            for &g in &self.adj[f] {
                if g != NONE && (g as usize) < f {
                    let (rf, rg) = (root(&mut parent, f as u32), root(&mut parent, g));
                    if rf != rg {
                        let (lo, hi) = (rf.min(rg), rf.max(rg));
                        parent[hi as usize] = lo;
                    }
                }
            }
        }
        // Roots are the lowest faces of their sets and come first in face order,
        // so one pass numbers them in order and labels every face (top bit marks
        // an entry that already holds its label).
        let mut count = 0u32;
        for f in 0..nf {
            let p = parent[f] as usize;
            if p == f {
                parent[f] = count | (1 << 31);
                count += 1;
            } else {
                // p < f, so parent[p] is already a label.
                let mut q = p;
                while parent[q] & (1 << 31) == 0 {
                    q = parent[q] as usize;
                }
                parent[f] = parent[q];
            }
        }
        for c in parent.iter_mut() {
            *c &= !(1 << 31);
        }
        (parent, count as usize)
    }

    /// Flood-fill version of [`Topology::face_components`] (for face counts
    /// whose indices need the top bit).
    fn face_components_dfs(&self) -> (Vec<u32>, usize) {
        let nf = self.adj.len();
        let mut comp = vec![NONE; nf];
        let mut count = 0u32;
        let mut stack = Vec::new();
        for start in 0..nf {
            if comp[start] != NONE {
                continue;
            }
            comp[start] = count;
            stack.push(start as u32);
            while let Some(f) = stack.pop() {
                for &g in &self.adj[f as usize] {
                    if g != NONE && comp[g as usize] == NONE {
                        comp[g as usize] = count;
                        stack.push(g);
                    }
                }
            }
            count += 1;
        }
        (comp, count as usize)
    }
}

/// Asks Linux to back the buffer of `v` with transparent huge pages (a hint:
/// no contents change). Filling a fresh buffer of tens of MB otherwise takes
/// one page fault per 4 KiB, a large part of building a topology at 1M
/// vertices; where the system allows huge pages (`madvise` mode), one per
/// 2 MiB. Only the aligned interior of buffers of 4 MiB or more is advised;
/// pages already touched are left as they are. Public (hidden) for the CLI's
/// read buffers; not part of the library's API.
#[doc(hidden)]
pub fn hint_huge_pages<T>(v: &Vec<T>) {
    #[cfg(target_os = "linux")]
    {
        const HUGE: usize = 2 << 20;
        let bytes = v.capacity() * std::mem::size_of::<T>();
        if bytes >= 2 * HUGE {
            let p = v.as_ptr() as usize;
            let start = p.next_multiple_of(HUGE);
            let end = (p + bytes) / HUGE * HUGE;
            if end > start {
                // SAFETY: the range lies inside the vector's own allocation;
                // MADV_HUGEPAGE changes no contents, only how pages are backed.
                unsafe {
                    libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE);
                }
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = v;
}

/// Asks the CPU to fetch the cache line of `slice[i]` (a hint; nothing when
/// `i` is out of range or on other architectures): the passes over faces
/// that read their neighbours' data issue it a few faces ahead, so the
/// random reads overlap instead of stalling one after another.
#[inline(always)]
pub(crate) fn prefetch<T>(slice: &[T], i: usize) {
    #[cfg(target_arch = "x86_64")]
    if let Some(x) = slice.get(i) {
        // SAFETY: a prefetch of a valid address has no effect on memory.
        unsafe {
            std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(
                (x as *const T).cast(),
            )
        };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (slice, i);
}

/// A buffer written by several threads at disjoint indices (each pass says
/// which indices a thread owns); nothing reads an index another thread
/// writes during the pass.
struct Shared<T> {
    ptr: *mut T,
    len: usize,
}

// SAFETY: only used for writes at disjoint indices (see the passes).
unsafe impl<T: Send> Send for Shared<T> {}
unsafe impl<T: Send> Sync for Shared<T> {}

impl<T> Shared<T> {
    fn new(v: &mut [T]) -> Shared<T> {
        Shared {
            ptr: v.as_mut_ptr(),
            len: v.len(),
        }
    }

    /// # Safety
    /// No other thread uses index i during the pass.
    #[inline(always)]
    #[allow(clippy::mut_from_ref)]
    unsafe fn at(&self, i: usize) -> &mut T {
        assert!(i < self.len);
        &mut *self.ptr.add(i)
    }

    /// # Safety
    /// No other thread uses these indices during the pass.
    #[inline(always)]
    #[allow(clippy::mut_from_ref)]
    unsafe fn slice(&self, r: Range<usize>) -> &mut [T] {
        assert!(r.start <= r.end && r.end <= self.len);
        std::slice::from_raw_parts_mut(self.ptr.add(r.start), r.end - r.start)
    }
}

impl Shared<[u32; 3]> {
    /// Slot k of face f, given as `f << 2 | k`.
    ///
    /// # Safety
    /// No other thread uses this slot during the pass.
    #[inline(always)]
    unsafe fn set(&self, fk: u32, value: u32) {
        let f = (fk >> 2) as usize;
        assert!(f < self.len);
        self.ptr
            .cast::<u32>()
            .add(3 * f + (fk & 3) as usize)
            .write(value);
    }
}

/// `threads` contiguous vertex ranges with about equal numbers of corners,
/// from the inclusive prefix sums of the valences.
fn split_by_corners(ends: &[u32], threads: usize) -> Vec<Range<usize>> {
    let total = ends.last().copied().unwrap_or(0) as usize;
    let mut cuts = vec![0usize];
    for i in 1..threads {
        let want = (total * i / threads) as u32;
        cuts.push(
            ends.partition_point(|&e| e < want)
                .max(*cuts.last().unwrap()),
        );
    }
    cuts.push(ends.len());
    cuts.windows(2).map(|w| w[0]..w[1]).collect()
}

const NEXT: [usize; 3] = [1, 2, 0];
const PREV: [usize; 3] = [2, 0, 1];

/// Pairs the edges leaving one vertex, whose `f << 2 | k` entries are `fks`
/// and (next, prev) vertices `list` (the first 8 of them, or all and what
/// follows, in `window`); shifts the entries to plain faces. False when
/// anything is irregular.
#[inline]
fn pair_vertex(
    vertex_count: usize,
    fks: &mut [u32],
    list: &[[u32; 2]],
    window: &[[u32; 2]; 8],
    adj: &Shared<[u32; 3]>,
    big: &mut BigValence,
) -> bool {
    let n = fks.len();
    if n == 0 {
        return true;
    }
    let ok = if n <= 8 {
        let prev = Prev8::new(window, n);
        pair_small(fks, |i| prev.matching(list[i][0]), adj)
    } else if n <= SMALL_VALENCE {
        let mut prev = [NONE; SMALL_VALENCE];
        for (p, r) in prev.iter_mut().zip(list) {
            *p = r[1];
        }
        pair_small(fks, |i| eq_mask(&prev, list[i][0]), adj)
    } else {
        big.pair(vertex_count, fks, list, adj)
    };
    for fk in fks.iter_mut() {
        *fk >>= 2;
    }
    ok
}

/// Whether `succ` (the next entry around a vertex, NONE where the edge leaving
/// the vertex is a border) links all its entries into one fan: one cycle, or
/// (with exactly one border end) one path from `start`, the entry without a
/// predecessor. A cycle of two faces is a duplicate face, refused too.
#[inline]
fn one_fan(succ: &[u32], ends: usize, start: Option<usize>) -> bool {
    let n = succ.len();
    match (ends, start) {
        (0, _) => {
            if n == 2 {
                return false;
            }
            let (mut cur, mut count) = (0usize, 0usize);
            loop {
                cur = succ[cur] as usize;
                count += 1;
                if cur == 0 || count > n {
                    break;
                }
            }
            cur == 0 && count == n
        }
        (1, Some(start)) => {
            let (mut cur, mut count) = (start, 1usize);
            while succ[cur] != NONE {
                cur = succ[cur] as usize;
                count += 1;
                if count > n {
                    return false;
                }
            }
            count == n
        }
        _ => false,
    }
}

/// Bit j set where `a[j] == x` (fixed-size, branch-free).
#[inline(always)]
fn eq_mask<const N: usize>(a: &[u32; N], x: u32) -> u32 {
    let mut m = 0u32;
    for j in 0..N {
        m |= ((a[j] == x) as u32) << j;
    }
    m
}

/// The prevs of a list of at most 8 (next, prev) entries, read as a window
/// of 8 (entries from `n` on belong to other vertices and are ignored). On
/// x86_64 they stay in two SSE2 registers: storing them one by one and
/// loading them as vectors (what the compiler makes of an array) stalls on
/// every vertex.
struct Prev8 {
    #[cfg(target_arch = "x86_64")]
    lanes: [std::arch::x86_64::__m128i; 2],
    #[cfg(not(target_arch = "x86_64"))]
    lanes: [u32; 8],
}

impl Prev8 {
    #[inline(always)]
    fn new(window: &[[u32; 2]; 8], n: usize) -> Prev8 {
        debug_assert!(n <= 8);
        #[cfg(target_arch = "x86_64")]
        // SAFETY: SSE2 is part of x86_64; the four unaligned 16-byte loads
        // read exactly the 64 bytes of `window`.
        unsafe {
            use std::arch::x86_64::*;
            let p = window.as_ptr().cast::<__m128i>();
            let odd = |a: __m128i, b: __m128i| {
                _mm_castps_si128(_mm_shuffle_ps::<0b11_01_11_01>(
                    _mm_castsi128_ps(a),
                    _mm_castsi128_ps(b),
                ))
            };
            let lo = odd(_mm_loadu_si128(p), _mm_loadu_si128(p.add(1)));
            let hi = odd(_mm_loadu_si128(p.add(2)), _mm_loadu_si128(p.add(3)));
            // Lanes from n on become NONE (all ones), which matches no vertex.
            let nn = _mm_set1_epi32(n as i32);
            let ones = _mm_set1_epi32(-1);
            let pad_lo = _mm_xor_si128(_mm_cmplt_epi32(_mm_setr_epi32(0, 1, 2, 3), nn), ones);
            let pad_hi = _mm_xor_si128(_mm_cmplt_epi32(_mm_setr_epi32(4, 5, 6, 7), nn), ones);
            Prev8 {
                lanes: [_mm_or_si128(lo, pad_lo), _mm_or_si128(hi, pad_hi)],
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let mut lanes = [NONE; 8];
            for (p, r) in lanes.iter_mut().zip(&window[..n]) {
                *p = r[1];
            }
            Prev8 { lanes }
        }
    }

    /// Bit j set where prev j is `x`.
    #[inline(always)]
    fn matching(&self, x: u32) -> u32 {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: SSE2 is part of x86_64.
        unsafe {
            use std::arch::x86_64::*;
            let x = _mm_set1_epi32(x as i32);
            let lo = _mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(self.lanes[0], x)));
            let hi = _mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(self.lanes[1], x)));
            (lo | hi << 4) as u32
        }
        #[cfg(not(target_arch = "x86_64"))]
        eq_mask(&self.lanes, x)
    }
}

/// Pairs the edges leaving one vertex of valence <= [`SMALL_VALENCE`];
/// `fks` are its `f << 2 | k` entries and `matching(i)` the mask of the
/// entries whose prev is the next of entry i. Writes `adj` for those edges; false when anything is
/// irregular. A directed edge v -> x twice would give two entries the same
/// successor (or two border ends), so an injective successor map with one fan
/// also rules that out; a repeated prev is a repeated directed edge at the
/// other vertex, refused there.
#[inline(always)]
fn pair_small(fks: &[u32], matching: impl Fn(usize) -> u32, adj: &Shared<[u32; 3]>) -> bool {
    let n = fks.len();
    debug_assert!((1..=SMALL_VALENCE).contains(&n));
    let mut succ = [NONE; SMALL_VALENCE];
    let mut has_pred = 0u32;
    let mut ends = 0usize;
    for i in 0..n {
        let m = matching(i);
        let fk = fks[i];
        // SAFETY: slot (f, k) of an entry at this vertex belongs to it.
        if m == 0 {
            ends += 1;
            unsafe { adj.set(fk, NONE) };
        } else {
            let j = m.trailing_zeros();
            succ[i] = j;
            has_pred |= 1 << j;
            unsafe { adj.set(fk, fks[j as usize] >> 2) };
        }
    }
    if has_pred.count_ones() as usize + ends != n {
        return false;
    }
    let no_pred = !has_pred & (u32::MAX >> (32 - n));
    let start = (no_pred != 0).then(|| no_pred.trailing_zeros() as usize);
    one_fan(&succ[..n], ends, start)
}

/// The same for vertices of larger valence, through maps from a neighbour to
/// the entry whose next (or prev) it is: linear in the valence. The maps have
/// one slot per vertex of the mesh, are allocated at the first such vertex and
/// are reset after each.
#[derive(Default)]
struct BigValence {
    by_next: Vec<u32>,
    by_prev: Vec<u32>,
    succ: Vec<u32>,
    has_pred: Vec<bool>,
}

impl BigValence {
    fn pair(
        &mut self,
        vertex_count: usize,
        fks: &[u32],
        list: &[[u32; 2]],
        adj: &Shared<[u32; 3]>,
    ) -> bool {
        if self.by_next.is_empty() {
            self.by_next = vec![NONE; vertex_count];
            self.by_prev = vec![NONE; vertex_count];
        }
        let ok = self.pair_mapped(fks, list, adj);
        for &[x, p] in list {
            self.by_next[x as usize] = NONE;
            self.by_prev[p as usize] = NONE;
        }
        ok
    }

    fn pair_mapped(&mut self, fks: &[u32], list: &[[u32; 2]], adj: &Shared<[u32; 3]>) -> bool {
        let n = list.len();
        for (i, &[x, p]) in list.iter().enumerate() {
            let slot = &mut self.by_next[x as usize];
            if *slot != NONE {
                return false; // a repeated directed edge
            }
            *slot = i as u32;
            // A repeated prev is a repeated directed edge at that vertex, where
            // it is refused; here the first one is kept.
            let slot = &mut self.by_prev[p as usize];
            if *slot == NONE {
                *slot = i as u32;
            }
        }
        self.succ.clear();
        self.has_pred.clear();
        self.has_pred.resize(n, false);
        let mut ends = 0usize;
        for (i, &[x, _]) in list.iter().enumerate() {
            let j = self.by_prev[x as usize];
            let g = if j == NONE {
                ends += 1;
                NONE
            } else {
                self.has_pred[j as usize] = true;
                fks[j as usize] >> 2
            };
            // SAFETY: slot (f, k) of an entry at this vertex belongs to it.
            unsafe { adj.set(fks[i], g) };
            self.succ.push(j);
        }
        let start = self.has_pred.iter().position(|&p| !p);
        one_fan(&self.succ, ends, start)
    }
}

/// Counts that describe a mesh's shape (for `meshseal info` and reports).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ShapeInfo {
    pub components: usize,
    pub boundary_loops: usize,
    pub boundary_edges: usize,
    /// Sum of the genera of the components (orientable surfaces).
    pub genus: usize,
    pub euler_characteristic: i64,
}

/// Components, boundary loops and genus from a topology.
pub fn shape_info(vertex_count: usize, tris: &[[u32; 3]], topo: &Topology) -> ShapeInfo {
    let (comp, ncomp) = topo.face_components();
    let mut v_comp = vec![NONE; vertex_count];
    let mut per = vec![(0i64, 0i64, 0i64, 0i64); ncomp]; // V, E, F, boundary loops
    for (f, t) in tris.iter().enumerate() {
        let c = comp[f] as usize;
        per[c].2 += 1;
        for k in 0..3 {
            let v = t[k] as usize;
            if v_comp[v] == NONE {
                v_comp[v] = c as u32;
                per[c].0 += 1;
            }
            let g = topo.adj[f][k];
            // Count each interior edge once (from its lower face) and each boundary edge once.
            if g == NONE || (g as usize) > f {
                per[c].1 += 1;
            }
        }
    }
    // Boundary loops: follow boundary half-edges (u -> v) from v to its next boundary half-edge.
    let mut next_of = vec![NONE; vertex_count];
    let mut boundary_edges = 0;
    for (f, t) in tris.iter().enumerate() {
        for k in 0..3 {
            if topo.adj[f][k] == NONE {
                next_of[t[k] as usize] = t[(k + 1) % 3];
                boundary_edges += 1;
            }
        }
    }
    let mut seen = vec![false; vertex_count];
    for v in 0..vertex_count {
        if next_of[v] == NONE || seen[v] {
            continue;
        }
        let c = v_comp[v] as usize;
        per[c].3 += 1;
        let mut u = v;
        while !seen[u] {
            seen[u] = true;
            u = next_of[u] as usize;
            if u == NONE as usize {
                break;
            }
        }
    }
    let mut genus = 0;
    let mut euler = 0;
    let mut loops = 0;
    for &(v, e, f, b) in &per {
        let chi = v - e + f;
        euler += chi;
        loops += b as usize;
        let g2 = 2 - chi - b;
        if g2 > 0 {
            genus += (g2 / 2) as usize;
        }
    }
    ShapeInfo {
        components: ncomp,
        boundary_loops: loops,
        boundary_edges,
        genus,
        euler_characteristic: euler,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TET: [[u32; 3]; 4] = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]];

    #[test]
    fn closed_tetrahedron() {
        let t = Topology::build(4, &TET).unwrap();
        assert!(t.adj.iter().flatten().all(|&g| g != NONE));
        let info = shape_info(4, &TET, &t);
        assert_eq!(
            info,
            ShapeInfo {
                components: 1,
                boundary_loops: 0,
                boundary_edges: 0,
                genus: 0,
                euler_characteristic: 2
            }
        );
    }

    #[test]
    fn refusals() {
        let mut flipped = TET;
        flipped[1] = [0, 3, 1];
        assert!(matches!(
            Topology::build(4, &flipped),
            Err(Error::InconsistentOrientation { .. })
        ));
        let fin = [[0, 1, 2], [0, 1, 3], [1, 0, 4]];
        assert_eq!(
            Topology::build(5, &fin).err(),
            Some(Error::NonManifoldEdge { a: 0, b: 1 })
        );
        let fin = [[0, 1, 2], [1, 0, 3], [1, 0, 4]];
        assert!(matches!(
            Topology::build(5, &fin),
            Err(Error::NonManifoldEdge { a: 0, b: 1 })
        ));
        let dup = [[0, 1, 2], [1, 2, 0]];
        assert!(matches!(
            Topology::build(3, &dup),
            Err(Error::DuplicateFace { .. })
        ));
        // Two triangles touching at vertex 0 only: a bowtie.
        let bow = [[0, 1, 2], [0, 3, 4]];
        assert_eq!(
            Topology::build(5, &bow).err(),
            Some(Error::NonManifoldVertex { vertex: 0 })
        );
    }

    #[test]
    fn open_strip_info() {
        let tris = [[0, 1, 2], [2, 1, 3]];
        let t = Topology::build(4, &tris).unwrap();
        let i = shape_info(4, &tris, &t);
        assert_eq!(
            (i.components, i.boundary_loops, i.boundary_edges, i.genus),
            (1, 1, 4, 0)
        );
    }

    /// The fast path builds exactly what the reference path builds.
    #[test]
    fn fast_path_matches_reference() {
        use crate::shapes;
        let meshes = [
            shapes::icosphere(3, 0.05, 1),
            shapes::patch(4, 2, 0.1, 3),
            shapes::torus(6, 5, 2, 0.1, 4, true),
        ];
        for m in &meshes {
            let n = m.vertex_count();
            let rotated: Vec<[u32; 3]> = m
                .triangles()
                .iter()
                .rev()
                .map(|t| [t[1], t[2], t[0]])
                .collect();
            for tris in [m.triangles().to_vec(), rotated] {
                let fast = Topology::build_fast(n, &tris, 1).expect("valid mesh");
                for threads in [2, 3, 5] {
                    let par = Topology::build_fast(n, &tris, threads).expect("valid mesh");
                    assert_eq!(
                        (&par.vf_start, &par.vf, &par.adj),
                        (&fast.vf_start, &fast.vf, &fast.adj),
                        "{threads} threads"
                    );
                }
                let reference = Topology::build_checked(n, &tris).unwrap();
                assert_eq!(fast.vf_start, reference.vf_start);
                assert_eq!(fast.vf, reference.vf);
                assert_eq!(fast.adj, reference.adj);
                assert_eq!(fast.face_components(), fast.face_components_dfs());
            }
        }
        // Several components, numbered by lowest face, faces interleaved.
        let (a, b) = (shapes::icosphere(1, 0.05, 1), shapes::patch(2, 1, 0.1, 2));
        let u = shapes::union(&a, &shapes::union(&b, &a, [3.0, 0.0, 0.0]), [0.0, 3.0, 0.0]);
        let mut tris = u.triangles().to_vec();
        let n = tris.len();
        for i in 0..n / 2 {
            tris.swap(i, n - 1 - i * 2 % n);
        }
        let t = Topology::build(u.vertex_count(), &tris).unwrap();
        assert_eq!(t.face_components(), t.face_components_dfs());
        assert_eq!(t.face_components().1, 3);
        // Refusals all leave the fast path.
        for bad in [
            &[[0, 2, 1], [0, 3, 1], [1, 2, 3], [2, 0, 3]][..],
            &[[0, 1, 2], [1, 0, 3], [1, 0, 4]][..],
            &[[0, 1, 2], [1, 2, 0]][..],
            &[[0, 1, 2], [2, 1, 0]][..],
            &[[0, 1, 2], [0, 3, 4]][..],
        ] {
            for threads in [1, 2, 3] {
                assert!(Topology::build_fast(5, bad, threads).is_none());
            }
        }
    }

    /// Every order and rotation of the faces of a mesh gives the same error
    /// (duplicate faces: the same two faces at their new places).
    fn same_error_in_every_order(n: usize, tris: &[[u32; 3]], want: &Error) {
        fn perms(k: usize, a: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
            if k == a.len() {
                out.push(a.clone());
                return;
            }
            for i in k..a.len() {
                a.swap(k, i);
                perms(k + 1, a, out);
                a.swap(k, i);
            }
        }
        let mut orders = Vec::new();
        perms(0, &mut (0..tris.len()).collect(), &mut orders);
        for order in &orders {
            for rot in 0..3usize.pow(tris.len() as u32) {
                let t: Vec<[u32; 3]> = order
                    .iter()
                    .enumerate()
                    .map(|(i, &f)| {
                        let r = rot / 3usize.pow(i as u32) % 3;
                        let x = tris[f];
                        [x[r], x[(r + 1) % 3], x[(r + 2) % 3]]
                    })
                    .collect();
                // Face indices follow the faces to their new places.
                let want = match *want {
                    Error::DuplicateFace { first, second } => {
                        let at = |f| order.iter().position(|&g| g == f).unwrap();
                        let (a, b) = (at(first), at(second));
                        Error::DuplicateFace {
                            first: a.min(b),
                            second: a.max(b),
                        }
                    }
                    ref e => e.clone(),
                };
                let got = Topology::build(n, &t).err();
                assert_eq!(got, Some(want), "faces {t:?}");
                assert!(Topology::build_fast(n, &t, 1).is_none(), "faces {t:?}");
            }
        }
    }

    /// An edge with three or four faces is a non-manifold edge whatever the
    /// face order, also when two of them traverse it the same way.
    #[test]
    fn non_manifold_edge_in_every_face_order() {
        let e = Error::NonManifoldEdge { a: 0, b: 1 };
        same_error_in_every_order(5, &[[0, 1, 2], [0, 1, 3], [1, 0, 4]], &e);
        same_error_in_every_order(5, &[[0, 1, 2], [1, 0, 3], [1, 0, 4]], &e);
        same_error_in_every_order(5, &[[0, 1, 2], [0, 1, 3], [0, 1, 4]], &e);
        same_error_in_every_order(6, &[[0, 1, 2], [1, 0, 3], [0, 1, 4], [1, 0, 5]], &e);
        // Next to a closed tetrahedron, with a flipped fin face.
        let mut t = TET.to_vec();
        t.push([0, 2, 4]);
        same_error_in_every_order(5, &t, &Error::NonManifoldEdge { a: 0, b: 2 });
        let mut t = TET.to_vec();
        t.push([2, 0, 4]);
        same_error_in_every_order(5, &t, &Error::NonManifoldEdge { a: 0, b: 2 });
        // Duplicates and plain orientation errors keep their own variants.
        same_error_in_every_order(
            4,
            &[[0, 1, 2], [0, 2, 3], [2, 1, 0]],
            &Error::DuplicateFace {
                first: 0,
                second: 2,
            },
        );
        same_error_in_every_order(
            4,
            &[[0, 1, 2], [0, 1, 3]],
            &Error::InconsistentOrientation { a: 0, b: 1 },
        );
        same_error_in_every_order(
            7,
            &[[0, 1, 2], [0, 3, 4], [0, 5, 6]],
            &Error::NonManifoldVertex { vertex: 0 },
        );
    }

    /// A disc fan around vertex 0 with `n` faces (open if `open`).
    fn fan(n: u32, open: bool) -> Vec<[u32; 3]> {
        (1..=n)
            .filter(|&i| !(open && i == n))
            .map(|i| [0, i, i % n + 1])
            .collect()
    }

    /// Vertices of large valence go through the maps: same result as the
    /// checked path, and every irregularity still leaves the fast path.
    #[test]
    fn large_valences() {
        for n in [9u32, 16, 17, 40, 1000] {
            for open in [false, true] {
                let t = fan(n, open);
                let fast = Topology::build_fast(n as usize + 1, &t, 1).expect("a valid fan");
                let par = Topology::build_fast(n as usize + 1, &t, 3).expect("a valid fan");
                assert_eq!((&par.vf, &par.adj), (&fast.vf, &fast.adj));
                let reference = Topology::build_checked(n as usize + 1, &t).unwrap();
                assert_eq!(fast.vf_start, reference.vf_start);
                assert_eq!(fast.vf, reference.vf);
                assert_eq!(fast.adj, reference.adj);
                let v = n as usize + 1;
                let mut dup = t.clone();
                dup.push(t[3]);
                assert!(Topology::build_fast(v, &dup, 1).is_none());
                assert!(Topology::build_fast(v, &dup, 3).is_none());
                assert!(matches!(
                    Topology::build(v, &dup),
                    Err(Error::DuplicateFace { first: 3, .. })
                ));
                let mut flip = t.clone();
                flip[5].swap(1, 2);
                assert!(Topology::build_fast(v, &flip, 1).is_none());
                assert!(matches!(
                    Topology::build(v, &flip),
                    Err(Error::InconsistentOrientation { .. })
                ));
                // Two fans sharing vertex 0.
                let mut two = t.clone();
                two.extend(
                    fan(n, open)
                        .iter()
                        .map(|f| f.map(|x| if x == 0 { 0 } else { x + n })),
                );
                assert!(Topology::build_fast(2 * v - 1, &two, 1).is_none());
                assert_eq!(
                    Topology::build(2 * v - 1, &two).err(),
                    Some(Error::NonManifoldVertex { vertex: 0 })
                );
            }
        }
    }
}
