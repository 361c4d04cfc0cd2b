//! Tick marks of a logarithmic axis whose labels never overlap, whatever the data range.
//!
//! The values are "nice" numbers: from the densest family per decade (every tenth, 1.0, 1.1, …,
//! 9.9; then halves; the mantissas 1…9; 1-2-5; 1-3) to 1 alone and then one decade in 2, 3, 5,
//! 10, …; the densest family whose labels keep a gap between them at the axis's length in pixels,
//! with at most [`MAX_TICKS`] ticks, wins (R's `axTicks` thins log-axis ticks the same way:
//! densest first, fewer until they fit). Labels are exact decimals (`0.05`, `1.5`, `200`) from
//! 10⁻³ to 10⁴ and `5e-5`, `1.5e6` beyond, written from integers so no float rounding shows.

/// One tick: its value and its label.
#[derive(Clone, Debug, PartialEq)]
pub struct Tick {
    pub value: f64,
    pub label: String,
}

/// At most this many ticks on an axis.
pub const MAX_TICKS: usize = 12;

/// Mantissa families, densest first, in tenths: `m` stands for `m/10 · 10^k`, 10 ≤ m ≤ 99.
fn families() -> [Vec<u64>; 6] {
    [
        (10..=99).collect(),
        (10..=95).step_by(5).collect(),
        (10..=90).step_by(10).collect(),
        vec![10, 20, 50],
        vec![10, 30],
        vec![10],
    ]
}

/// The label of `m·10^k`: a plain decimal from 0.001 to 9999, else `1.5e-5` style.
pub fn label(mut m: u64, mut k: i32) -> String {
    if m == 0 {
        return "0".into();
    }
    while m.is_multiple_of(10) {
        m /= 10;
        k += 1;
    }
    let digits = m.to_string();
    let n = digits.len() as i32;
    let exponent = k + n - 1;
    if (-3..=3).contains(&exponent) {
        if k >= 0 {
            format!("{digits}{}", "0".repeat(k as usize))
        } else if -k < n {
            let (int, frac) = digits.split_at((n + k) as usize);
            format!("{int}.{frac}")
        } else {
            format!("0.{}{digits}", "0".repeat((-k - n) as usize))
        }
    } else if n == 1 {
        format!("{digits}e{exponent}")
    } else {
        format!("{}.{}e{exponent}", &digits[..1], &digits[1..])
    }
}

/// The position of `v` along an axis from `lo` (0) to `hi` (`length`), log scale.
pub fn position(v: f64, lo: f64, hi: f64, length: f64) -> f64 {
    (v / lo).ln() / (hi / lo).ln() * length
}

/// Whether consecutive labels, centred on their ticks and `extent(label)` pixels long along the
/// axis, keep at least `gap` pixels between them.
fn apart(
    ticks: &[Tick],
    lo: f64,
    hi: f64,
    length: f64,
    extent: &dyn Fn(&str) -> f64,
    gap: f64,
) -> bool {
    ticks.windows(2).all(|w| {
        let (a, b) = (&w[0], &w[1]);
        let d = position(b.value, lo, hi, length) - position(a.value, lo, hi, length);
        d >= 0.5 * (extent(&a.label) + extent(&b.label)) + gap
    })
}

/// The ticks of one family (`tenths`, on every `every`-th decade) within [lo, hi].
fn family(lo: f64, hi: f64, tenths: &[u64], every: i32) -> Vec<Tick> {
    // A relative slack so ticks exactly at the ends survive the logarithms' rounding.
    let (lo_in, hi_in) = (lo * (1.0 - 1e-9), hi * (1.0 + 1e-9));
    let (k0, k1) = (lo.log10().floor() as i32 - 1, hi.log10().ceil() as i32 + 1);
    let mut ticks = Vec::new();
    for k in k0..=k1 {
        if k.rem_euclid(every) != 0 {
            continue;
        }
        for &m in tenths {
            let value = m as f64 * 10f64.powi(k - 1);
            if value >= lo_in && value <= hi_in {
                ticks.push(Tick {
                    value,
                    label: label(m, k - 1),
                });
            }
        }
    }
    ticks
}

/// The ticks of a log axis from `lo` to `hi` (0 < lo < hi) drawn over `length` pixels, each
/// label `extent(label)` pixels long along the axis (its width on a horizontal axis, its
/// height on a vertical one), consecutive labels at least `gap` pixels apart: the densest
/// family (module docs) that fits with 2 to [`MAX_TICKS`] ticks. An axis too short for two
/// labels that far apart gets one tick.
pub fn log_ticks(
    lo: f64,
    hi: f64,
    length: f64,
    extent: &dyn Fn(&str) -> f64,
    gap: f64,
) -> Vec<Tick> {
    if !(lo > 0.0 && hi > lo && lo.is_finite() && hi.is_finite()) {
        return Vec::new();
    }
    let decades = (hi / lo).log10().ceil().max(1.0) as i32;
    let mut everies = vec![1];
    let mut e = 2;
    while e <= decades {
        everies.push(e);
        e = if e < 3 {
            e + 1
        } else if e < 5 {
            5
        } else {
            e * 2
        };
    }
    let families = families();
    let mut single = Vec::new();
    for (i, &every) in everies.iter().enumerate() {
        let tried = if i == 0 {
            &families[..]
        } else {
            &families[5..]
        };
        for tenths in tried {
            let ticks = family(lo, hi, tenths, every);
            if (2..=MAX_TICKS).contains(&ticks.len()) && apart(&ticks, lo, hi, length, extent, gap)
            {
                return ticks;
            }
            if single.is_empty() && !ticks.is_empty() {
                single = ticks[..1].to_vec();
            }
        }
    }
    single
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 12-pixel monospace text as the plot sizes it (`plot::text_width`).
    fn width(s: &str) -> f64 {
        6.3 * s.chars().count() as f64
    }

    fn labels(t: &[Tick]) -> Vec<&str> {
        t.iter().map(|t| t.label.as_str()).collect()
    }

    #[test]
    fn labels_are_exact_decimals_then_exponents() {
        assert_eq!(label(5, -2), "0.05");
        assert_eq!(label(10, -4), "0.001");
        assert_eq!(label(80, -2), "0.8");
        assert_eq!(label(15, -1), "1.5");
        assert_eq!(label(2, 0), "2");
        assert_eq!(label(30, 2), "3000");
        assert_eq!(label(5, -5), "5e-5");
        assert_eq!(label(15, -6), "1.5e-5");
        assert_eq!(label(1, 4), "1e4");
        assert_eq!(label(25, 5), "2.5e6");
    }

    #[test]
    fn three_decades_drop_the_ticks_that_printed_0_0800_0900_100() {
        // 0.0013 … 1.9 s over 900 px: the 1…9 family puts 0.08, 0.09 and 0.1 13 px apart.
        let t = log_ticks(0.0013, 1.9, 900.0, &width, 12.0);
        assert_eq!(
            labels(&t),
            [
                "0.002", "0.005", "0.01", "0.02", "0.05", "0.1", "0.2", "0.5", "1"
            ]
        );
        // The same range on 300 px: 1-3; eight decades on 300 px: every other decade.
        let t = log_ticks(0.0013, 1.9, 300.0, &width, 12.0);
        assert_eq!(labels(&t), ["0.003", "0.01", "0.03", "0.1", "0.3", "1"]);
        let t = log_ticks(1e-6, 1e2, 300.0, &width, 12.0);
        assert_eq!(labels(&t), ["1e-6", "1e-4", "0.01", "1", "100"]);
        // A factor of 2: halves.
        let t = log_ticks(1.1, 2.2, 400.0, &width, 12.0);
        assert_eq!(labels(&t), ["1.5", "2"]);
    }

    #[test]
    fn no_overlap_whatever_the_range() {
        let mut checked = 0;
        for lo_exp in -70..=30 {
            let lo = 10f64.powf(f64::from(lo_exp) / 10.0);
            for ratio in [1.02, 1.3, 2.0, 6.0, 10.0, 37.0, 400.0, 1e4, 1e8, 1e15] {
                let hi = lo * ratio;
                for length in [150.0, 400.0, 900.0] {
                    let t = log_ticks(lo, hi, length, &width, 12.0);
                    assert!(t.len() <= MAX_TICKS);
                    for w in t.windows(2) {
                        let gap = position(w[1].value, lo, hi, length)
                            - position(w[0].value, lo, hi, length)
                            - 0.5 * (width(&w[0].label) + width(&w[1].label));
                        assert!(gap >= 12.0, "{lo} {hi} {length}: {t:?} {gap}");
                    }
                    for tick in &t {
                        assert!(tick.value >= lo * (1.0 - 1e-9) && tick.value <= hi * (1.0 + 1e-9));
                        let parsed: f64 = tick.label.parse().unwrap();
                        assert!((parsed / tick.value - 1.0).abs() < 1e-12, "{tick:?}");
                    }
                    // Every range of a factor 1.3 holds a tenth; from a factor 2 on 400 px
                    // there is room for two ticks.
                    if ratio >= 1.3 {
                        assert!(!t.is_empty(), "{lo} {hi} {length}");
                    }
                    if ratio >= 2.0 && length >= 400.0 {
                        assert!(t.len() >= 2, "{lo} {hi} {length}: {t:?}");
                    }
                    checked += 1;
                }
            }
        }
        assert_eq!(checked, 101 * 10 * 3);
    }
}
