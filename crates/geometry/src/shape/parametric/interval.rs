//! Conservative ranges of sin, cos and products over intervals, for bounding a parametric
//! surface over a rectangle of its domain (interval arithmetic, Moore 1966). Used only at build
//! time, in f64; every result is widened by a few f64 ulps so that the rounding of `sin`/`cos`
//! cannot make a bound too tight.

/// A closed interval `[lo, hi]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Interval {
    pub lo: f64,
    pub hi: f64,
}

/// Relative widening applied to every trigonometric range (libm's sin/cos are within 1 ulp).
const WIDEN: f64 = 4.0 * f64::EPSILON;

impl Interval {
    pub fn new(a: f64, b: f64) -> Interval {
        Interval {
            lo: a.min(b),
            hi: a.max(b),
        }
    }

    fn widened(self) -> Interval {
        let w = WIDEN * self.lo.abs().max(self.hi.abs()).max(1.0);
        Interval {
            lo: self.lo - w,
            hi: self.hi + w,
        }
    }

    pub fn add(self, o: Interval) -> Interval {
        Interval {
            lo: self.lo + o.lo,
            hi: self.hi + o.hi,
        }
        .widened()
    }

    pub fn scale(self, k: f64) -> Interval {
        Interval::new(self.lo * k, self.hi * k).widened()
    }

    pub fn mul(self, o: Interval) -> Interval {
        let c = [
            self.lo * o.lo,
            self.lo * o.hi,
            self.hi * o.lo,
            self.hi * o.hi,
        ];
        let lo = c.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = c.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Interval { lo, hi }.widened()
    }

    pub fn mid(self) -> f64 {
        0.5 * (self.lo + self.hi)
    }

    pub fn half_width(self) -> f64 {
        0.5 * (self.hi - self.lo)
    }
}

/// Ranges of `sin θ` and `cos θ` for `θ ∈ [a, b]`: the endpoint values plus every extremum
/// `kπ/2` inside the interval.
pub(crate) fn sin_cos_range(a: f64, b: f64) -> (Interval, Interval) {
    let (sa, ca) = a.sin_cos();
    let (sb, cb) = b.sin_cos();
    let mut s = Interval::new(sa, sb);
    let mut c = Interval::new(ca, cb);
    let half_pi = std::f64::consts::FRAC_PI_2;
    let first = (a / half_pi).ceil() as i64;
    let last = (b / half_pi).floor() as i64;
    for k in first..=last.min(first + 4) {
        // sin(kπ/2), cos(kπ/2) exactly.
        let (sk, ck) = match k.rem_euclid(4) {
            0 => (0.0, 1.0),
            1 => (1.0, 0.0),
            2 => (0.0, -1.0),
            _ => (-1.0, 0.0),
        };
        s = Interval {
            lo: s.lo.min(sk),
            hi: s.hi.max(sk),
        };
        c = Interval {
            lo: c.lo.min(ck),
            hi: c.hi.max(ck),
        };
    }
    (s.widened(), c.widened())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trig_ranges_contain_samples() {
        let cases = [
            (-1.6, 0.3),
            (0.1, 0.2),
            (1.0, 7.5),
            (-0.01, 0.01),
            (3.0, 3.3),
        ];
        for (a, b) in cases {
            let (s, c) = sin_cos_range(a, b);
            for k in 0..=1000 {
                let x = a + (b - a) * k as f64 / 1000.0;
                assert!(s.lo <= x.sin() && x.sin() <= s.hi, "sin({x}) outside {s:?}");
                assert!(c.lo <= x.cos() && x.cos() <= c.hi, "cos({x}) outside {c:?}");
            }
        }
    }

    #[test]
    fn products_contain_products() {
        let a = Interval::new(-1.0, 2.0);
        let b = Interval::new(-3.0, 0.5);
        let p = a.mul(b);
        assert!(p.lo <= -6.0 && p.hi >= 3.0, "{p:?}");
    }
}
