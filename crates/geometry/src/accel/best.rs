//! The running closest hit of one query, shared by the tree traversals and the brute-force
//! reference so that both order ties the same way.

use crate::shape::ShapeHit;

/// The running closest hit: ordered by `(t, input, sub)` so that every visiting order agrees.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Best {
    t_max: f32,
    pub(crate) hit: Option<(ShapeHit, u32, usize)>,
}

impl Best {
    #[inline(always)]
    pub fn new(t_max: f32) -> Best {
        Best { t_max, hit: None }
    }

    /// The `t_max` to test the next primitive with: a hit at exactly the current best `t` must
    /// still be returned, to be compared by index.
    #[inline(always)]
    pub fn limit(&self) -> f32 {
        match &self.hit {
            Some((h, _, _)) => h.t.next_up(),
            None => self.t_max,
        }
    }

    /// Offers a hit of primitive `slot` (input index `input`); true when it became the best.
    #[inline(always)]
    pub fn offer(&mut self, h: ShapeHit, input: u32, slot: usize) -> bool {
        let better = match &self.hit {
            None => true,
            Some((b, bi, _)) => (h.t, input, h.sub) < (b.t, *bi, b.sub),
        };
        if better {
            self.hit = Some((h, input, slot));
        }
        better
    }
}
