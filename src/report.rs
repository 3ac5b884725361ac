//! What verification returns, and what sealing returns.

use crate::params::{Precision, Primitives, Scheme};
use crate::subdivision::CoarseEdge;

/// The three verdicts. Verification fails closed: `Authentic` only when every
/// coarse edge is decided valid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Verdict {
    /// Every edge decided valid, the seal's identity and structure recovered and matching.
    Authentic,
    /// Some edge decided invalid, or the structure recorded by the seal does not match.
    Tampered,
    /// No edge invalid, but some edge undecidable: the stored precision cannot
    /// carry the seal here (see [`Report::reason`]).
    Indeterminate,
}

/// The state of one coarse edge (and, by the dilation rule, of one vertex).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EdgeState {
    Valid,
    Invalid,
    /// Its tolerance box meets both valid and invalid cells, or too many cells.
    Undecidable,
}

/// What the seal recorded about the mesh that the verifier compared. A
/// component "carries the seal" when most of its coarse edges are valid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum StructureChange {
    /// Fewer connected components than sealed (a part deleted).
    ComponentsRemoved,
    /// More components than sealed, some of which do not carry the seal (a
    /// part added: unsealed, or sealed under another identity).
    ComponentsAdded,
    /// More components carry the seal than it recorded (a part duplicated).
    ComponentsDuplicated,
    /// As many components, but another number of coarse edges (faces deleted
    /// or added, or a part deleted and another of another size duplicated).
    EdgesChanged,
    /// As many components and coarse edges, but other parts than sealed:
    /// another multiset of (coarse-edge count, share of the coarse area) per
    /// part (coarse edges moved from one part to another, or a part deleted
    /// and another of the same size duplicated).
    ComponentsReplaced,
}

/// One seal identity seen in a verified mesh (keyed scheme), and how many
/// coarse edges are valid under it: provenance of the parts of a collage.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Provenance {
    pub identity: u64,
    pub edges: usize,
}

/// The verifier's settings are not the ones the mesh was sealed with (found
/// by trying the others when the given ones fail: [`crate::verify`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SettingsMismatch {
    /// Sealed with the keyed scheme (the calibrated preset), verified with the
    /// paper's: the report is the keyed scheme's (the stronger check).
    SealedKeyed,
    /// Sealed with the paper scheme (`Params::paper()`) with these primitives,
    /// verified with the keyed one: not authentic (the paper's code book is
    /// forgeable, so the keyed verifier never accepts it).
    SealedPaper(Primitives),
    /// Keyed scheme sealed with the calibrated defaults (M and descriptor
    /// cells), verified with other values: the report is the defaults'.
    SealedKeyedDefaults,
    /// Paper scheme: sealed with three primitives, verified with two. The
    /// report is the three-primitive check (never the weaker one asked for),
    /// except that an edge only the third primitive rejects is undecidable.
    SealedThreePrimitives,
    /// Paper scheme: sealed with two primitives, verified with three. The
    /// report is the three-primitive check asked for (not authentic: the seal
    /// cannot carry it).
    SealedTwoPrimitives,
}

impl SettingsMismatch {
    /// What the report's reason says.
    pub fn describe(self) -> &'static str {
        match self {
            SettingsMismatch::SealedKeyed => {
                "sealed with the keyed scheme (preset calibrated), not with the paper preset \
                 given: judged with the keyed scheme"
            }
            SettingsMismatch::SealedPaper(Primitives::Two) => {
                "sealed with the paper preset (2 primitives), not with the keyed scheme given: \
                 the paper's code book is forgeable, so it is never authentic here"
            }
            SettingsMismatch::SealedPaper(Primitives::Three) => {
                "sealed with the paper preset (3 primitives), not with the keyed scheme given: \
                 the paper's code book is forgeable, so it is never authentic here"
            }
            SettingsMismatch::SealedKeyedDefaults => {
                "sealed with the calibrated defaults (symbols, descriptor cells), not with the \
                 values given: judged with the defaults"
            }
            SettingsMismatch::SealedThreePrimitives => {
                "sealed with 3 primitives, verified with 2: judged with 3 (the seal's stronger \
                 check; an edge only the third primitive rejects is undecidable)"
            }
            SettingsMismatch::SealedTwoPrimitives => {
                "sealed with 2 primitives, verified with 3: the seal cannot carry the check asked \
                 for"
            }
        }
    }
}

/// The settings a seal recorded (recovered blindly by the verifier).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SealedMode {
    pub precision: Precision,
    pub translation_budget: u32,
    pub level: u32,
    pub components: u32,
    pub coarse_edges: u32,
}

/// A connected set of invalid (or undecidable) vertices on the fine mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct Region {
    /// Vertex indices (caller's order), ascending.
    pub vertices: Vec<u32>,
    pub bbox_min: [f64; 3],
    pub bbox_max: [f64; 3],
    /// True when no vertex of the region is invalid, only undecidable.
    pub undecidable: bool,
    /// Set when the region holds vertices whose subdivision connectivity is
    /// broken (faces missing, an irregular patch, a local connectivity change).
    pub damage: Option<crate::subdivision::DamageReason>,
}

/// The result of [`crate::verify`].
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// `verdict == Verdict::Authentic`.
    pub authentic: bool,
    pub verdict: Verdict,
    /// Why the verdict is not authentic when no single region says it: an
    /// indeterminate mesh's precision problem, a structure change, a wrong key.
    pub reason: Option<String>,
    /// The scheme the parameters asked for.
    pub scheme: Scheme,
    /// Per coarse edge (parallel to `edges`) and per vertex.
    pub edge_state: Vec<EdgeState>,
    pub vertex_state: Vec<EdgeState>,
    pub undecidable_edges: usize,
    /// Edges whose frame had two candidates (the two coarse triangles have the
    /// same area within the error bound): a symmetric configuration where a
    /// mirror of c cannot be told from c (keyed scheme).
    pub symmetric_edges: usize,
    /// The seal's identity, when recovered (keyed scheme).
    pub identity: Option<u64>,
    /// What the seal recorded about itself, when recovered.
    pub sealed: Option<SealedMode>,
    /// The payload, when one was sealed and it was recovered intact.
    pub payload: Option<Vec<u8>>,
    /// A payload was sealed but could not be recovered intact.
    pub payload_damaged: bool,
    /// Structure changes against what the seal recorded.
    pub structure_changes: Vec<StructureChange>,
    /// The identities seen (keyed scheme): first the recovered one with its
    /// valid edges, then other seals of the same key found among the invalid
    /// edges (read at the same cell level), each with the edges valid under
    /// it. Empty when no identity was recovered.
    pub provenance: Vec<Provenance>,
    /// Most edges fail with no spatial structure: not sealed with this key, or
    /// sealed with other settings.
    pub likely_wrong_key: bool,
    /// The verifier's settings (scheme, preset values, primitives) are not
    /// the seal's, which the verifier found by trying the others; named in
    /// [`Report::reason`] too. A mismatch is never a weaker check.
    pub settings_mismatch: Option<SettingsMismatch>,
    /// The primitives the parameters asked for.
    pub primitives: Primitives,
    /// The storage precision the tolerance assumed (see [`crate::Mesh::effective_precision`]).
    pub precision: Precision,
    /// Per vertex, in the caller's order.
    pub vertex_valid: Vec<bool>,
    /// Coarse edges (sorted by odd vertex), parallel to `edge_valid`.
    pub edges: Vec<CoarseEdge>,
    /// `edge_state == Valid`.
    pub edge_valid: Vec<bool>,
    /// The step-ladder level found (0 with a fixed-step preset) and its steps.
    pub step_level: u32,
    pub steps: Steps,
    /// Edges that were valid only thanks to the precision tolerance.
    pub edges_needing_tolerance: usize,
    /// Edges whose phi was skipped (three-primitive mode only).
    pub edges_without_phi: usize,
    /// Connected regions of invalid vertices, ordered by their lowest vertex.
    pub regions: Vec<Region>,
}

impl Report {
    pub fn vertex_count(&self) -> usize {
        self.vertex_valid.len()
    }
    pub fn coarse_edge_count(&self) -> usize {
        self.edge_valid.len()
    }
    /// Vertices decided invalid (undecidable ones are not counted).
    pub fn invalid_vertex_count(&self) -> usize {
        self.vertex_state
            .iter()
            .filter(|&&s| s == EdgeState::Invalid)
            .count()
    }
    /// Coarse edges decided invalid.
    pub fn invalid_edge_count(&self) -> usize {
        self.edge_state
            .iter()
            .filter(|&&s| s == EdgeState::Invalid)
            .count()
    }
    /// Vertices decided invalid, ascending.
    pub fn invalid_vertices(&self) -> Vec<u32> {
        self.vertices_in(EdgeState::Invalid)
    }
    /// Undecidable vertices, ascending.
    pub fn undecidable_vertices(&self) -> Vec<u32> {
        self.vertices_in(EdgeState::Undecidable)
    }
    fn vertices_in(&self, state: EdgeState) -> Vec<u32> {
        (0..self.vertex_state.len() as u32)
            .filter(|&v| self.vertex_state[v as usize] == state)
            .collect()
    }
}

/// Steps actually used by a seal (in the units of [`crate::Params`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Steps {
    pub theta_deg: f64,
    pub r: f64,
    pub phi_deg: f64,
}

impl Steps {
    pub fn of(p: &crate::Params) -> Steps {
        Steps {
            theta_deg: p.step_theta_deg,
            r: p.step_r,
            phi_deg: p.step_phi_deg,
        }
    }
}

/// The result of [`crate::seal`].
#[derive(Clone, Debug, PartialEq)]
pub struct SealStats {
    pub scheme: Scheme,
    /// The seal's random identity (keyed scheme; 0 for the paper scheme and
    /// for an anonymous seal).
    pub identity: u64,
    /// A keyed seal without identity, payload or structure record: the mesh is
    /// too small or too symmetric for the header to be recovered reliably.
    pub anonymous: bool,
    /// Translation budget sealed for, in diagonals (keyed scheme).
    pub translation_budget: f64,
    /// Side of a keyed cell, in units of an edge's local length (keyed scheme).
    pub cell_size: f64,
    /// Estimated sensitivity, over the bounding-box diagonal: the smallest
    /// amplitude of uniform noise per coordinate that the cells alone flag on
    /// 97% of the noised odd vertices ([`crate::seal`]'s estimate from a
    /// sample of the sealed coefficients' distances to their cells' faces).
    /// Conservative: the noise of the even vertices (a new descriptor key, a
    /// turned frame) flags more, and even vertices are flagged when any of
    /// their edges is. Infinite where the symbols are too few for any
    /// amplitude to reach 97%; 0 for the paper scheme.
    pub sensitivity: f64,
    /// Payload bytes embedded.
    pub payload_len: usize,
    /// Coarse edges that carry the header (identity, mode, structure), and
    /// those that carry the payload (keyed scheme, not anonymous). The others
    /// carry a value bound to the identity. Every edge carries one value, and
    /// all values have the same density of valid cells: the identity and the
    /// payload add no distortion by construction (EVALUATION.md measures it).
    pub header_edges: usize,
    pub payload_edges: usize,
    /// Edges with two candidate frames (see [`Report::symmetric_edges`]).
    pub symmetric_edges: usize,
    /// Coarse edges that carry the seal (one per odd vertex).
    pub edges_sealed: usize,
    /// Edges that needed more than the first placement to verify after rounding.
    pub edges_resealed: usize,
    /// Edges placed beyond the seal's reach rule (keyed scheme): their box at
    /// the budget grows with the coefficient faster than the rule allows (a
    /// thin coarse triangle, a vertex far out), so the seal searched only the
    /// cells whose box fits, at some cost in distortion. They are judged like
    /// every other edge (same cells, same valid density).
    pub edges_reach_limited: usize,
    /// Edges that carry phi (three-primitive mode).
    pub edges_with_phi: usize,
    /// Displacement of vertices over the bounding-box diagonal of the input.
    pub max_displacement: f64,
    pub rms_displacement: f64,
    pub mean_displacement: f64,
    /// The bounding-box diagonal of the input.
    pub diagonal: f64,
    /// Precision the output positions are exactly representable in.
    pub precision: Precision,
    pub primitives: Primitives,
    /// The step-ladder level chosen (0 with a fixed-step preset) and its steps:
    /// verification finds them by itself, nothing needs to be stored.
    pub step_level: u32,
    pub steps: Steps,
    /// Components whose decomposition came from the tie rule.
    pub tie_broken_components: usize,
    /// Keyed scheme: twin edges (whose descriptor read another edge's code
    /// book, so that a copy of one's coefficient would be valid in the other)
    /// whose coarse vertices the seal moved apart, summed over its rounds,
    /// and those left in the sealed mesh (at the level first tried): see
    /// `src/seal/twins.rs`.
    pub twin_edges_separated: usize,
    pub twin_edges_left: usize,
}
