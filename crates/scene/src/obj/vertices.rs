//! The `v` and `vn` lines, parsed piece by piece in parallel straight into the mesh's
//! positions and normals (each piece writes its own run of each array, placed by the counts
//! before it), once the prescan has checked them. Half the numbers of a typical mesh file
//! are on these lines.

use super::chunks::{Chunk, vertex_slot};
use crate::wavefront_text::numbers;
use illum_math::Vec3A;
use rayon::prelude::*;

/// The file's positions (`v x y z w` divided by `w`) and vertex normals, in file order.
pub fn read_vertices(
    text: &[u8],
    chunks: &[Chunk],
    positions: usize,
    normals: usize,
) -> (Vec<Vec3A>, Vec<Vec3A>) {
    let mut p = vec![Vec3A::ZERO; positions];
    let mut n = vec![Vec3A::ZERO; normals];
    let mut pieces = Vec::with_capacity(chunks.len());
    let (mut p_rest, mut n_rest) = (&mut p[..], &mut n[..]);
    for c in chunks {
        let (ps, pr) = p_rest.split_at_mut(c.inside[0] as usize);
        let (ns, nr) = n_rest.split_at_mut(c.inside[2] as usize);
        pieces.push((c, ps, ns));
        (p_rest, n_rest) = (pr, nr);
    }
    pieces.into_par_iter().for_each(|(c, ps, ns)| {
        let (mut pi, mut ni) = (0, 0);
        for line in c.lines(text) {
            match vertex_slot(line.head()) {
                Some(0) => {
                    let (x, k) = numbers(line.bytes);
                    let v = Vec3A::new(x[0], x[1], x[2]);
                    ps[pi] = if k == 4 { v / x[3] } else { v };
                    pi += 1;
                }
                Some(2) => {
                    let (x, _) = numbers(line.bytes);
                    ns[ni] = Vec3A::new(x[0], x[1], x[2]);
                    ni += 1;
                }
                _ => {}
            }
        }
    });
    (p, n)
}
