//! What verification returns, and what sealing returns.

use crate::params::{Precision, Primitives};
use crate::subdivision::CoarseEdge;

/// A connected set of invalid vertices on the fine mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct Region {
    /// Vertex indices (caller's order), ascending.
    pub vertices: Vec<u32>,
    pub bbox_min: [f64; 3],
    pub bbox_max: [f64; 3],
}

/// The result of [`crate::verify`].
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// True when every vertex is valid.
    pub authentic: bool,
    /// The primitives the parameters asked for.
    pub primitives: Primitives,
    /// The storage precision the tolerance assumed (see [`crate::Mesh::effective_precision`]).
    pub precision: Precision,
    /// Per vertex, in the caller's order.
    pub vertex_valid: Vec<bool>,
    /// Coarse edges (sorted by odd vertex), parallel to `edge_valid`.
    pub edges: Vec<CoarseEdge>,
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
    pub fn invalid_vertex_count(&self) -> usize {
        self.vertex_valid.iter().filter(|v| !**v).count()
    }
    pub fn invalid_edge_count(&self) -> usize {
        self.edge_valid.iter().filter(|v| !**v).count()
    }
    /// Invalid vertex indices, ascending.
    pub fn invalid_vertices(&self) -> Vec<u32> {
        (0..self.vertex_valid.len() as u32)
            .filter(|&v| !self.vertex_valid[v as usize])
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
    /// Coarse edges that carry the seal (one per odd vertex).
    pub edges_sealed: usize,
    /// Edges that needed more than the first placement to verify after rounding.
    pub edges_resealed: usize,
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
}
