//! Scalar Costa scheme with M symbols (Eggers et al.), as used by the paper.
//!
//! For a primitive with step D (distance between two code words of one symbol)
//! and dither fraction d in [0, 1), the union of all code books is the lattice
//! `t_j = d * D + j * D / M`; code word j belongs to class `j mod M`, and a key
//! permutation maps classes to symbols. Only code words inside the primitive's
//! domain [lo, hi] exist (theta in [0, 90] deg, r >= 0, phi in [0, 180] deg), so
//! near a domain end the outermost code word's cell extends to the end.
//! Embedding moves x to `x + alpha * (q - x)` for the chosen code word q.

/// A set of symbols (M <= 256).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SymbolSet([u64; 4]);

impl SymbolSet {
    pub fn all(m: u32) -> SymbolSet {
        let mut s = SymbolSet::default();
        for i in 0..m {
            s.insert(i);
        }
        s
    }
    #[inline]
    pub fn insert(&mut self, s: u32) {
        self.0[(s >> 6) as usize] |= 1u64 << (s & 63);
    }
    #[inline]
    pub fn contains(&self, s: u32) -> bool {
        self.0[(s >> 6) as usize] & (1u64 << (s & 63)) != 0
    }
    #[inline]
    pub fn intersect(&self, o: &SymbolSet) -> SymbolSet {
        SymbolSet([
            self.0[0] & o.0[0],
            self.0[1] & o.0[1],
            self.0[2] & o.0[2],
            self.0[3] & o.0[3],
        ])
    }
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.0 == [0; 4]
    }
    pub fn len(&self) -> u32 {
        self.0.iter().map(|w| w.count_ones()).sum()
    }
}

/// The union lattice of one primitive for one dither value.
#[derive(Clone, Copy, Debug)]
pub struct Lattice {
    /// Spacing D / M.
    pub spacing: f64,
    /// Offset d * D.
    pub offset: f64,
    pub m: u32,
    /// Lowest and highest code-word index inside the domain.
    pub j_lo: i64,
    pub j_hi: i64,
}

impl Lattice {
    /// Lattice for step `d_step`, `m` symbols, dither fraction `dither`, domain [lo, hi]
    /// (`hi` may be infinite).
    pub fn new(d_step: f64, m: u32, dither: f64, lo: f64, hi: f64) -> Lattice {
        let spacing = d_step / m as f64;
        let offset = dither * d_step;
        let j_lo = ((lo - offset) / spacing).ceil() as i64;
        let j_hi = if hi.is_finite() {
            ((hi - offset) / spacing).floor() as i64
        } else {
            i64::MAX / 4
        };
        Lattice {
            spacing,
            offset,
            m,
            j_lo,
            j_hi,
        }
    }

    #[inline]
    pub fn value(&self, j: i64) -> f64 {
        self.offset + j as f64 * self.spacing
    }

    #[inline]
    pub fn class(&self, j: i64) -> u32 {
        j.rem_euclid(self.m as i64) as u32
    }

    /// Index of the nearest in-domain code word.
    #[inline]
    pub fn nearest(&self, x: f64) -> i64 {
        let j = ((x - self.offset) / self.spacing).round();
        // Clamp in f64 first so huge values cannot overflow the cast.
        let j = j.clamp(self.j_lo as f64, self.j_hi as f64) as i64;
        j.clamp(self.j_lo, self.j_hi)
    }

    /// Nearest in-domain code word of class `class` to x that is >= `floor`.
    pub fn nearest_of_class(&self, x: f64, class: u32, floor: f64) -> i64 {
        let m = self.m as i64;
        // Clamp in f64 first: a hostile coefficient must not overflow or loop.
        let base = ((x - self.offset) / self.spacing)
            .round()
            .clamp(-(1i64 << 60) as f64, (1i64 << 60) as f64) as i64;
        let mut j = base - (base - class as i64).rem_euclid(m);
        if (j + m) as f64 * self.spacing + self.offset - x < x - self.value(j) {
            j += m;
        }
        let lo = self.j_lo.max(
            ((floor - self.offset) / self.spacing)
                .ceil()
                .clamp(-(1i64 << 60) as f64, (1i64 << 60) as f64) as i64,
        );
        if j < lo {
            j += (lo - j + m - 1) / m * m;
        }
        if j > self.j_hi {
            j -= (j - self.j_hi + m - 1) / m * m;
        }
        j
    }

    /// Classes of every code word whose cell meets [lo, hi], as a bitmask over classes
    /// (all when the interval spans M cells or more).
    pub fn classes_in(&self, lo: f64, hi: f64) -> ClassRange {
        let a = self.nearest(lo);
        let b = self.nearest(hi);
        if b - a + 1 >= self.m as i64 {
            ClassRange::All
        } else {
            ClassRange::Span(a, b)
        }
    }

    /// Distance from x to its cell's nearer boundary, over half the spacing:
    /// 1 at the code word, 0 at a boundary. A domain end counts as no boundary.
    pub fn margin(&self, x: f64, j: i64) -> f64 {
        let q = self.value(j);
        let half = 0.5 * self.spacing;
        let d = x - q;
        let toward_next = if d >= 0.0 {
            j < self.j_hi
        } else {
            j > self.j_lo
        };
        if toward_next {
            (half - d.abs()) / half
        } else {
            1.0
        }
    }
}

/// Code-word indices met by an interval.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ClassRange {
    All,
    Span(i64, i64),
}

/// Symbols of the code words in a range, through the class -> symbol table.
pub fn symbols_of(range: ClassRange, lat: &Lattice, symbol_of_class: &[u32]) -> SymbolSet {
    match range {
        ClassRange::All => SymbolSet::all(lat.m),
        ClassRange::Span(a, b) => {
            let mut s = SymbolSet::default();
            for j in a..=b {
                s.insert(symbol_of_class[lat.class(j) as usize]);
            }
            s
        }
    }
}

/// Costa embedding: move x toward q by the compensation factor alpha.
#[inline]
pub fn compensate(x: f64, q: f64, alpha: f64) -> f64 {
    x + alpha * (q - x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_respects_the_domain() {
        let l = Lattice::new(60.0, 32, 0.3, 0.0, 90.0);
        assert!(l.value(l.j_lo) >= 0.0 && l.value(l.j_lo - 1) < 0.0);
        assert!(l.value(l.j_hi) <= 90.0 && l.value(l.j_hi + 1) > 90.0);
        assert_eq!(l.nearest(-5.0), l.j_lo);
        assert_eq!(l.nearest(95.0), l.j_hi);
        let j = l.nearest(45.0);
        assert!((l.value(j) - 45.0).abs() <= l.spacing / 2.0);
    }

    #[test]
    fn nearest_of_class_is_of_that_class_and_nearest() {
        let l = Lattice::new(0.012, 32, 0.77, 0.0, f64::INFINITY);
        for c in 0..32 {
            for &x in &[0.0, 0.001, 0.05, 0.3333, 1.7] {
                let j = l.nearest_of_class(x, c, 0.0);
                assert_eq!(l.class(j), c);
                assert!(l.value(j) >= 0.0);
                // No code word of this class is nearer.
                for k in [j - 32, j + 32] {
                    if l.value(k) >= 0.0 {
                        assert!((l.value(k) - x).abs() >= (l.value(j) - x).abs() - 1e-15);
                    }
                }
                let jf = l.nearest_of_class(x, c, 0.004);
                assert!(l.value(jf) >= 0.004);
            }
        }
    }

    #[test]
    fn compensated_value_decodes_to_its_code_word() {
        let l = Lattice::new(
            60f64.to_radians(),
            32,
            0.41,
            0.0,
            std::f64::consts::FRAC_PI_2,
        );
        for i in 0..1000 {
            let x = i as f64 * 0.0015707;
            let j = l.nearest(x);
            let y = compensate(x, l.value(j), 0.8);
            assert_eq!(l.nearest(y), j);
            assert!(l.margin(y, j) >= 0.8 - 1e-9);
        }
    }

    #[test]
    fn classes_in_counts_cells() {
        let l = Lattice::new(1.0, 8, 0.0, 0.0, 100.0);
        assert_eq!(l.classes_in(0.5, 0.5), ClassRange::Span(4, 4));
        assert_eq!(l.classes_in(0.49, 0.51), ClassRange::Span(4, 4));
        assert_eq!(l.classes_in(0.45, 0.56), ClassRange::Span(4, 4));
        assert_eq!(l.classes_in(0.55, 0.58), ClassRange::Span(4, 5));
        assert_eq!(l.classes_in(0.0, 2.0), ClassRange::All);
        let mut s = SymbolSet::default();
        s.insert(3);
        s.insert(200);
        assert!(s.contains(200) && !s.contains(2) && s.len() == 2);
    }
}
