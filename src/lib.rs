//! # meshseal
//!
//! Fragile watermarking for the authentication of semi-regular triangle meshes,
//! after Wang, Lavoué, Denis & Baskurt, *A Fragile Watermarking Scheme for
//! Authentication of Semi-regular Meshes* (Eurographics 2008, short paper).
//!
//! One lazy-wavelet analysis turns the fine mesh M0 into a coarse mesh M1 and one
//! wavelet coefficient c_i per coarse edge e_i. Two similarity-invariant
//! primitives per edge, the acute angle theta_i between c_i and e_i and the
//! ratio r_i = |c_i| / L_i, are quantized with key-dependent scalar Costa
//! schemes so that both encode the same symbol. Only odd vertices move (in the
//! paper's scheme; the default keyed scheme replaces the code book, see the
//! README, and also moves apart the coarse vertices of edges whose shapes
//! would read one code book).
//! Verification is blind: an edge is valid when its primitives still agree.
//!
//! ```
//! use meshseal::{seal, verify, KeySet, Mesh, Params};
//! # let mesh = meshseal::shapes::icosphere(2, 0.05, 7);
//! let keys = KeySet::from_secret([42; 32]);
//! let params = Params::default();
//! let mut sealed = mesh.clone();
//! let stats = seal(&mut sealed, &keys, &params).unwrap();
//! assert_eq!(stats.edges_sealed, 120);
//! assert!(verify(&sealed, &keys, &params).unwrap().authentic);
//! ```
//!
//! The C ABI (`include/meshseal.h`) is a thin layer in [`ffi`] over this API.

// Loops over the three coordinates index several arrays at once; iterators hide that.
#![allow(clippy::needless_range_loop)]

mod cellperm;
pub mod codebook;
pub mod error;
pub mod ffi;
pub mod frame;
pub mod identity;
pub mod keys;
pub mod mesh;
mod parallel;
pub mod params;
mod params_text;
pub mod primitives;
pub mod progress;
pub mod quantizer;
pub mod report;
pub mod seal;
pub mod shapes;
pub mod siphash;
mod stored;
pub mod subdivision;
pub mod topology;
pub mod verify;
pub mod wavelet;

pub use error::{Error, ErrorCode, Result};
pub use keys::KeySet;
pub use mesh::Mesh;
pub use params::{Normalization, Params, Precision, Primitives, Scheme, VertexError};
pub use report::{
    EdgeState, Provenance, Region, Report, SealStats, SealedMode, SettingsMismatch, Steps,
    StructureChange, Verdict,
};
pub use seal::{seal, seal_with, seal_with_payload, seal_with_progress, SealOptions};
pub use subdivision::{
    decompose, decompose_partial, CoarseEdge, Damage, DamageReason, Decomposition,
};
pub use topology::ShapeInfo;
pub use verify::{verify, verify_with_progress};

/// Library version, as in Cargo.toml.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// What [`info`] tells about a mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshInfo {
    pub vertices: usize,
    pub faces: usize,
    pub shape: ShapeInfo,
    /// The decomposition, or why there is none.
    pub decomposition: std::result::Result<DecompositionSummary, Error>,
}

/// Counts of a recovered decomposition.
#[derive(Clone, Debug, PartialEq)]
pub struct DecompositionSummary {
    pub even_vertices: usize,
    pub odd_vertices: usize,
    pub coarse_edges: usize,
    pub coarse_faces: usize,
    pub boundary_coarse_edges: usize,
    pub tie_broken_components: usize,
}

/// Shape counts and semi-regularity of a mesh. Errors only for meshes that are
/// not manifold or not consistently oriented; a non-semi-regular mesh is
/// reported in `decomposition`.
pub fn info(mesh: &Mesh) -> Result<MeshInfo> {
    let topo = topology::Topology::build(mesh.vertex_count(), mesh.triangles())?;
    let shape = topology::shape_info(mesh.vertex_count(), mesh.triangles(), &topo);
    let decomposition = subdivision::decompose_with(mesh, &topo).map(|d| DecompositionSummary {
        even_vertices: d.even_count(),
        odd_vertices: d.edges.len(),
        coarse_edges: d.edges.len(),
        coarse_faces: d.coarse_triangles.len(),
        boundary_coarse_edges: d.edges.iter().filter(|e| e.is_boundary()).count(),
        tie_broken_components: d.tie_broken_components,
    });
    Ok(MeshInfo {
        vertices: mesh.vertex_count(),
        faces: mesh.face_count(),
        shape,
        decomposition,
    })
}
