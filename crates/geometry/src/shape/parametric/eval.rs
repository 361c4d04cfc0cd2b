//! A surface point and its derivatives, what every parametric family evaluates.

use glam::DVec3;

/// Point and derivatives with respect to the normalised parameters `(s, t) ∈ [0, 1]²`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Eval {
    pub p: DVec3,
    pub ps: DVec3,
    pub pt: DVec3,
}
