//! Area lights in the tracers: the nearest emitter a ray meets (emitters are opaque, seen by
//! camera and secondary rays, and block other lights' shadow rays), the stratified numbers of
//! a shading point's light samples, and Veach's power heuristic (Veach 1995, §9.2.4).

use illum_math::Ray;
use illum_shading::{AreaShape, EmitterHit, LightKind};

use crate::world::World;

/// The largest f32 below 1.
const ONE_MINUS_EPSILON: f32 = 1.0 - f32::EPSILON / 2.0;

/// The shape of light `i` when it is an area light.
#[inline]
pub(crate) fn area_shape(world: &World, i: usize) -> Option<&AreaShape> {
    match &world.lights[i].kind {
        LightKind::Area(a) => Some(&a.shape),
        LightKind::Point { .. } | LightKind::Directional { .. } => None,
    }
}

/// The nearest of the area lights `emitters` (indices into `world.lights`) that `ray` meets
/// before `t_max`, with the light's index.
#[inline]
pub(crate) fn nearest_emitter(
    world: &World,
    emitters: &[usize],
    ray: &Ray,
    t_max: f32,
) -> Option<(usize, EmitterHit)> {
    let mut best: Option<(usize, EmitterHit)> = None;
    let mut t_max = t_max;
    for &i in emitters {
        if let Some(shape) = area_shape(world, i)
            && let Some(h) = shape.intersect(ray, t_max)
        {
            t_max = h.t;
            best = Some((i, h));
        }
    }
    best
}

/// Whether an area light other than light `except` lies on `ray` before `t_max`.
#[inline]
pub(crate) fn emitter_blocks(
    world: &World,
    emitters: &[usize],
    ray: &Ray,
    t_max: f32,
    except: Option<usize>,
) -> bool {
    emitters.iter().any(|&i| {
        Some(i) != except && area_shape(world, i).is_some_and(|s| s.intersect(ray, t_max).is_some())
    })
}

/// Sample `j`'s numbers on the `(nx, ny)` grid of strata (`sampler::strata`): the jitter `u`
/// moved into stratum `j`, so a shading point's `nx·ny` samples cover the square evenly.
#[inline]
pub(crate) fn stratified(j: u32, (nx, ny): (u32, u32), u: [f32; 2]) -> [f32; 2] {
    if nx * ny <= 1 {
        return u;
    }
    let (sx, sy) = ((j % nx) as f32, (j / nx) as f32);
    [
        ((sx + u[0]) / nx as f32).min(ONE_MINUS_EPSILON),
        ((sy + u[1]) / ny as f32).min(ONE_MINUS_EPSILON),
    ]
}

/// The power heuristic's weight (β = 2) of a strategy with density `f` (times its sample
/// count) against one with density `g`.
#[inline]
pub(crate) fn power_heuristic(f: f32, g: f32) -> f32 {
    let (f2, g2) = (f * f, g * g);
    if f2.is_infinite() {
        return 1.0;
    }
    if f2 + g2 > 0.0 { f2 / (f2 + g2) } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strata_cover_the_square_once_each() {
        let grid = (2, 3);
        let mut seen = [[false; 2]; 3];
        for j in 0..6 {
            let [a, b] = stratified(j, grid, [0.999_999_9, 0.0]);
            assert!(a < 1.0 && b < 1.0);
            seen[(b * 3.0) as usize][(a * 2.0) as usize] = true;
        }
        assert!(seen.iter().flatten().all(|&s| s));
        assert_eq!(stratified(5, (1, 1), [0.25, 0.5]), [0.25, 0.5]);
    }

    #[test]
    fn power_heuristic_weights_sum_to_one() {
        for (f, g) in [(1.0, 3.0), (0.5, 0.0), (2.0, 2.0)] {
            let s = power_heuristic(f, g) + power_heuristic(g, f);
            assert!((s - 1.0).abs() < 1e-6, "{f} {g}");
        }
        assert_eq!(power_heuristic(1.0, 3.0), 0.1);
        assert_eq!(power_heuristic(0.0, 0.0), 0.0);
    }
}
