//! Inference of the DP mixture (SPEC 4; paper section 4.2) and of the finite mixture
//! baseline (paper Eq. 5), over an abstract [`Posterior`]: objects with discrete
//! candidate placements, a discrete set of candidate poses with prior P0, and the
//! potential Psi between them. Nothing here knows about scans, so a tiny posterior
//! can be checked against brute-force enumeration.
//!
//! **DP Gibbs** ([`sample_posterior`], Neal 2000 algorithm 8). A chain starts with
//! every object in its own component: given objects take H from P0(h) Psi(G_i, h);
//! then each free object, in index order, draws h' from P0, O_i from Psi(O_i, h')
//! among the placements free of conflict with the objects placed so far, and H from
//! P0(h) Psi(O_i, h). A sweep then updates
//! - every c_i (given and free): existing component k with weight
//!   n_{-i,k} Psi(O_i, H_k), each of z auxiliary poses with (alpha/z) Psi(O_i, H_aux);
//!   a lone object's own pose is the first auxiliary, the others are drawn from P0;
//! - every H_k from P0(h) prod_{i:c_i=k} Psi(O_i, h) (Eq. 2), exactly, by enumerating
//!   every pose over cached rows ln Psi(O_i, ·) ([`Posterior::ln_psi_row`]);
//! - every free O_j from Psi(O_j, H_{c_j}) over its placements free of conflict with
//!   the others' current ones (Eq. 3), exactly: draws without replacement from the
//!   unrestricted distribution until one is feasible (a Fenwick tree), and after 256
//!   infeasible ones
//!   zeroes every conflicting candidate (cached conflict lists);
//! - with `jumps`, a Metropolis-Hastings move of each free object's (c_j, O_j)
//!   together, the pose of a new component marginalised: a new component (or one of
//!   the K others, uniformly) and a placement o' from a fixed proposal, targeting
//!   n_{-j,k} Psi(o', H_k) for component k and alpha Z(o') for a new one,
//!   Z(o) = sum_h P0(h) Psi(o, h); a new component then draws H from P0(h) Psi(o', h).
//!   Gibbs alone moves O and H in small steps: it does not cross between distant
//!   surfaces, nor take an object away from a pose it shares with others.
//!
//! Weights are handled in logs (max subtracted). `-inf` is impossible: a step whose
//! weights are all `-inf` (only reachable from an impossible start) keeps the
//! current value; NaN or `+inf` from the posterior is an error naming the object,
//! placement and pose. Cost per sweep: about (objects) x (poses) Psi evaluations for
//! the rows of changed placements, plus (free objects) x (placements) for Eq. 3, plus
//! (components) x (poses) exponentials.
//!
//! [`sample_posterior`] runs a fixed number of sweeps; [`sample_posterior_with`]
//! stops the chains on the deterministic checks of a [`StopRule`] (split R-hat of
//! burn-in, stability of the placement modes; the fixed counts are the maxima) and
//! records the Rao-Blackwellised conditionals every few kept sweeps.
//!
//! **FMM** ([`fit_fmm`], Eq. 5): generalised EM over K poses, see [`fmm`].

mod categorical;
mod conflict_index;
mod dp_chain;
pub mod dp_gibbs;
mod dp_settings;
pub mod fmm;
mod jump_proposal;
mod psi_rows;
mod sampler;

pub(crate) use conflict_index::ConflictIndex;
pub use dp_gibbs::{
    sample_posterior, sample_posterior_with, split_rhat, ChainState, GibbsSettings, Samples,
    StopRule,
};
pub use fmm::{fit_fmm, FmmResult, FmmSettings};
pub use sampler::{DpSampler, SamplerSettings};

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

    /// Horizontal bounds `[x_lo, y_lo, x_hi, y_hi]` of object `i` at placement `a`
    /// (metres for a scene), when conflicts are local: `conflicts(i, a, j, b)` must
    /// imply that the two footprints overlap. The samplers then keep the current
    /// placements in a grid, so a feasibility test costs the objects nearby rather
    /// than all of them. `None` (the default): every object is tested.
    fn footprint(&self, _i: usize, _a: usize) -> Option<[f32; 4]> {
        None
    }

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
