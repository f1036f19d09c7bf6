//! Inference of the DP mixture (SPEC 4; paper section 4.2) and of the finite mixture
//! baseline (paper Eq. 5), over an abstract [`Posterior`]: objects with discrete
//! candidate placements, a discrete set of candidate poses with prior P0, and the
//! potential Psi between them. Nothing here knows about scans, so a tiny posterior
//! can be checked against brute-force enumeration.

mod categorical;
mod dp_chain;
pub mod dp_gibbs;
pub mod fmm;
mod jump_proposal;
mod psi_rows;

pub use dp_gibbs::{sample_posterior, ChainState, GibbsSettings, Samples};
pub use fmm::{fit_fmm, FmmResult, FmmSettings};

/// One scene's posterior, as the samplers see it.
///
/// Objects are `0..n_objects()`; a *given* object (G) has exactly one placement
/// (index 0) and never moves, but takes part in the assignments c and poses H.
/// Poses are `0..n_poses()`, the support of P0. All log weights may be
/// unnormalised; `f64::NEG_INFINITY` means impossible.
pub trait Posterior: Sync {
    /// Number of objects, given and free.
    fn n_objects(&self) -> usize;
    /// True when object `i` is given (fixed at placement 0).
    fn is_given(&self, i: usize) -> bool;
    /// Number of candidate placements of object `i` (1 when given).
    fn n_placements(&self, i: usize) -> usize;
    /// Number of candidate poses.
    fn n_poses(&self) -> usize;
    /// ln P0(pose), unnormalised.
    fn ln_p0(&self, pose: usize) -> f64;
    /// ln Psi(O_i = placement, H = pose) (Eq. 1).
    fn ln_psi(&self, i: usize, placement: usize, pose: usize) -> f64;
    /// True when object `i` at placement `a` and object `j` at placement `b` overlap
    /// (they may not both be chosen; Eq. 3 is restricted to feasible placements).
    fn conflicts(&self, i: usize, a: usize, j: usize, b: usize) -> bool;

    /// Fills `out[h] = ln_psi(i, placement, h)` for every pose `h` (`out.len() ==
    /// n_poses()`). The samplers call this for the pose step (Eq. 2), which dominates
    /// their cost; override it when a row can be computed faster than pose by pose
    /// (e.g. the geometry shared by the activities of one skeleton).
    fn ln_psi_row(&self, i: usize, placement: usize, out: &mut [f64]) {
        for (h, v) in out.iter_mut().enumerate() {
            *v = self.ln_psi(i, placement, h);
        }
    }
}
