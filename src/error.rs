//! One error type for the whole library. Every variant maps to one stable,
//! numbered C error code (see [`Error::code`]); the numbers never change meaning.

use std::fmt;

/// Stable numeric codes shared with the C ABI (`MESHSEAL_E_*`). 0 is success.
#[repr(i32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ErrorCode {
    Ok = 0,
    NullPointer = 1,
    InvalidHandle = 2,
    InvalidArgument = 3,
    BufferTooSmall = 4,
    EmptyMesh = 5,
    IndexOutOfRange = 6,
    DegenerateFace = 7,
    DuplicateFace = 8,
    NonFiniteCoordinate = 9,
    NonManifoldEdge = 10,
    NonManifoldVertex = 11,
    InconsistentOrientation = 12,
    UnreferencedVertex = 13,
    NotSemiRegular = 14,
    AmbiguousDecomposition = 15,
    ZeroLengthCoarseEdge = 16,
    InvalidParameter = 17,
    InvalidKey = 18,
    RandomSource = 19,
    SealFailed = 20,
    TooLarge = 21,
    Io = 22,
    Parse = 23,
    Cancelled = 24,
    Panic = 99,
}

impl ErrorCode {
    /// Every code, in numeric order (for tables and exhaustive tests).
    pub const ALL: [ErrorCode; 26] = [
        ErrorCode::Ok,
        ErrorCode::NullPointer,
        ErrorCode::InvalidHandle,
        ErrorCode::InvalidArgument,
        ErrorCode::BufferTooSmall,
        ErrorCode::EmptyMesh,
        ErrorCode::IndexOutOfRange,
        ErrorCode::DegenerateFace,
        ErrorCode::DuplicateFace,
        ErrorCode::NonFiniteCoordinate,
        ErrorCode::NonManifoldEdge,
        ErrorCode::NonManifoldVertex,
        ErrorCode::InconsistentOrientation,
        ErrorCode::UnreferencedVertex,
        ErrorCode::NotSemiRegular,
        ErrorCode::AmbiguousDecomposition,
        ErrorCode::ZeroLengthCoarseEdge,
        ErrorCode::InvalidParameter,
        ErrorCode::InvalidKey,
        ErrorCode::RandomSource,
        ErrorCode::SealFailed,
        ErrorCode::TooLarge,
        ErrorCode::Io,
        ErrorCode::Parse,
        ErrorCode::Cancelled,
        ErrorCode::Panic,
    ];

    /// Short stable name, e.g. `"not_semi_regular"`.
    pub fn name(self) -> &'static str {
        match self {
            ErrorCode::Ok => "ok",
            ErrorCode::NullPointer => "null_pointer",
            ErrorCode::InvalidHandle => "invalid_handle",
            ErrorCode::InvalidArgument => "invalid_argument",
            ErrorCode::BufferTooSmall => "buffer_too_small",
            ErrorCode::EmptyMesh => "empty_mesh",
            ErrorCode::IndexOutOfRange => "index_out_of_range",
            ErrorCode::DegenerateFace => "degenerate_face",
            ErrorCode::DuplicateFace => "duplicate_face",
            ErrorCode::NonFiniteCoordinate => "non_finite_coordinate",
            ErrorCode::NonManifoldEdge => "non_manifold_edge",
            ErrorCode::NonManifoldVertex => "non_manifold_vertex",
            ErrorCode::InconsistentOrientation => "inconsistent_orientation",
            ErrorCode::UnreferencedVertex => "unreferenced_vertex",
            ErrorCode::NotSemiRegular => "not_semi_regular",
            ErrorCode::AmbiguousDecomposition => "ambiguous_decomposition",
            ErrorCode::ZeroLengthCoarseEdge => "zero_length_coarse_edge",
            ErrorCode::InvalidParameter => "invalid_parameter",
            ErrorCode::InvalidKey => "invalid_key",
            ErrorCode::RandomSource => "random_source",
            ErrorCode::SealFailed => "seal_failed",
            ErrorCode::TooLarge => "too_large",
            ErrorCode::Io => "io",
            ErrorCode::Parse => "parse",
            ErrorCode::Cancelled => "cancelled",
            ErrorCode::Panic => "panic",
        }
    }

    /// The code for a raw number, if it is one of ours.
    pub fn from_i32(v: i32) -> Option<ErrorCode> {
        ErrorCode::ALL.iter().copied().find(|c| *c as i32 == v)
    }
}

/// Everything that can go wrong. The message says what and where (indices are
/// 0-based, in the caller's order).
#[derive(Clone, Debug, PartialEq)]
pub enum Error {
    /// A required pointer was NULL (C ABI only).
    NullPointer(&'static str),
    /// A handle was NULL-free but not of the expected type, or already freed (C ABI only).
    InvalidHandle(&'static str),
    /// An argument outside its documented domain (C ABI and CLI).
    InvalidArgument(String),
    /// A caller buffer is shorter than the data to copy.
    BufferTooSmall { needed: usize, given: usize },
    /// No vertices or no triangles.
    EmptyMesh,
    /// `triangle` refers to vertex `index`, but only `vertex_count` exist.
    IndexOutOfRange {
        triangle: usize,
        index: u32,
        vertex_count: usize,
    },
    /// A triangle repeats a vertex.
    DegenerateFace { triangle: usize },
    /// Two triangles use the same three vertices.
    DuplicateFace { first: usize, second: usize },
    /// A coordinate is NaN or infinite.
    NonFiniteCoordinate { vertex: usize },
    /// More than two triangles share edge (a, b).
    NonManifoldEdge { a: u32, b: u32 },
    /// The triangles around a vertex form more than one fan.
    NonManifoldVertex { vertex: u32 },
    /// Two triangles traverse edge (a, b) in the same direction.
    InconsistentOrientation { a: u32, b: u32 },
    /// A vertex is used by no triangle.
    UnreferencedVertex { vertex: usize },
    /// No 1-to-4 subdivision structure; the reason says why.
    NotSemiRegular(String),
    /// Several decompositions are valid and no order-free rule separates them.
    AmbiguousDecomposition(String),
    /// A coarse edge whose two even end points coincide.
    ZeroLengthCoarseEdge { a: u32, b: u32 },
    /// A parameter outside its range.
    InvalidParameter { name: &'static str, reason: String },
    /// A key that is not 32 bytes / 64 hex digits.
    InvalidKey(String),
    /// The operating system's random source failed.
    RandomSource(String),
    /// Sealing could not reach a mesh that verifies at the target precision.
    SealFailed(String),
    /// A count that overflows what the library can index (u32) or allocate.
    TooLarge(String),
    /// File input/output (CLI).
    Io(String),
    /// Malformed file (CLI), with the position in the message.
    Parse(String),
    /// The progress callback asked to stop; nothing was changed.
    Cancelled,
    /// A Rust panic was caught at the C boundary (a bug: please report it).
    Panic(String),
}

impl Error {
    /// The stable code of this error.
    pub fn code(&self) -> ErrorCode {
        match self {
            Error::NullPointer(_) => ErrorCode::NullPointer,
            Error::InvalidHandle(_) => ErrorCode::InvalidHandle,
            Error::InvalidArgument(_) => ErrorCode::InvalidArgument,
            Error::BufferTooSmall { .. } => ErrorCode::BufferTooSmall,
            Error::EmptyMesh => ErrorCode::EmptyMesh,
            Error::IndexOutOfRange { .. } => ErrorCode::IndexOutOfRange,
            Error::DegenerateFace { .. } => ErrorCode::DegenerateFace,
            Error::DuplicateFace { .. } => ErrorCode::DuplicateFace,
            Error::NonFiniteCoordinate { .. } => ErrorCode::NonFiniteCoordinate,
            Error::NonManifoldEdge { .. } => ErrorCode::NonManifoldEdge,
            Error::NonManifoldVertex { .. } => ErrorCode::NonManifoldVertex,
            Error::InconsistentOrientation { .. } => ErrorCode::InconsistentOrientation,
            Error::UnreferencedVertex { .. } => ErrorCode::UnreferencedVertex,
            Error::NotSemiRegular(_) => ErrorCode::NotSemiRegular,
            Error::AmbiguousDecomposition(_) => ErrorCode::AmbiguousDecomposition,
            Error::ZeroLengthCoarseEdge { .. } => ErrorCode::ZeroLengthCoarseEdge,
            Error::InvalidParameter { .. } => ErrorCode::InvalidParameter,
            Error::InvalidKey(_) => ErrorCode::InvalidKey,
            Error::RandomSource(_) => ErrorCode::RandomSource,
            Error::SealFailed(_) => ErrorCode::SealFailed,
            Error::TooLarge(_) => ErrorCode::TooLarge,
            Error::Io(_) => ErrorCode::Io,
            Error::Parse(_) => ErrorCode::Parse,
            Error::Cancelled => ErrorCode::Cancelled,
            Error::Panic(_) => ErrorCode::Panic,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::NullPointer(what) => write!(f, "{what} must not be NULL"),
            Error::InvalidHandle(what) => {
                write!(f, "{what} is not a live handle of the expected type (wrong type or already freed)")
            }
            Error::InvalidArgument(m) => write!(f, "invalid argument: {m}"),
            Error::BufferTooSmall { needed, given } => {
                write!(f, "buffer too small: {needed} elements needed, {given} given")
            }
            Error::EmptyMesh => write!(f, "empty mesh: it needs at least one vertex and one triangle"),
            Error::IndexOutOfRange { triangle, index, vertex_count } => write!(
                f,
                "triangle {triangle} refers to vertex {index}, but the mesh has {vertex_count} vertices"
            ),
            Error::DegenerateFace { triangle } => {
                write!(f, "triangle {triangle} repeats a vertex")
            }
            Error::DuplicateFace { first, second } => {
                write!(f, "triangles {first} and {second} use the same three vertices")
            }
            Error::NonFiniteCoordinate { vertex } => {
                write!(f, "vertex {vertex} has a NaN or infinite coordinate")
            }
            Error::NonManifoldEdge { a, b } => {
                write!(f, "edge ({a}, {b}) is shared by more than two triangles")
            }
            Error::NonManifoldVertex { vertex } => write!(
                f,
                "vertex {vertex} is non-manifold: its triangles form more than one fan"
            ),
            Error::InconsistentOrientation { a, b } => write!(
                f,
                "two triangles traverse edge ({a}, {b}) in the same direction: the orientation is inconsistent"
            ),
            Error::UnreferencedVertex { vertex } => {
                write!(f, "vertex {vertex} is used by no triangle")
            }
            Error::NotSemiRegular(m) => write!(f, "not a semi-regular mesh: {m}"),
            Error::AmbiguousDecomposition(m) => write!(f, "ambiguous decomposition: {m}"),
            Error::ZeroLengthCoarseEdge { a, b } => write!(
                f,
                "coarse edge ({a}, {b}) has zero length: its end points coincide"
            ),
            Error::InvalidParameter { name, reason } => {
                write!(f, "invalid parameter {name}: {reason}")
            }
            Error::InvalidKey(m) => write!(f, "invalid key: {m}"),
            Error::RandomSource(m) => write!(f, "random source failed: {m}"),
            Error::SealFailed(m) => write!(f, "sealing failed: {m}"),
            Error::TooLarge(m) => write!(f, "too large: {m}"),
            Error::Io(m) => write!(f, "{m}"),
            Error::Parse(m) => write!(f, "{m}"),
            Error::Cancelled => write!(f, "cancelled by the progress callback; nothing was changed"),
            Error::Panic(m) => write!(f, "internal panic (a bug, please report it): {m}"),
        }
    }
}

impl std::error::Error for Error {}

/// Shorthand used throughout the crate.
pub type Result<T> = std::result::Result<T, Error>;
