//! Parameters of the method, their presets and range checks.
//!
//! Two presets:
//! * [`Params::calibrated`] (the default): r normalised by a local length, a floor
//!   on |c|, and precision-aware verification. Silent under similarity transforms
//!   and float32 storage.
//! * [`Params::paper`]: exactly the parameters of Wang et al. 2008 (M = 32,
//!   D_theta = 60 deg, D_r = 0.004, alpha_theta = 0.80, alpha_r = 0.99,
//!   r = |c| / |e|, strict verification). Documented as NOT float32-safe.

use crate::error::{Error, Result};

/// sqrt(3): a vertex's Euclidean bound when each coordinate is off by at most 1.
const SQRT_3: f64 = 1.732_050_807_568_877_2;

/// Storage precision of positions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Precision {
    /// IEEE binary32 (what OpenMesh and MeshLab store).
    F32,
    /// IEEE binary64.
    F64,
    /// Text with this many significant decimal digits (6..=17), e.g. OpenMesh's
    /// default `write_mesh` (6) or vcglib/MeshLab's (7).
    Digits(u8),
}

impl Precision {
    /// Unit round-off: the largest relative error of one rounding.
    pub fn unit_roundoff(self) -> f64 {
        match self {
            Precision::F32 => f64::powi(2.0, -24),
            Precision::F64 => f64::powi(2.0, -53),
            Precision::Digits(n) => 0.5 * f64::powi(10.0, 1 - n as i32),
        }
    }

    /// The relative error bound of one vertex of a copy stored at this
    /// precision, `tolerance_factor` given (the keyed scheme's vertex
    /// tolerance, times |p|). Binary: `factor` roundings of its own (a
    /// transform computed at that precision, then stored). Text coarser than
    /// float32 (6 or 7 digits): one rounding to its digits, plus `factor`
    /// float32 roundings for the arithmetic of the transform before it was
    /// printed (a float32 pipeline such as OpenMesh's default mesh); rounding
    /// the printed digits again at the same placement changes nothing. Never
    /// more than `factor` roundings of its own digits. Finer text: as binary.
    pub fn tolerance(self, factor: f64) -> f64 {
        let (u, u32) = (self.unit_roundoff(), Precision::F32.unit_roundoff());
        match self {
            Precision::Digits(_) if u > u32 => (u + factor * u32).min(factor * u),
            _ => factor * u,
        }
    }

    /// The norm below which a text precision's vertex bound stops shrinking
    /// with |p| (in the coordinates' own units): its digits may be written as
    /// that many fixed decimals (OpenMesh's OBJ writer), as many significant
    /// digits from 0.1 to 1 and fewer below. n fixed decimals put each
    /// coordinate within half a unit of the n-th decimal, a vertex within
    /// sqrt(3)/2 of it (Euclidean), which is the relative bound of n digits at
    /// |p| = sqrt(3)/10. (The floor was 0.1, which bounded the worst vertex
    /// near the origin, every coordinate off by half a unit, a factor sqrt(3)
    /// too tight.) Binary: 0.
    pub fn error_floor(self) -> f64 {
        match self {
            Precision::Digits(_) => 0.1 * SQRT_3,
            _ => 0.0,
        }
    }

    /// The error bound of one vertex of a copy stored at this precision
    /// ([`VertexError`]): for text coarser than float32, the arithmetic's
    /// part of [`Precision::tolerance`] and the rounding to its digits,
    /// significant or fixed ([`Precision::error_floor`]); otherwise the whole
    /// tolerance, relative, floored the same way for text.
    pub fn error_model(self, factor: f64) -> VertexError {
        let (u, u32) = (self.unit_roundoff(), Precision::F32.unit_roundoff());
        let tol = self.tolerance(factor);
        match self {
            Precision::Digits(_) if u > u32 => VertexError {
                arith: tol - u,
                relative: u,
                absolute: u * self.error_floor(),
            },
            _ => VertexError {
                arith: 0.0,
                relative: tol,
                absolute: tol * self.error_floor(),
            },
        }
    }

    /// Round a coordinate to this precision.
    #[inline]
    pub fn round(self, x: f64) -> f64 {
        match self {
            Precision::F32 => x as f32 as f64,
            Precision::F64 => x,
            Precision::Digits(n) => round_digits(x, n),
        }
    }

    /// Short name: "f32", "f64", "digits:N".
    pub fn name(self) -> String {
        match self {
            Precision::F32 => "f32".into(),
            Precision::F64 => "f64".into(),
            Precision::Digits(n) => format!("digits:{n}"),
        }
    }
}

/// A bound on how far one stored vertex may be from where the transform put
/// it (Euclidean, in the coordinates' units), as a function of its norm:
/// `arith |p| + max(relative |p|, absolute)`. `arith` covers the roundings of
/// the transform's arithmetic; the writer's rounding is relative (significant
/// digits, or binary) or absolute (fixed decimals), and where either writer
/// could have produced the copy the larger bound is taken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VertexError {
    /// Relative bound of the arithmetic before the copy was written.
    pub arith: f64,
    /// Relative bound of the writer's rounding (significant digits).
    pub relative: f64,
    /// Absolute bound of the writer's rounding (fixed decimals).
    pub absolute: f64,
}

impl VertexError {
    /// The bound at norm `norm`.
    #[inline]
    pub fn at(&self, norm: f64) -> f64 {
        self.arith * norm + (self.relative * norm).max(self.absolute)
    }
}

/// x with `n` significant decimal digits, exactly as a text writer printing
/// `%.{n-1}e` and a correct reader give it back.
pub fn round_digits(x: f64, n: u8) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    format!("{:.*e}", n.saturating_sub(1) as usize, x)
        .parse()
        .unwrap_or(x)
}

/// Which code book the seal uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Scheme {
    /// Wang et al. 2008 as published: scalar Costa scheme per primitive,
    /// symbols that must agree, dithers by a public bin of gr. Kept so that the
    /// paper's figures stay reproducible; forgeable by a keyless attacker (see
    /// SECURITY.md).
    Paper,
    /// The default: a keyed pseudo-random valid set of density 1/M^2 over the
    /// joint cells of the coefficient's coordinates in a canonical frame, keyed
    /// by the edge's local shape and bound to the seal's identity
    /// ([`crate::codebook`], [`crate::identity`]).
    Keyed,
}

/// The length r = |c| / L is normalised by.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Normalization {
    /// L = |e_i| (the paper).
    EdgeLength = 0,
    /// L = mean length of the distinct coarse edges of e_i's incident coarse
    /// triangles (five inside, three on a boundary). Never far below |e_i| and
    /// robust on slivers.
    LocalMean = 1,
}

/// How many invariant primitives carry the symbol.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Primitives {
    /// theta and r (the paper): a random change escapes with about 1/M.
    Two = 2,
    /// theta, r and the azimuth phi: about 1/M^2.
    Three = 3,
}

/// All parameters of sealing and verification. The verifier must use the same
/// values as the sealer (they are part of the secret's context, not of the mesh).
#[derive(Clone, Debug, PartialEq)]
pub struct Params {
    /// The code book (keyed by default, or the paper's).
    pub scheme: Scheme,
    /// M, the number of symbols (2..=256). Keyed scheme: the valid density is
    /// 1/M^2, and M must be a power of two.
    pub symbols: u32,
    /// Keyed scheme: translation budget T in bounding-box diagonals. Stored
    /// copies stay decidable (authentic when unchanged) for every similarity
    /// that keeps every vertex within |p_sealed| + T diagonals of the origin.
    pub translation_budget: f64,
    /// Keyed scheme: quantisation step of each descriptor feature (the angles
    /// of an edge's coarse triangles and their dihedral angle, radians), in
    /// cells of that feature's own scale (its error bound at the translation
    /// budget is about a third of such a cell; see
    /// [`crate::codebook::KeyedBook::desc_keys`]): as fine as the tolerance
    /// allows, so that moving an even vertex (and fixing up the odd ones)
    /// changes the code books around it.
    pub descriptor_cells: f64,
    /// D_theta in degrees: distance between two code words of one symbol (0, 90].
    pub step_theta_deg: f64,
    /// D_r: distance between two code words of one symbol, in units of L (0, 1].
    pub step_r: f64,
    /// D_phi in degrees (three-primitive mode) (0, 180].
    pub step_phi_deg: f64,
    /// alpha_theta, compensation factor in [0.5, 1].
    pub alpha_theta: f64,
    /// alpha_r, compensation factor in [0.5, 1].
    pub alpha_r: f64,
    /// alpha_phi, compensation factor in [0.5, 1]. Like alpha_r it must exceed
    /// 1 - 1/M: phi is constrained to s_i, so its residual must stay in the cell.
    pub alpha_phi: f64,
    /// Number of bins of the dither look-up tables indexed by gr (1..=65536).
    pub bins: u32,
    /// Range of gr covered by the bins; values outside clamp to the end bins.
    pub gr_min: f64,
    pub gr_max: f64,
    /// What r is normalised by.
    pub normalization: Normalization,
    /// Smallest r the seal produces (|c| >= r_floor * L), so theta stays defined.
    pub r_floor: f64,
    /// Step ladder: 1 = always the steps above (the paper). n > 1 (calibrated: 8):
    /// the seal picks a level k in 0..n from M1's float32 precision budget and
    /// uses every step (and r_floor) times 2^-k, so coarse meshes, whose edges
    /// are long against the float grid, get finer steps and stay imperceptible;
    /// dense meshes stay at level 0. The level is a similarity-invariant function
    /// of M1 (even vertices, which sealing never moves): the verifier recomputes
    /// it, trying the neighbouring level too near a level boundary. See
    /// `seal::ladder_position`.
    pub step_levels: u32,
    /// Two primitives (paper) or three.
    pub primitives: Primitives,
    /// Precision the sealed positions are rounded to (and re-verified at).
    pub target_precision: Precision,
    /// Precision-aware verification: accept every code-word cell reachable by
    /// rounding the verified mesh's coordinates at its storage precision.
    pub precision_aware: bool,
    /// Threads for the per-edge work of seal and verify: 1 (the default) runs
    /// on the calling thread only, 0 uses every available core. The results do
    /// not depend on it.
    pub threads: u32,
    /// Safety factor on the rounding bound (how many roundings of a coordinate
    /// the verifier tolerates, e.g. a transform computed in float32).
    pub tolerance_factor: f64,
}

impl Default for Params {
    fn default() -> Self {
        Params::calibrated()
    }
}

impl Params {
    /// The float32-safe defaults (see the module docs and README's table).
    pub fn calibrated() -> Params {
        Params {
            scheme: Scheme::Keyed,
            translation_budget: 2.0,
            descriptor_cells: 1.5,
            symbols: 32,
            step_theta_deg: 15.0,
            step_r: 0.006,
            step_phi_deg: 7.5,
            alpha_theta: 0.80,
            alpha_r: 0.99,
            alpha_phi: 0.99,
            bins: 256,
            gr_min: 0.0,
            gr_max: 1.5,
            normalization: Normalization::LocalMean,
            r_floor: 0.002,
            step_levels: 8,
            primitives: Primitives::Three,
            target_precision: Precision::F32,
            precision_aware: true,
            tolerance_factor: 4.0,
            threads: 1,
        }
    }

    /// Exactly the paper's parameters (not float32-safe; see the docs).
    pub fn paper() -> Params {
        Params {
            scheme: Scheme::Paper,
            translation_budget: 0.0,
            descriptor_cells: 6.0,
            symbols: 32,
            step_theta_deg: 60.0,
            step_r: 0.004,
            step_phi_deg: 60.0,
            alpha_theta: 0.80,
            alpha_r: 0.99,
            alpha_phi: 0.99,
            bins: 256,
            gr_min: 0.0,
            gr_max: 1.5,
            normalization: Normalization::EdgeLength,
            r_floor: 0.0,
            step_levels: 1,
            primitives: Primitives::Two,
            target_precision: Precision::F64,
            precision_aware: false,
            tolerance_factor: 8.0,
            threads: 1,
        }
    }

    /// Check every range; the error names the parameter.
    pub fn validate(&self) -> Result<()> {
        fn bad(name: &'static str, reason: String) -> Result<()> {
            Err(Error::InvalidParameter { name, reason })
        }
        fn in_range(name: &'static str, v: f64, lo: f64, hi: f64, lo_open: bool) -> Result<()> {
            let ok = v.is_finite() && if lo_open { v > lo } else { v >= lo } && v <= hi;
            if ok {
                Ok(())
            } else {
                let l = if lo_open { "(" } else { "[" };
                bad(name, format!("{v} is outside {l}{lo}, {hi}]"))
            }
        }
        if !(2..=256).contains(&self.symbols) {
            return bad("symbols", format!("{} is outside [2, 256]", self.symbols));
        }
        if self.scheme == Scheme::Keyed && !self.symbols.is_power_of_two() {
            return bad(
                "symbols",
                format!("{} is not a power of two (keyed scheme)", self.symbols),
            );
        }
        in_range(
            "translation_budget",
            self.translation_budget,
            0.0,
            63.0,
            false,
        )?;
        in_range("descriptor_cells", self.descriptor_cells, 0.25, 1e6, false)?;
        if let Precision::Digits(n) = self.target_precision {
            if !(6..=17).contains(&n) {
                return bad(
                    "target_precision",
                    format!("digits:{n} is outside digits:6 .. digits:17"),
                );
            }
        }
        in_range("step_theta_deg", self.step_theta_deg, 1e-3, 90.0, false)?;
        in_range("step_r", self.step_r, 1e-7, 1.0, false)?;
        in_range("step_phi_deg", self.step_phi_deg, 1e-3, 180.0, false)?;
        in_range("alpha_theta", self.alpha_theta, 0.5, 1.0, false)?;
        in_range("alpha_r", self.alpha_r, 0.5, 1.0, false)?;
        in_range("alpha_phi", self.alpha_phi, 0.5, 1.0, false)?;
        if !(1..=65536).contains(&self.bins) {
            return bad("bins", format!("{} is outside [1, 65536]", self.bins));
        }
        in_range("gr_min", self.gr_min, 0.0, 1e6, false)?;
        if !(self.gr_max.is_finite() && self.gr_max > self.gr_min) {
            return bad(
                "gr_max",
                format!(
                    "{} must be finite and above gr_min = {}",
                    self.gr_max, self.gr_min
                ),
            );
        }
        in_range("r_floor", self.r_floor, 0.0, 0.5, false)?;
        if !(1..=16).contains(&self.step_levels) {
            return bad(
                "step_levels",
                format!("{} is outside [1, 16]", self.step_levels),
            );
        }
        if self.threads > 256 {
            return bad("threads", format!("{} is above 256", self.threads));
        }
        in_range("tolerance_factor", self.tolerance_factor, 1.0, 1e6, false)?;
        Ok(())
    }

    /// The fixed-step parameters of ladder level k (steps and floor times 2^-k).
    pub fn level(&self, k: u32) -> Params {
        let f = f64::powi(2.0, -(k as i32));
        Params {
            step_theta_deg: self.step_theta_deg * f,
            step_r: self.step_r * f,
            step_phi_deg: self.step_phi_deg * f,
            r_floor: self.r_floor * f,
            step_levels: 1,
            ..self.clone()
        }
    }

    /// D_theta in radians.
    pub fn step_theta(&self) -> f64 {
        self.step_theta_deg.to_radians()
    }

    /// D_phi in radians.
    pub fn step_phi(&self) -> f64 {
        self.step_phi_deg.to_radians()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_valid() {
        Params::calibrated().validate().unwrap();
        Params::paper().validate().unwrap();
    }

    #[test]
    fn paper_preset_is_the_papers() {
        let p = Params::paper();
        assert_eq!(p.symbols, 32);
        assert_eq!(p.step_theta_deg, 60.0);
        assert_eq!(p.step_r, 0.004);
        assert_eq!(p.alpha_theta, 0.80);
        assert_eq!(p.alpha_r, 0.99);
        assert_eq!(p.normalization, Normalization::EdgeLength);
    }

    #[test]
    fn ranges_are_checked() {
        type Case = (&'static str, Box<dyn Fn(&mut Params)>);
        let cases: Vec<Case> = vec![
            ("symbols", Box::new(|p| p.symbols = 1)),
            ("symbols", Box::new(|p| p.symbols = 257)),
            ("step_theta_deg", Box::new(|p| p.step_theta_deg = 0.0)),
            ("step_theta_deg", Box::new(|p| p.step_theta_deg = f64::NAN)),
            ("step_r", Box::new(|p| p.step_r = -1.0)),
            ("alpha_theta", Box::new(|p| p.alpha_theta = 0.2)),
            ("alpha_r", Box::new(|p| p.alpha_r = 1.5)),
            ("bins", Box::new(|p| p.bins = 0)),
            ("gr_max", Box::new(|p| p.gr_max = p.gr_min)),
            ("r_floor", Box::new(|p| p.r_floor = 0.9)),
            ("tolerance_factor", Box::new(|p| p.tolerance_factor = 0.5)),
            ("step_levels", Box::new(|p| p.step_levels = 0)),
            ("step_levels", Box::new(|p| p.step_levels = 17)),
        ];
        for (name, f) in cases {
            let mut p = Params::calibrated();
            f(&mut p);
            match p.validate() {
                Err(Error::InvalidParameter { name: n, .. }) => assert_eq!(n, name),
                other => panic!("{name}: expected InvalidParameter, got {other:?}"),
            }
        }
    }
}
