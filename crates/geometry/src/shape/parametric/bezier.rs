//! Bicubic Bézier patches `S(u, v) = Σᵢ Σⱼ Bᵢ(u)·Bⱼ(v)·Pᵢⱼ` with the cubic Bernstein basis
//! `Bₖ(x) = C(3,k)·xᵏ(1 − x)³⁻ᵏ` (Farin, *Curves and Surfaces for CAGD*, ch. 14), control points
//! row by row (`Pᵢⱼ = points[4i + j]`, `u` along the rows `i`), and Newell's patch-file format.
//!
//! Seams: two patches that share a boundary row or column evaluate it with the *same* f64
//! operations in the same order (at `u` or `v` ∈ {0, 1} the basis is exactly (1,0,0,0) or
//! (0,0,0,1)), so their grid vertices round to the same f32 values and the tessellation is
//! watertight across patches as well as inside them.

use glam::DVec3;
use illum_math::Vec3A;
use std::fmt;

use super::eval::Eval;
use super::teapot::{TEAPOT_PATCHES, TEAPOT_VERTICES};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BezierPatch {
    /// 16 control points, row by row.
    pub points: [Vec3A; 16],
}

/// `(B₀, B₁, B₂, B₃)(x)` and their derivatives.
#[inline]
fn bernstein(x: f64) -> ([f64; 4], [f64; 4]) {
    let y = 1.0 - x;
    let b = [y * y * y, 3.0 * x * y * y, 3.0 * x * x * y, x * x * x];
    let d = [
        -3.0 * y * y,
        3.0 * y * y - 6.0 * x * y,
        6.0 * x * y - 3.0 * x * x,
        3.0 * x * x,
    ];
    (b, d)
}

/// The polar form (blossom) of a cubic Bézier curve at `(x₁, x₂, x₃)`: de Casteljau with a
/// different parameter per level (Ramshaw 1987). `blossom(a,a,b)` etc. are the control points
/// of the curve restricted to `[a, b]`.
fn blossom(p: [DVec3; 4], x: [f64; 3]) -> DVec3 {
    let l1 = [
        p[0].lerp(p[1], x[0]),
        p[1].lerp(p[2], x[0]),
        p[2].lerp(p[3], x[0]),
    ];
    let l2 = [l1[0].lerp(l1[1], x[1]), l1[1].lerp(l1[2], x[1])];
    l2[0].lerp(l2[1], x[2])
}

fn restrict(p: [DVec3; 4], a: f64, b: f64) -> [DVec3; 4] {
    [
        blossom(p, [a, a, a]),
        blossom(p, [a, a, b]),
        blossom(p, [a, b, b]),
        blossom(p, [b, b, b]),
    ]
}

impl BezierPatch {
    /// `None` if a control point is not finite.
    pub fn new(points: [Vec3A; 16]) -> Option<BezierPatch> {
        points
            .iter()
            .all(|p| p.is_finite())
            .then_some(BezierPatch { points })
    }

    #[inline]
    fn p(&self, i: usize, j: usize) -> DVec3 {
        self.points[4 * i + j].as_dvec3()
    }

    pub(crate) fn eval(&self, u: f64, v: f64) -> Eval {
        let (bu, du) = bernstein(u);
        let (bv, dv) = bernstein(v);
        let mut p = DVec3::ZERO;
        let mut ps = DVec3::ZERO;
        let mut pt = DVec3::ZERO;
        for i in 0..4 {
            // Row curve Rᵢ(v) and its derivative; summed in j = 0..3 order (see module doc).
            let mut row = DVec3::ZERO;
            let mut drow = DVec3::ZERO;
            for j in 0..4 {
                row += bv[j] * self.p(i, j);
                drow += dv[j] * self.p(i, j);
            }
            p += bu[i] * row;
            ps += du[i] * row;
            pt += bu[i] * drow;
        }
        Eval { p, ps, pt }
    }

    /// The patch with `u` and `v` exchanged (transposed control grid): the same surface with
    /// the opposite normal orientation, since `∂p/∂v × ∂p/∂u = −∂p/∂u × ∂p/∂v`.
    pub fn transposed(&self) -> BezierPatch {
        let mut points = self.points;
        for i in 0..4 {
            for j in 0..4 {
                points[4 * i + j] = self.points[4 * j + i];
            }
        }
        BezierPatch { points }
    }

    /// Bounds of the sub-patch over `[u0, u1] × [v0, v1]`: the box of its 16 control points
    /// (convex-hull property), found by blossoming, widened by the f64 rounding of that work.
    pub(crate) fn bounds_over(&self, u: (f64, f64), v: (f64, f64)) -> (DVec3, DVec3) {
        let mut rows = [[DVec3::ZERO; 4]; 4];
        for (i, row) in rows.iter_mut().enumerate() {
            *row = restrict(
                [self.p(i, 0), self.p(i, 1), self.p(i, 2), self.p(i, 3)],
                v.0,
                v.1,
            );
        }
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for j in 0..4 {
            let col = restrict(rows.map(|r| r[j]), u.0, u.1);
            for q in col {
                lo = lo.min(q);
                hi = hi.max(q);
            }
        }
        let scale = lo.abs().max(hi.abs()).max_element();
        let slack = DVec3::splat(64.0 * f64::EPSILON * scale.max(f64::MIN_POSITIVE));
        (lo - slack, hi + slack)
    }
}

/// Why a Newell patch file was rejected; `line` is 1-based.
#[derive(Clone, Debug, PartialEq)]
pub enum NewellError {
    /// The file ended before the named item.
    UnexpectedEnd { expected: &'static str },
    /// A line did not parse as the named item.
    Malformed { line: usize, expected: &'static str },
    /// A patch names a vertex that does not exist (indices are 1-based).
    BadIndex {
        line: usize,
        index: usize,
        vertex_count: usize,
    },
    /// A control point is NaN or infinite.
    NonFinite { line: usize },
}

impl fmt::Display for NewellError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            NewellError::UnexpectedEnd { expected } => {
                write!(f, "patch file ended; expected {expected}")
            }
            NewellError::Malformed { line, expected } => {
                write!(f, "line {line}: expected {expected}")
            }
            NewellError::BadIndex {
                line,
                index,
                vertex_count,
            } => {
                write!(
                    f,
                    "line {line}: vertex index {index} outside 1..={vertex_count}"
                )
            }
            NewellError::NonFinite { line } => write!(f, "line {line}: vertex is not finite"),
        }
    }
}

impl std::error::Error for NewellError {}

/// Parses Newell's patch format: the number of patches; per patch one line of 16 comma-separated
/// 1-based vertex indices (row by row); the number of vertices; per vertex one line `x,y,z`.
/// Blank lines are skipped; whitespace around numbers is allowed.
pub fn parse_newell(text: &str) -> Result<Vec<BezierPatch>, NewellError> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty());
    let mut next =
        |expected: &'static str| lines.next().ok_or(NewellError::UnexpectedEnd { expected });
    let count = |(line, l): (usize, &str), expected| -> Result<usize, NewellError> {
        l.parse::<usize>()
            .map_err(|_| NewellError::Malformed { line, expected })
    };
    let patch_count = count(next("the number of patches")?, "the number of patches")?;
    let mut patches = Vec::with_capacity(patch_count);
    for _ in 0..patch_count {
        let (line, l) = next("a line of 16 vertex indices")?;
        let idx: Vec<usize> = l
            .split(',')
            .map(|x| x.trim().parse::<usize>())
            .collect::<Result<_, _>>()
            .map_err(|_| NewellError::Malformed {
                line,
                expected: "16 comma-separated vertex indices",
            })?;
        if idx.len() != 16 {
            return Err(NewellError::Malformed {
                line,
                expected: "16 comma-separated vertex indices",
            });
        }
        patches.push((line, idx));
    }
    let vertex_count = count(next("the number of vertices")?, "the number of vertices")?;
    let mut vertices = Vec::with_capacity(vertex_count);
    for _ in 0..vertex_count {
        let (line, l) = next("a vertex x,y,z")?;
        let v: Vec<f32> = l
            .split(',')
            .map(|x| x.trim().parse::<f32>())
            .collect::<Result<_, _>>()
            .map_err(|_| NewellError::Malformed {
                line,
                expected: "a vertex x,y,z",
            })?;
        if v.len() != 3 {
            return Err(NewellError::Malformed {
                line,
                expected: "a vertex x,y,z",
            });
        }
        let p = Vec3A::new(v[0], v[1], v[2]);
        if !p.is_finite() {
            return Err(NewellError::NonFinite { line });
        }
        vertices.push(p);
    }
    patches
        .into_iter()
        .map(|(line, idx)| {
            let mut points = [Vec3A::ZERO; 16];
            for (slot, &k) in points.iter_mut().zip(&idx) {
                if k == 0 || k > vertices.len() {
                    return Err(NewellError::BadIndex {
                        line,
                        index: k,
                        vertex_count: vertices.len(),
                    });
                }
                *slot = vertices[k - 1];
            }
            Ok(BezierPatch { points })
        })
        .collect()
}

/// Newell's teapot: 32 patches (see [`super::teapot`] for the data and its provenance).
pub fn teapot() -> Vec<BezierPatch> {
    TEAPOT_PATCHES
        .iter()
        .map(|idx| {
            let mut points = [Vec3A::ZERO; 16];
            for (slot, &k) in points.iter_mut().zip(idx) {
                *slot = Vec3A::from(TEAPOT_VERTICES[usize::from(k) - 1]);
            }
            BezierPatch { points }
        })
        .collect()
}

/// The teapot written out in Newell's format (what the original `teapot` data file contains).
pub fn teapot_newell_text() -> String {
    let mut s = format!("{}\n", TEAPOT_PATCHES.len());
    for idx in &TEAPOT_PATCHES {
        let line: Vec<String> = idx.iter().map(|k| k.to_string()).collect();
        s.push_str(&line.join(","));
        s.push('\n');
    }
    s.push_str(&format!("{}\n", TEAPOT_VERTICES.len()));
    for v in &TEAPOT_VERTICES {
        s.push_str(&format!("{},{},{}\n", v[0], v[1], v[2]));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn newell_round_trip_gives_the_built_in_teapot() {
        let parsed = parse_newell(&teapot_newell_text()).expect("the teapot file parses");
        assert_eq!(parsed.len(), 32, "32 patches");
        assert_eq!(parsed, teapot(), "parser and const table agree bit for bit");
    }

    #[test]
    fn newell_errors_name_the_line() {
        assert_eq!(
            parse_newell(""),
            Err(NewellError::UnexpectedEnd {
                expected: "the number of patches"
            })
        );
        let short = "1\n1,2,3\n";
        assert!(matches!(
            parse_newell(short),
            Err(NewellError::Malformed { line: 2, .. })
        ));
        let bad_index = format!("1\n{}\n1\n0,0,0\n", ["1"; 15].join(",") + ",2");
        assert_eq!(
            parse_newell(&bad_index),
            Err(NewellError::BadIndex {
                line: 2,
                index: 2,
                vertex_count: 1
            })
        );
        let nan = format!("1\n{}\n1\nNaN,0,0\n", ["1"; 16].join(","));
        assert_eq!(parse_newell(&nan), Err(NewellError::NonFinite { line: 4 }));
    }

    #[test]
    fn corners_interpolate_and_derivatives_match_differences() {
        let patch = teapot()[5];
        let e = patch.eval(0.0, 0.0);
        assert_eq!(e.p, patch.points[0].as_dvec3(), "S(0,0) = P00");
        assert_eq!(
            patch.eval(1.0, 1.0).p,
            patch.points[15].as_dvec3(),
            "S(1,1) = P33"
        );
        let (u, v, h) = (0.37, 0.61, 1e-6);
        let e = patch.eval(u, v);
        let fd_u = (patch.eval(u + h, v).p - patch.eval(u - h, v).p) / (2.0 * h);
        let fd_v = (patch.eval(u, v + h).p - patch.eval(u, v - h).p) / (2.0 * h);
        assert!((fd_u - e.ps).length() < 1e-6, "∂S/∂u vs central difference");
        assert!((fd_v - e.pt).length() < 1e-6, "∂S/∂v vs central difference");
    }

    #[test]
    fn sub_patch_bounds_contain_samples() {
        for patch in teapot().iter().step_by(3) {
            let (lo, hi) = patch.bounds_over((0.25, 0.5), (0.6, 0.9));
            for a in 0..=10 {
                for b in 0..=10 {
                    let p = patch.eval(0.25 + 0.025 * a as f64, 0.6 + 0.03 * b as f64).p;
                    assert!(
                        p.cmpge(lo).all() && p.cmple(hi).all(),
                        "{p} outside [{lo}, {hi}]"
                    );
                }
            }
        }
    }
}
