//! Provenance: which seals of the same key a mesh holds parts of. The edges
//! invalid under the recovered identity are read again as if they were a
//! mesh of their own: where they carry another seal's header, that identity
//! is recovered from them and the edges valid under it are counted.

use crate::identity::Recovered;
use crate::report::{EdgeState, Provenance};

/// At most this many identities are reported.
const MAX_IDENTITIES: usize = 8;
/// Fewest invalid edges read for another identity (a header has ~20 chunks,
/// carried by a quarter of the edges).
const MIN_EDGES: usize = 64;

/// Looks for a seal not yet seen (the predicate) among a set of edges: its
/// identity, and which of the edges are valid under it.
pub(super) type OtherSeal<'a> =
    dyn Fn(&[usize], &dyn Fn(u64) -> bool) -> Option<(u64, Vec<bool>)> + 'a;

/// The identities of a judged mesh: `main` with its valid edges first, then
/// others found among the invalid edges. `other` looks for a seal other than
/// those already seen (the predicate) among a set of edges, at any cell level,
/// and says which of the edges are valid under it.
pub(super) fn trace(state: &[EdgeState], main: &Recovered, other: &OtherSeal) -> Vec<Provenance> {
    let mut out = vec![Provenance {
        identity: main.header.id,
        edges: super::valid_count(state),
    }];
    let mut rest: Vec<usize> = (0..state.len())
        .filter(|&i| state[i] == EdgeState::Invalid)
        .collect();
    while out.len() < MAX_IDENTITIES && rest.len() >= MIN_EDGES {
        let seen = |id: u64| out.iter().any(|p| p.identity == id);
        let Some((identity, ok)) = other(&rest, &seen) else {
            break;
        };
        let edges = ok.iter().filter(|&&b| b).count();
        if edges == 0 {
            break;
        }
        out.push(Provenance { identity, edges });
        rest = rest
            .into_iter()
            .zip(ok)
            .filter(|(_, b)| !b)
            .map(|(i, _)| i)
            .collect();
    }
    out
}
