//! The naive f32 forms that the robust code replaces, kept only to measure what each fix buys
//! (the hard-case unit tests of this crate and benches/robust_vs_naive.rs). Never used by the
//! renderer.
#![allow(dead_code)]

use illum_math::Vec3A;

/// Textbook sphere roots, `b² − 4ac` (Hearn & Baker's "cancellation 2" case).
pub fn sphere_roots(o: Vec3A, d: Vec3A, c: Vec3A, r: f32) -> Option<(f32, f32)> {
    let f = o - c;
    let a = d.dot(d);
    let b = 2.0 * f.dot(d);
    let cc = f.dot(f) - r * r;
    let disc = b * b - 4.0 * a * cc;
    if disc < 0.0 {
        return None;
    }
    let s = disc.sqrt();
    Some(((-b - s) / (2.0 * a), (-b + s) / (2.0 * a)))
}

/// Nearest root above `t_min`.
pub fn sphere_hit(o: Vec3A, d: Vec3A, c: Vec3A, r: f32, t_min: f32) -> Option<f32> {
    let (t0, t1) = sphere_roots(o, d, c, r)?;
    if t0 > t_min {
        Some(t0)
    } else if t1 > t_min {
        Some(t1)
    } else {
        None
    }
}

/// Möller–Trumbore as obvhs 0.4.0 writes it: the sign-bit test treats −0.0 barycentrics as
/// outside (docs/obvhs.md pitfall 3).
pub fn moller_trumbore(
    o: Vec3A,
    d: Vec3A,
    p0: Vec3A,
    p1: Vec3A,
    p2: Vec3A,
    t_min: f32,
    t_max: f32,
) -> Option<f32> {
    let e1 = p0 - p1;
    let e2 = p2 - p0;
    let n = e1.cross(e2);
    let c = p0 - o;
    let r = d.cross(c);
    let inv_det = 1.0 / n.dot(d);
    let u = r.dot(e2) * inv_det;
    let v = r.dot(e1) * inv_det;
    let w = 1.0 - u - v;
    let bits = u.to_bits() | v.to_bits() | w.to_bits();
    if bits & 0x8000_0000 == 0 {
        let t = n.dot(c) * inv_det;
        if t >= t_min && t <= t_max {
            return Some(t);
        }
    }
    None
}

/// Plane hit with a fixed minimum distance instead of an offset origin.
pub fn plane_hit(o: Vec3A, d: Vec3A, n: Vec3A, offset: f32, t_min: f32) -> Option<f32> {
    let t = (offset - n.dot(o)) / n.dot(d);
    (t > t_min && t < f32::INFINITY).then_some(t)
}

/// The fixed-epsilon spawn: `p + 1e-4·n` on the side of travel.
pub fn spawn_fixed(p: Vec3A, n: Vec3A, w: Vec3A) -> Vec3A {
    if w.dot(n) >= 0.0 {
        p + 1e-4 * n
    } else {
        p - 1e-4 * n
    }
}
