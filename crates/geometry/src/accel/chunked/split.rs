//! The chunks of a chunked build: a top-down centroid-median split of the primitives, the
//! first levels of an object-median build (`chunked.rs`).

use obvhs::aabb::Aabb;
use rayon::prelude::*;
use std::ops::Range;

/// Centroid bins per axis for the split's area estimate.
const BINS: usize = 32;

/// Splits `ids` (a permutation of `0..ids.len()`) into `parts` (a power of two) equal halves,
/// recursively, at a centroid median — on the axis whose two halves' boxes (`bounds`) have the
/// least summed surface area, the split that overlaps least (on the 1M-triangle knot it keeps
/// the one-piece tree's node and triangle tests per ray, where the longest-axis median does
/// not: docs/performance.md) — and returns the parts' ranges in `ids`, in order. The areas are
/// estimated from 32 centroid bins per axis; ties are broken by index, so the split is the same
/// on every run.
///
/// Level by level: the bins of every part of a level come from one pass over the primitives in
/// their own order (each knowing its part), not over each part's ids, whose order after a
/// selection sends every `bounds` call to a random 64-byte primitive. The result is the
/// depth-first split's, bit for bit (`tests::level_split_equals_the_recursive_one`).
pub(super) fn median_split(
    ids: &mut [u32],
    centroids: &[[f32; 3]],
    bounds: &(impl Fn(u32) -> Aabb + Sync),
    parts: usize,
) -> Vec<Range<usize>> {
    type Bins = ([[usize; BINS]; 3], [[Aabb; BINS]; 3]);
    let n = ids.len();
    // (range in `ids`, parts it is still to be cut into)
    let mut level: Vec<(Range<usize>, usize)> = vec![(0..n, parts)];
    let mut part_of = vec![0u32; n];
    while level.iter().any(|(r, k)| *k > 1 && r.len() >= 2) {
        let count = level.len();
        for (p, (r, _)) in level.iter().enumerate() {
            for &i in &ids[r.clone()] {
                part_of[i as usize] = p as u32;
            }
        }
        // Centroid bounds per part (min/max: exact, so the parallel pass is the serial one).
        let no_bounds = || vec![([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]); count];
        let extent = (0..n)
            .into_par_iter()
            .with_min_len(1 << 14)
            .fold(no_bounds, |mut acc, i| {
                let (lo, hi) = &mut acc[part_of[i] as usize];
                let c = centroids[i];
                for k in 0..3 {
                    lo[k] = lo[k].min(c[k]);
                    hi[k] = hi[k].max(c[k]);
                }
                acc
            })
            .reduce(no_bounds, |mut a, b| {
                for ((lo, hi), (lo2, hi2)) in a.iter_mut().zip(b) {
                    for k in 0..3 {
                        lo[k] = lo[k].min(lo2[k]);
                        hi[k] = hi[k].max(hi2[k]);
                    }
                }
                a
            });
        let bin = |p: usize, x: f32, k: usize| {
            let (lo, hi) = extent[p];
            let f = (x - lo[k]) / (hi[k] - lo[k]) * BINS as f32;
            // NaN (a flat axis) and the top edge land in the end bins.
            (f as usize).min(BINS - 1)
        };
        let empty = || -> Vec<Bins> { vec![([[0; BINS]; 3], [[Aabb::empty(); BINS]; 3]); count] };
        // Counts and box unions (exact), per piece of the primitives in their own order.
        let bins = (0..n)
            .into_par_iter()
            .with_min_len(1 << 14)
            .fold(empty, |mut acc, i| {
                let p = part_of[i] as usize;
                let (c, b) = (centroids[i], bounds(i as u32));
                let (count, boxes) = &mut acc[p];
                for k in 0..3 {
                    let j = bin(p, c[k], k);
                    count[k][j] += 1;
                    boxes[k][j] = boxes[k][j].union(&b);
                }
                acc
            })
            .reduce(empty, |mut a, b| {
                for ((count, boxes), (c2, b2)) in a.iter_mut().zip(b) {
                    for k in 0..3 {
                        for j in 0..BINS {
                            count[k][j] += c2[k][j];
                            boxes[k][j] = boxes[k][j].union(&b2[k][j]);
                        }
                    }
                }
                a
            });
        // Each part's median selection on its own slice of `ids`, the parts in parallel.
        let mut slices = Vec::with_capacity(count);
        let mut rest = &mut ids[..];
        for (r, k) in &level {
            let (head, tail) = rest.split_at_mut(r.len());
            slices.push((head, r.clone(), *k));
            rest = tail;
        }
        level = slices
            .into_par_iter()
            .zip(bins)
            .flat_map_iter(|((ids, r, k), (count, boxes))| {
                if k <= 1 || ids.len() < 2 {
                    return vec![(r, k)];
                }
                let mid = ids.len() / 2;
                let axis = best_axis(&count, &boxes, mid);
                let mut keys: Vec<u64> = ids
                    .iter()
                    .map(|&i| centroid_key(centroids, i, axis))
                    .collect();
                keys.select_nth_unstable(mid);
                for (id, key) in ids.iter_mut().zip(&keys) {
                    *id = *key as u32;
                }
                let split = r.start + mid;
                vec![(r.start..split, k / 2), (split..r.end, k / 2)]
            })
            .collect();
    }
    level.into_iter().map(|(r, _)| r).collect()
}

/// The axis whose two halves at the median have the least summed half-box area, estimated from
/// the bins (the bin holding the median goes to both sides).
fn best_axis(count: &[[usize; BINS]; 3], boxes: &[[Aabb; BINS]; 3], mid: usize) -> usize {
    let mut best = (f32::INFINITY, 0);
    for axis in 0..3 {
        let mut seen = 0;
        let m = (0..BINS)
            .find(|&j| {
                seen += count[axis][j];
                seen > mid
            })
            .unwrap_or(BINS - 1);
        let union = |r: Range<usize>| {
            boxes[axis][r]
                .iter()
                .fold(Aabb::empty(), |acc, b| acc.union(b))
                .half_area()
        };
        let cost = union(0..m + 1) + union(m..BINS);
        if cost < best.0 {
            best = (cost, axis);
        }
    }
    best.1
}

/// Primitive `i`'s selection key on `axis`: its centroid as an order-preserving integer (f32
/// total order), then its index, so the median selection is a plain integer one with no ties.
fn centroid_key(centroids: &[[f32; 3]], i: u32, axis: usize) -> u64 {
    let b = centroids[i as usize][axis].to_bits();
    let ordered = if b >> 31 == 1 { !b } else { b | 0x8000_0000 };
    (u64::from(ordered) << 32) | u64::from(i)
}

#[cfg(test)]
mod tests {
    use super::*;
    use illum_math::Vec3A;

    /// The depth-first split, part by part over its own ids: the reference.
    fn recursive_split(
        ids: &mut [u32],
        offset: usize,
        centroids: &[[f32; 3]],
        bounds: &(impl Fn(u32) -> Aabb + Sync),
        parts: usize,
    ) -> Vec<Range<usize>> {
        if parts <= 1 || ids.len() < 2 {
            return std::iter::once(offset..offset + ids.len()).collect();
        }
        // Every reduction below is a count, a min/max or a box union: exact and order-free, so the
        // parallel passes give the serial result whatever the thread count.
        let (lo, hi) = ids
            .par_iter()
            .fold(
                || ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]),
                |(mut lo, mut hi), &i| {
                    let c = centroids[i as usize];
                    for k in 0..3 {
                        lo[k] = lo[k].min(c[k]);
                        hi[k] = hi[k].max(c[k]);
                    }
                    (lo, hi)
                },
            )
            .reduce(
                || ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]),
                |(a, b), (c, d)| {
                    (
                        std::array::from_fn(|k| a[k].min(c[k])),
                        std::array::from_fn(|k| b[k].max(d[k])),
                    )
                },
            );
        let bin = |x: f32, k: usize| {
            let f = (x - lo[k]) / (hi[k] - lo[k]) * BINS as f32;
            // NaN (a flat axis) and the top edge land in the end bins.
            (f as usize).min(BINS - 1)
        };
        type Bins = ([[usize; BINS]; 3], [[Aabb; BINS]; 3]);
        let empty = || -> Bins { ([[0usize; BINS]; 3], [[Aabb::empty(); BINS]; 3]) };
        // Per piece into one accumulator (a 4 KB fold state moved per element would cost more
        // than the binning itself).
        let (count, boxes) = ids
            .par_chunks(1 << 14)
            .map(|piece| {
                let (mut count, mut boxes) = empty();
                for &i in piece {
                    let (c, b) = (centroids[i as usize], bounds(i));
                    for k in 0..3 {
                        let j = bin(c[k], k);
                        count[k][j] += 1;
                        boxes[k][j] = boxes[k][j].union(&b);
                    }
                }
                (count, boxes)
            })
            .reduce(empty, |(mut count, mut boxes), (c2, b2)| {
                for k in 0..3 {
                    for j in 0..BINS {
                        count[k][j] += c2[k][j];
                        boxes[k][j] = boxes[k][j].union(&b2[k][j]);
                    }
                }
                (count, boxes)
            });
        let mid = ids.len() / 2;
        let axis = best_axis(&count, &boxes, mid);
        let mut keys: Vec<u64> = ids
            .par_iter()
            .map(|&i| centroid_key(centroids, i, axis))
            .collect();
        keys.select_nth_unstable(mid);
        ids.par_iter_mut()
            .zip(&keys)
            .for_each(|(id, k)| *id = *k as u32);
        drop(keys);
        let (left, right) = ids.split_at_mut(mid);
        let (mut a, b) = rayon::join(
            || recursive_split(left, offset, centroids, bounds, parts / 2),
            || recursive_split(right, offset + mid, centroids, bounds, parts / 2),
        );
        a.extend(b);
        a
    }

    #[test]
    fn median_split_makes_equal_spatial_parts() {
        // 1,000 unit cubes along x (shuffled order): 8 parts of 125 consecutive x ranges (a
        // split across y or z would give two halves as long as the whole row).
        let centroids: Vec<[f32; 3]> = (0..1000)
            .map(|i| [((i * 617) % 1000) as f32, 0.5, 0.25])
            .collect();
        let cube = |c: [f32; 3]| Aabb::new(Vec3A::from_array(c) - 0.5, Vec3A::from_array(c) + 0.5);
        let bounds = |i: u32| cube(centroids[i as usize]);
        let mut ids: Vec<u32> = (0..1000).collect();
        let ranges = median_split(&mut ids, &centroids, &bounds, 8);
        assert_eq!(ranges.len(), 8);
        for (k, r) in ranges.iter().enumerate() {
            assert_eq!(*r, k * 125..(k + 1) * 125);
            let mut xs: Vec<f32> = ids[r.clone()]
                .iter()
                .map(|&i| centroids[i as usize][0])
                .collect();
            xs.sort_by(f32::total_cmp);
            assert_eq!(xs[0], (k * 125) as f32);
            assert_eq!(xs[124], (k * 125 + 124) as f32);
        }
        // Along z instead: the split follows the axis of least overlap.
        let along_z: Vec<[f32; 3]> = centroids.iter().map(|c| [0.5, 0.25, c[0]]).collect();
        let bounds = |i: u32| cube(along_z[i as usize]);
        let mut ids: Vec<u32> = (0..1000).collect();
        median_split(&mut ids, &along_z, &bounds, 2);
        assert!(ids[..500].iter().all(|&i| along_z[i as usize][2] < 500.0));
    }

    #[test]
    fn level_split_equals_the_recursive_one() {
        // 3,001 boxes of varied sizes scattered in a slab, with repeated centroids (ties), split
        // into 8 and into 4: the same ranges and the same ids order as the depth-first split.
        let mut x = 7u64;
        let mut next = || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 40) as f32 / (1u64 << 24) as f32
        };
        let boxes: Vec<Aabb> = (0..3001)
            .map(|i| {
                let c = if i % 10 == 0 {
                    Vec3A::new(0.5, 0.5, 0.5)
                } else {
                    Vec3A::new(next() * 8.0, next(), next() * 3.0)
                };
                let h = Vec3A::new(next(), next(), next()) * 0.2;
                Aabb::new(c - h, c + h)
            })
            .collect();
        let centroids: Vec<[f32; 3]> = boxes.iter().map(|b| b.center().to_array()).collect();
        let bounds = |i: u32| boxes[i as usize];
        for parts in [8, 4, 1] {
            let mut ids: Vec<u32> = (0..boxes.len() as u32).collect();
            let got = median_split(&mut ids, &centroids, &bounds, parts);
            let mut want_ids: Vec<u32> = (0..boxes.len() as u32).collect();
            let want = recursive_split(&mut want_ids, 0, &centroids, &bounds, parts);
            assert_eq!(got, want, "{parts} parts");
            assert_eq!(ids, want_ids, "{parts} parts");
        }
    }
}
