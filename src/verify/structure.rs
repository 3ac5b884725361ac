//! The whole-part checks of the keyed scheme: the mesh's components and
//! coarse edges against what the seal recorded in its header.

use crate::codebook::KeyedBook;
use crate::identity::{component_edge_counts, parts_digest, vertex_components, SealHeader};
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
            if parts_digest(&component_edge_counts(&comp, &odd), book) != h.parts {
                out.push(StructureChange::ComponentsReplaced);
            }
        }
    }
    out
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
            StructureChange::ComponentsReplaced => "a part replaced by another of another size",
        })
        .collect();
    words.join(", ")
}
