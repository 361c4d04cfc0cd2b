//! Floating-point error bounds (pbrt-v4 §6.8, "Managing Rounding Error").

/// Half an ulp of 1.0 in f32: the relative error bound of one correctly rounded operation,
/// `fl(a∘b) = (a∘b)(1 ± ε_m)` (pbrt-v4 `MachineEpsilon`, util/float.h).
pub const MACHINE_EPSILON: f32 = f32::EPSILON * 0.5;

/// `γ_n = n·ε_m / (1 − n·ε_m)`: bounds the relative error of `n` chained f32 operations
/// (Higham 2002, used throughout pbrt-v4 as `gamma(n)`).
#[inline]
pub fn gamma(n: i32) -> f32 {
    let n_eps = n as f32 * MACHINE_EPSILON;
    n_eps / (1.0 - n_eps)
}

/// `a·b − c·d` with one rounding error of the result only (Kahan's algorithm via two FMAs,
/// pbrt-v4 `DifferenceOfProducts`, util/math.h). Immune to the cancellation of the naive form.
#[inline]
pub fn difference_of_products(a: f32, b: f32, c: f32, d: f32) -> f32 {
    let cd = c * d;
    let err = (-c).mul_add(d, cd);
    let dop = a.mul_add(b, -cd);
    dop + err
}

/// The next f32 toward +∞ (pbrt `NextFloatUp`) for finite `v`: one integer step on the bit
/// pattern (−0 is treated as +0). Spawned-ray origins are always finite, so the NaN/∞ checks of
/// `f32::next_up` are not needed on this path; ∞ and NaN are still returned unchanged.
#[inline]
pub fn next_float_up(v: f32) -> f32 {
    if !v.is_finite() {
        return v;
    }
    let bits = (v + 0.0).to_bits(); // −0 + 0 = +0
    f32::from_bits(if v >= 0.0 { bits + 1 } else { bits - 1 })
}

/// An f32 at every class boundary: both zeros, the smallest subnormals and a larger one, the
/// smallest normals, ±1, a large value and the extremes, both infinities, NaNs of both signs
/// and other payloads. The inputs of the workspace's bit-level float tests.
pub const EDGE_VALUES: [f32; 19] = [
    0.0,
    -0.0,
    f32::from_bits(1),
    f32::from_bits(0x8000_0001),
    -2.5e-40,
    f32::MIN_POSITIVE,
    -f32::MIN_POSITIVE,
    1.0,
    -1.0,
    3.0e38,
    f32::MAX,
    f32::MIN,
    f32::INFINITY,
    f32::NEG_INFINITY,
    f32::NAN,
    -f32::NAN,
    f32::from_bits(0x7fc0_0001),
    f32::from_bits(0x7fc0_1234),
    f32::from_bits(0xffff_ffff),
];

/// The next f32 toward −∞ (pbrt `NextFloatDown`) for finite `v`.
#[inline]
pub fn next_float_down(v: f32) -> f32 {
    -next_float_up(-v)
}

/// `x > 0 && x.is_finite()` on the bits (the positive subnormals and normals): LLVM compiles
/// the float form to a classification of a dozen instructions (a light's incidence and a
/// shadow ray's length test it per vertex).
#[inline(always)]
pub fn positive_finite(x: f32) -> bool {
    x.to_bits().wrapping_sub(1) < f32::MAX.to_bits()
}

/// `x >= 0 && x.is_finite()` on the bits: `+0` up to `f32::MAX`, and `−0`.
#[inline(always)]
pub fn non_negative_finite(x: f32) -> bool {
    let bits = x.to_bits();
    bits <= f32::MAX.to_bits() || bits == (-0.0f32).to_bits()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bit tests decide as the float tests do, at every class boundary.
    #[test]
    fn bit_tests_are_the_float_tests() {
        for x in EDGE_VALUES {
            assert_eq!(positive_finite(x), x > 0.0 && x.is_finite(), "{x:e}");
            assert_eq!(non_negative_finite(x), x >= 0.0 && x.is_finite(), "{x:e}");
        }
    }

    #[test]
    fn gamma_matches_definition_in_f64() {
        for n in [1, 3, 5, 7] {
            let eps = f64::from(f32::EPSILON) / 2.0;
            let reference = n as f64 * eps / (1.0 - n as f64 * eps);
            assert!(
                (f64::from(gamma(n)) - reference).abs() < 1e-12,
                "gamma({n})"
            );
        }
    }

    #[test]
    fn difference_of_products_survives_cancellation() {
        // a·b and c·d agree in their leading 24 bits: the naive form returns 0.
        let (a, b, c, d) = (1.0f32 + f32::EPSILON, 1.0 - f32::EPSILON, 1.0f32, 1.0f32);
        let exact = f64::from(a) * f64::from(b) - f64::from(c) * f64::from(d);
        let dop = difference_of_products(a, b, c, d);
        assert_eq!(a * b - c * d, 0.0, "naive form cancels to zero");
        assert!(
            (f64::from(dop) - exact).abs() <= exact.abs() * 1e-7,
            "{dop} vs {exact}"
        );
    }

    /// docs/robustness.md case 29: a·b·c·d in f32 (three roundings) lies within γ₃·|exact| of
    /// the exact product, over factors spanning ±1e6.
    #[test]
    fn case_29_gamma_bounds_three_chained_roundings() {
        let mut state = 0x1ee7u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0) * 1e6
        };
        let mut tested = 0;
        for _ in 0..20_000 {
            let (a, b, c, d) = (next(), next(), next(), next());
            let f32_prod = f64::from(a * b * c * d);
            let exact = f64::from(a) * f64::from(b) * f64::from(c) * f64::from(d);
            if !(f32_prod.is_finite() && exact.abs() < 1e38 && exact.abs() > 1e-30) {
                continue;
            }
            tested += 1;
            assert!(
                (f32_prod - exact).abs() <= f64::from(gamma(3)) * exact.abs() * (1.0 + 1e-12),
                "{a}·{b}·{c}·{d} = {f32_prod} in f32, {exact} exactly"
            );
        }
        assert!(tested > 5_000, "enough products in range: {tested}");
    }

    /// docs/robustness.md case 29 (DifferenceOfProducts within 2 ulp of f64).
    #[test]
    fn difference_of_products_within_two_ulp_of_f64() {
        // Deterministic LCG: the same sample set on every run.
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let unit = (state >> 40) as f32 / (1u64 << 24) as f32; // [0,1)
            let exponent = ((state >> 20) % 17) as i32 - 8;
            (unit * 2.0 - 1.0) * 10f32.powi(exponent)
        };
        for _ in 0..100_000 {
            let (a, b, c, d) = (next(), next(), next(), next());
            let exact = f64::from(a) * f64::from(b) - f64::from(c) * f64::from(d);
            let got = f64::from(difference_of_products(a, b, c, d));
            let ulp = f64::from((exact as f32).abs().next_up() - (exact as f32).abs());
            assert!(
                (got - exact).abs() <= 2.0 * ulp.max(f64::from(f32::MIN_POSITIVE)),
                "DoP({a},{b},{c},{d}) = {got}, f64 {exact}: more than 2 ulp"
            );
        }
    }

    #[test]
    fn next_float_matches_std() {
        for v in [
            0.0f32,
            -0.0,
            1.0,
            -1.0,
            1e-45,
            -1e-45,
            f32::MAX,
            -f32::MAX,
            3.5e6,
            -2.25e-38,
        ] {
            assert_eq!(
                next_float_up(v).to_bits(),
                v.next_up().to_bits(),
                "next up of {v:e}"
            );
            assert_eq!(
                next_float_down(v).to_bits(),
                v.next_down().to_bits(),
                "next down of {v:e}"
            );
        }
    }

    #[test]
    fn next_float_moves_one_ulp() {
        assert!(next_float_up(1.0) > 1.0);
        assert_eq!(next_float_up(1.0) - 1.0, f32::EPSILON);
        assert!(next_float_down(1.0) < 1.0);
        assert!(next_float_up(-0.0) > 0.0);
    }
}
