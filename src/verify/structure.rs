//! The whole-part checks of the keyed scheme: the mesh's components and
//! coarse edges against what the seal recorded in its header.

use crate::codebook::KeyedBook;
use crate::identity::{
    component_parts, parts_digest, parts_digest_of_counts, vertex_components, Part, SealHeader,
};
use crate::mesh::Mesh;
use crate::report::{EdgeState, StructureChange};
use crate::subdivision::Decomposition;

/// The structure changes of `mesh` (decomposed as `dec`, its edges judged
/// `state`) against header `h`. A component carries the seal when most of its
/// coarse edges are valid.
pub(crate) fn changes(
    mesh: &Mesh,
    dec: &Decomposition,
    state: &[EdgeState],
    h: &SealHeader,
    book: &KeyedBook,
    delta: &dyn Fn(u32) -> f64,
) -> Vec<StructureChange> {
    let (comp, count) = vertex_components(mesh.vertex_count(), mesh.triangles());
    let mut per = vec![(0usize, 0usize); count];
    for (e, s) in dec.edges.iter().zip(state) {
        let c = &mut per[comp[e.odd as usize] as usize];
        c.0 += 1;
        c.1 += (*s == EdgeState::Valid) as usize;
    }
    let carrying = per.iter().filter(|(n, v)| *n > 0 && 2 * v > *n).count();
    let comps = dec.components.min(0xffff);
    let recorded = h.components as usize;
    let mut out = Vec::new();
    if comps < recorded {
        out.push(StructureChange::ComponentsRemoved);
    }
    if carrying > recorded {
        out.push(StructureChange::ComponentsDuplicated);
    }
    if comps > recorded && comps > carrying {
        out.push(StructureChange::ComponentsAdded);
    }
    if comps == recorded {
        if dec.edges.len() as u32 != h.coarse_edges {
            out.push(StructureChange::EdgesChanged);
        } else {
            let odd: Vec<u32> = dec.edges.iter().map(|e| e.odd).collect();
            let parts =
                component_parts(&comp, &odd, &dec.coarse_triangles, mesh.positions(), delta);
            let replaced = if h.version < 3 {
                parts_digest_of_counts(&parts, book) != h.parts
            } else {
                replaced(&parts, h.parts, book)
            };
            if replaced {
                out.push(StructureChange::ComponentsReplaced);
            }
        }
    }
    out
}

/// Parts whose area bin is ambiguous (their share's error bound meets a bin
/// edge) read both bins; past this many, or a share across more than two
/// bins, the parts are not judged (no change is claimed that cannot be
/// shown: the edges are judged on their own).
const AMBIGUOUS_PARTS: usize = 8;

/// Whether no reading of the parts gives the digest the seal recorded.
fn replaced(parts: &[Part], recorded: u32, book: &crate::codebook::KeyedBook) -> bool {
    let ambiguous: Vec<usize> = (0..parts.len())
        .filter(|&i| parts[i].hi > parts[i].lo)
        .collect();
    if ambiguous.len() > AMBIGUOUS_PARTS || parts.iter().any(|p| p.hi > p.lo + 1) {
        return false;
    }
    let mut read: Vec<(u32, u32)> = parts.iter().map(|p| (p.edges, p.lo)).collect();
    for mask in 0..1u32 << ambiguous.len() {
        for (b, &i) in ambiguous.iter().enumerate() {
            read[i].1 = parts[i].lo + (mask >> b & 1);
        }
        if parts_digest(&read, book) == recorded {
            return false;
        }
    }
    true
}

/// The changes in words, for a report's reason.
pub(crate) fn describe(changes: &[StructureChange]) -> String {
    let words: Vec<&str> = changes
        .iter()
        .map(|c| match c {
            StructureChange::ComponentsRemoved => "a part deleted",
            StructureChange::ComponentsAdded => "a part added that does not carry this seal",
            StructureChange::ComponentsDuplicated => "a part duplicated",
            StructureChange::EdgesChanged => {
                "coarse edges deleted or added (faces, or a part replaced by a copy of another)"
            }
            StructureChange::ComponentsReplaced => {
                "a part replaced by another of another size or shape"
            }
        })
        .collect();
    words.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{KeySet, Params};

    /// The parts' doubt rule, as a keyless attacker would use it: an
    /// ambiguous part reads both of its bins and no more, an unrelated digest
    /// is a change, and past the bound on ambiguous parts nothing is claimed
    /// (the edges are still judged on their own).
    #[test]
    fn ambiguous_area_bins_read_both_and_no_more() {
        let book = KeyedBook::new(&KeySet::from_secret([3; 32]), &Params::default());
        let part = |edges, lo, hi| Part { edges, lo, hi };
        let parts = [part(40, 100, 101), part(20, 7, 7)];
        for bin in [100, 101] {
            let sealed = parts_digest(&[(40, bin), (20, 7)], &book);
            assert!(!replaced(&parts, sealed, &book), "bin {bin}");
        }
        for other in [(40, 102), (40, 99), (41, 100)] {
            let sealed = parts_digest(&[other, (20, 7)], &book);
            assert!(replaced(&parts, sealed, &book), "{other:?}");
        }
        // A share across three bins, or more ambiguous parts than the bound:
        // not judged.
        let wide = [part(40, 100, 102), part(20, 7, 7)];
        assert!(!replaced(&wide, parts_digest(&[(1, 1)], &book), &book));
        let many: Vec<Part> = (0..=AMBIGUOUS_PARTS as u32)
            .map(|i| part(i + 1, i, i + 1))
            .collect();
        assert!(!replaced(&many, parts_digest(&[(1, 1)], &book), &book));
    }
}
