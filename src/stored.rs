//! What a copy's coordinates tell about how it was stored (binary, or text
//! written with so many significant digits or fixed decimals), and the bound
//! on each vertex's error that follows: the verifier's tolerance.
//!
//! A writer leaves its grid in the data: text with n significant digits puts
//! every coordinate on a grid that scales with it, n fixed decimals (OpenMesh's
//! OBJ writer) on one grid of 10^-n everywhere. A reading is taken only where
//! enough sampled coordinates could have contradicted it
//! ([`EVIDENCE`]), so unrelated binary data is never taken for text; and
//! where the data fits two writers, the bound covers both. Assuming a coarser
//! writer than the real one only widens the boxes (an edge may become
//! undecidable, never valid); assuming a finer one could flag a genuine copy,
//! which is what the readings below avoid: fixed decimals read back into
//! float32 looked like float32 (no floor), and one edge of a `digits:7` seal
//! of fandisk_remesh_51k read invalid.

use crate::params::{round_digits, Precision, VertexError};

/// Coordinates examined (evenly spread over the buffer).
const SAMPLE: usize = 4096;

/// A reading is taken only when at least this many sampled coordinates could
/// each have contradicted it with probability at least 3/4 (their storage
/// resolves the writer's grid four times over): unrelated binary data with
/// independent coordinates fits it by chance with probability at most about
/// 4^-16 (an argument from those chances, not a measurement).
const EVIDENCE: usize = 16;

/// Most fixed decimals examined.
const MAX_DECIMALS: i32 = 15;

/// Half a unit of the last decimal on each coordinate, as a vertex bound.
const HALF_UNIT_VERTEX: f64 = 0.5 * 1.732_050_807_568_877_2;

/// `x` printed with `d` fixed decimals and read back (as f64): the rounding
/// the seal's placements must survive and the verifier recognises.
#[inline]
pub(crate) fn fixed_decimal(x: f64, d: i32) -> f64 {
    let s = 10f64.powi(d);
    (x * s).round() / s
}

/// The sampled coordinates, and whether they are float32 values.
struct Sample {
    xs: Vec<f64>,
    f32: bool,
}

impl Sample {
    fn of(positions: &[[f64; 3]], precision: Precision) -> Sample {
        let n = 3 * positions.len();
        let step = (n / SAMPLE).max(1);
        let f32 = precision == Precision::F32
            || positions.iter().flatten().all(|&c| c as f32 as f64 == c);
        Sample {
            xs: positions.iter().flatten().step_by(step).copied().collect(),
            f32,
        }
    }

    /// The spacing of the stored type at x (its unit in the last place).
    fn ulp(&self, x: f64) -> f64 {
        if self.f32 {
            let b = (x as f32).abs().to_bits();
            (f32::from_bits(b + 1) - f32::from_bits(b)) as f64
        } else {
            let b = x.abs().to_bits();
            f64::from_bits(b + 1) - f64::from_bits(b)
        }
    }

    /// x as a writer printing `d` fixed decimals and a reader into the stored
    /// type give it back.
    fn fixed(&self, x: f64, d: i32) -> f64 {
        let y = fixed_decimal(x, d);
        if self.f32 {
            y as f32 as f64
        } else {
            y
        }
    }

    /// Whether x may have been written with `d` fixed decimals (always, where
    /// the stored type is coarser than that grid).
    fn fits_fixed(&self, x: f64, d: i32) -> bool {
        self.ulp(x) >= 10f64.powi(-d) || self.fixed(x, d) == x
    }

    /// Whether x, which fits `d` fixed decimals, could have contradicted
    /// them: its storage resolves the grid four times over, and it needs all
    /// `d` (a zero or a short value fits every coarser grid and tells nothing).
    fn tells_fixed(&self, x: f64, d: i32) -> bool {
        4.0 * self.ulp(x) <= 10f64.powi(-d) && (d == 0 || self.fixed(x, d - 1) != x)
    }

    /// The fewest fixed decimals every sampled coordinate fits, where enough
    /// of them tell ([`EVIDENCE`]); None otherwise.
    fn fixed_decimals(&self) -> Option<i32> {
        let d = (0..=MAX_DECIMALS).find(|&d| self.xs.iter().all(|&x| self.fits_fixed(x, d)))?;
        let told = self.xs.iter().filter(|&&x| self.tells_fixed(x, d)).count();
        (told >= EVIDENCE).then_some(d)
    }

    /// Whether enough sampled coordinates rule out a writer of `n`
    /// significant digits, given that every one fits `d` fixed decimals: such
    /// a writer prints more than `d` decimals below 10^(n-1-d), so each such
    /// coordinate (stored finely enough to show a further decimal) would fit
    /// `d` only where its further decimals happen to be zero.
    fn rules_out_significant(&self, n: u8, d: i32) -> bool {
        let below = 10f64.powi(n as i32 - 1 - d);
        let told = self
            .xs
            .iter()
            .filter(|&&x| x != 0.0 && x.abs() < below && 4.0 * self.ulp(x) <= 10f64.powi(-(d + 1)))
            .count();
        told >= EVIDENCE
    }

    /// Float32 data that reads like text of `n` significant digits: every
    /// sampled coordinate is the float nearest to such a decimal, and enough
    /// of them tell (their float32 spacing is a quarter of that decimal's, or
    /// finer, and they need all `n` digits).
    fn reads_like_digits(&self, n: u8) -> bool {
        if !self
            .xs
            .iter()
            .all(|&x| round_digits(x, n) as f32 as f64 == x)
        {
            return false;
        }
        let told = self
            .xs
            .iter()
            .filter(|&&x| {
                let grid = 10f64.powf(x.abs().log10().floor() + 1.0 - n as f64);
                x != 0.0 && 4.0 * self.ulp(x) <= grid && round_digits(x, n - 1) as f32 as f64 != x
            })
            .count();
        told >= EVIDENCE
    }
}

/// The precision verification assumes ([`crate::Mesh::effective_precision`]).
pub(crate) fn effective_precision(positions: &[[f64; 3]], precision: Precision) -> Precision {
    read_precision(&Sample::of(positions, precision))
}

fn read_precision(s: &Sample) -> Precision {
    if s.f32 {
        let six = s.xs.iter().all(|&x| round_digits(x, 6) as f32 as f64 == x)
            && s.xs.iter().any(|&x| round_digits(x, 6) != x);
        return if six {
            Precision::Digits(6)
        } else if s.reads_like_digits(7) {
            Precision::Digits(7)
        } else {
            Precision::F32
        };
    }
    (6..=15u8)
        .find(|&d| s.xs.iter().all(|&x| round_digits(x, d) == x))
        .map_or(Precision::F64, Precision::Digits)
}

/// The precision a copy is read at and its vertex error bound, for
/// `tolerance_factor` `factor`: the effective precision's
/// ([`Precision::error_model`]), with the absolute part replaced where the
/// coordinates read as fixed decimals (half a unit of their last decimal per
/// coordinate, on top of the arithmetic's roundings). Where those decimals
/// also rule out the significant digits the precision stands for (text of a
/// mesh near the origin, whose small coordinates carry no more decimals than
/// the rest), the copy is read at the decimals alone.
pub(crate) fn copy_error(
    positions: &[[f64; 3]],
    precision: Precision,
    factor: f64,
) -> (Precision, VertexError) {
    let s = Sample::of(positions, precision);
    let read = read_precision(&s);
    let model = read.error_model(factor);
    let Some(d) = s.fixed_decimals() else {
        return (read, model);
    };
    let half_unit = HALF_UNIT_VERTEX * 10f64.powi(-d);
    // The arithmetic before a text writer: float32, as for significant digits.
    let f32_arith = Precision::F32.tolerance(factor);
    match read {
        Precision::Digits(n) if s.rules_out_significant(n, d) => (
            Precision::Digits(d.clamp(1, 17) as u8),
            VertexError {
                arith: f32_arith,
                relative: 0.0,
                absolute: half_unit,
            },
        ),
        // Fixed decimals as fine as the digits' floor assumes, or finer
        // (a coarser grid would have been found): the floor gives way to them.
        Precision::Digits(n) => {
            let floor = if d >= n as i32 {
                half_unit
            } else {
                model.absolute.max(half_unit)
            };
            (
                read,
                VertexError {
                    absolute: floor,
                    ..model
                },
            )
        }
        // Binary data on a decimal grid: text read back into binary, whose
        // rounding adds to the binary bound.
        _ => (
            read,
            VertexError {
                arith: model.relative + model.arith,
                relative: 0.0,
                absolute: half_unit,
            },
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `n` pseudo-random points in the cube of half-side `r` about `c`.
    fn points(n: usize, c: f64, r: f64, seed: u64) -> Vec<[f64; 3]> {
        let mut s = seed;
        let mut next = move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| [0; 3].map(|_| c + r * (2.0 * next() - 1.0)))
            .collect()
    }

    fn as_f32(p: &[[f64; 3]]) -> Vec<[f64; 3]> {
        p.iter().map(|v| v.map(|x| x as f32 as f64)).collect()
    }

    fn fixed(p: &[[f64; 3]], d: i32) -> Vec<[f64; 3]> {
        let s = 10f64.powi(d);
        p.iter().map(|v| v.map(|x| (x * s).round() / s)).collect()
    }

    fn digits(p: &[[f64; 3]], n: u8) -> Vec<[f64; 3]> {
        p.iter().map(|v| v.map(|x| round_digits(x, n))).collect()
    }

    const FACTOR: f64 = 4.0;

    #[test]
    fn binary_data_reads_as_binary() {
        let p = as_f32(&points(3000, 0.0, 1.0, 1));
        assert_eq!(
            copy_error(&p, Precision::F32, FACTOR),
            (Precision::F32, Precision::F32.error_model(FACTOR))
        );
        // Far from the origin every float32 fits 7 fixed decimals (its
        // spacing is coarser): nothing tells, no reading.
        let p = as_f32(&points(3000, 50.0, 1.0, 2));
        assert_eq!(
            copy_error(&p, Precision::F32, FACTOR).1,
            Precision::F32.error_model(FACTOR)
        );
        // Zeros fit every grid and tell nothing (a planar mesh far out).
        let mut p = as_f32(&points(3000, 50.0, 1.0, 3));
        p.iter_mut().for_each(|v| v[2] = 0.0);
        assert_eq!(
            copy_error(&p, Precision::F32, FACTOR).1,
            Precision::F32.error_model(FACTOR)
        );
        let p = points(3000, 0.0, 1.0, 4);
        assert_eq!(copy_error(&p, Precision::F64, FACTOR).0, Precision::F64);
    }

    #[test]
    fn fixed_decimals_read_back_into_float32_add_half_a_unit() {
        // OpenMesh's OBJ at 7 decimals, read into float: the coordinates
        // beyond 1 have 8 significant digits, so no digits reading fits.
        let p = as_f32(&fixed(&points(3000, 0.0, 2.0, 5), 7));
        let (read, err) = copy_error(&p, Precision::F32, FACTOR);
        assert_eq!(read, Precision::F32);
        assert_eq!(err.absolute, HALF_UNIT_VERTEX * 1e-7);
        // Near the origin the bound is the half unit, not float32's.
        assert!(err.at(0.01) > 8.6e-8 && err.at(0.01) < 9e-8);
        assert!(err.at(1.0) >= Precision::F32.error_model(FACTOR).at(1.0) + 8.6e-8);
        // Read into f64 they fit 8 significant digits, which the coordinates
        // below 1 (8 decimals there) rule out: read at the 7 decimals.
        let p = fixed(&points(3000, 0.0, 2.0, 6), 7);
        let (read, err) = copy_error(&p, Precision::F64, FACTOR);
        assert_eq!(read, Precision::Digits(7));
        assert_eq!((err.relative, err.absolute), (0.0, HALF_UNIT_VERTEX * 1e-7));
        // Spread over [1, 10) alone, both writers fit: the larger bound.
        let p = fixed(&points(3000, 5.5, 4.4, 11), 7);
        let (read, err) = copy_error(&p, Precision::F64, FACTOR);
        assert_eq!(read, Precision::Digits(8));
        assert_eq!(err.absolute, HALF_UNIT_VERTEX * 1e-7);
    }

    #[test]
    fn a_mesh_near_the_origin_in_fixed_decimals_reads_at_its_decimals() {
        // Wholly within 0.1, 7 fixed decimals are at most 6 significant
        // digits; the coordinates below 0.01, which 6 digits would print with
        // 8 decimals, rule those out.
        let p = as_f32(&fixed(&points(3000, 0.0, 0.05, 7), 7));
        let (read, err) = copy_error(&p, Precision::F32, FACTOR);
        assert_eq!(read, Precision::Digits(7));
        assert_eq!(err.relative, 0.0);
        assert_eq!(err.absolute, HALF_UNIT_VERTEX * 1e-7);
        // 6 significant digits there stay 6 digits, floored.
        let p = as_f32(&digits(&points(3000, 0.0, 0.05, 8), 6));
        let (read, err) = copy_error(&p, Precision::F32, FACTOR);
        assert_eq!(read, Precision::Digits(6));
        assert!(err.absolute >= Precision::Digits(6).error_model(FACTOR).absolute);
    }

    #[test]
    fn seven_digit_text_in_float32_reads_as_seven_digits() {
        let p = as_f32(&digits(&points(3000, 0.0, 3.0, 9), 7));
        assert_eq!(
            effective_precision(&p, Precision::F32),
            Precision::Digits(7)
        );
        let p = as_f32(&digits(&points(3000, 0.0, 3.0, 10), 6));
        assert_eq!(
            effective_precision(&p, Precision::F32),
            Precision::Digits(6)
        );
    }

    #[test]
    fn a_text_floor_bounds_every_coordinate_off_by_half_a_unit() {
        for n in [6u8, 7] {
            let e = Precision::Digits(n).error_model(FACTOR);
            let worst = HALF_UNIT_VERTEX * 10f64.powi(-(n as i32));
            assert!(e.at(0.0) >= worst * (1.0 - 1e-12), "digits:{n}");
            // From sqrt(3)/10 on, the significant digits' bound covers it.
            assert!(e.at(0.2) >= worst + e.arith * 0.2);
        }
    }
}
