//! The fixed proposal of the placement jumps (a Metropolis-Hastings move of a free
//! object's placement and component, a new component's pose marginalised): per
//! object, a mixture of half uniform over its placements and half proportional to a
//! Monte Carlo estimate of the evidence Z(o) = sum_h P0(h) Psi(o, h) from
//! `PROPOSAL_POSES` poses drawn from P0. Built once per run, shared by the chains.
//! Any fixed proposal with full support keeps the posterior; a good one only raises
//! the acceptance rate.

use super::categorical::{cumulate_linear, draw_cumulative, PoseTable};
use super::psi_rows::bad_psi;
use super::Posterior;
use rand::Rng;

/// Poses drawn from P0 to estimate each placement's evidence (default 64).
pub(crate) const PROPOSAL_POSES: usize = 64;

/// A fixed distribution over one object's placements.
#[derive(Debug, Clone)]
pub(crate) struct JumpProposal {
    /// ln q(o).
    pub ln_q: Vec<f64>,
    cum: Vec<f64>,
    total: f64,
}

impl JumpProposal {
    /// The proposal for free object `i`, its P0 draws from `rng`.
    pub fn new<P: Posterior, R: Rng + ?Sized>(
        post: &P,
        p0: &PoseTable,
        i: usize,
        rng: &mut R,
    ) -> crate::Result<Self> {
        let m = post.n_placements(i);
        let poses: Vec<usize> = (0..PROPOSAL_POSES).map(|_| p0.draw(rng)).collect();
        let mut ln_z = Vec::with_capacity(m);
        let mut terms = vec![0.0; poses.len()];
        for o in 0..m {
            for (t, &h) in terms.iter_mut().zip(&poses) {
                let v = post.ln_psi(i, o, h);
                if v.is_nan() || v == f64::INFINITY {
                    return Err(bad_psi(i, o, h, v));
                }
                *t = v;
            }
            let max = terms.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            ln_z.push(if max == f64::NEG_INFINITY {
                max
            } else {
                max + terms.iter().map(|v| (v - max).exp()).sum::<f64>().ln()
            });
        }
        let max = ln_z.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let uniform = 1.0 / m as f64;
        let q: Vec<f64> = if max == f64::NEG_INFINITY {
            vec![uniform; m]
        } else {
            let e: Vec<f64> = ln_z.iter().map(|v| (v - max).exp()).collect();
            let s: f64 = e.iter().sum();
            e.iter().map(|v| 0.5 * v / s + 0.5 * uniform).collect()
        };
        let ln_q = q.iter().map(|v| v.ln()).collect();
        let mut cum = q;
        let total = cumulate_linear(&mut cum).expect("q has a uniform part");
        Ok(JumpProposal { ln_q, cum, total })
    }

    /// Evaluations of Psi made by [`JumpProposal::new`] for `m` placements.
    pub fn evaluations(m: usize) -> u64 {
        (m * PROPOSAL_POSES) as u64
    }

    /// Draws a placement.
    pub fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> usize {
        draw_cumulative(&self.cum, self.total, rng)
    }
}
