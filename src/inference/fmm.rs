//! The finite mixture baseline (paper section 5, Eq. 5): K poses chosen among the
//! candidates with mixing weights P(c|H), fitted by EM with an iterated M-step over
//! the poses and the free placements. Unlike the DP it has no prior P0 over poses.
//!
//! One EM iteration (a generalised EM, so the log-likelihood never decreases):
//! - E-step: r_ik ∝ w_k Psi(O_i, H_k) at the current placements (uniform over the
//!   components for an object no component can explain);
//! - M-step, once each: w_k = mean_i r_ik; H_k = argmax_h sum_i r_ik ln Psi(O_i, h)
//!   by enumerating every pose; then each free O_i, in index order, = argmax over its
//!   placements free of conflict with the others' current placements of
//!   ln sum_k w_k Psi(O_i, H_k) (the Eq. 5 objective itself, so each move raises it).
//!
//! It stops when the log-likelihood sum_i ln sum_k w_k Psi(O_i, H_k) improves by less
//! than 1e-10 (relative) or after `iterations`. Objects are all of them, given and
//! free, as in the DP.

use super::psi_rows::{bad_psi, RowCache};
use super::sampler::SamplerSettings;
use super::Posterior;
use crate::rng::Stream;
use rand::Rng;
use rayon::prelude::*;

/// FMM settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FmmSettings {
    /// Number of poses K (default 3).
    pub components: usize,
    /// EM iterations at most (default 50).
    pub iterations: usize,
    /// Random restarts; the best log-likelihood wins (default 3).
    pub restarts: usize,
}

impl Default for FmmSettings {
    fn default() -> Self {
        FmmSettings {
            components: 3,
            iterations: 50,
            restarts: 3,
        }
    }
}

impl FmmSettings {
    /// An error naming the bad field, or Ok: every field must be at least 1.
    pub fn validate(&self) -> crate::Result<()> {
        for (name, v) in [
            ("components", self.components),
            ("iterations", self.iterations),
            ("restarts", self.restarts),
        ] {
            if v == 0 {
                return Err(crate::Error::invalid(name, "must be at least 1, got 0"));
            }
        }
        Ok(())
    }
}

/// A fitted finite mixture.
#[derive(Debug, Clone, Default)]
pub struct FmmResult {
    /// Pose index of each component.
    pub poses: Vec<usize>,
    /// Mixing weights P(c|H), summing to 1.
    pub weights: Vec<f64>,
    /// Per object, per placement: the placement distribution
    /// sum_c P(c|H) Psi(O, H_c), normalised over the object's candidates (uniform when
    /// it is zero everywhere).
    pub placement_probs: Vec<Vec<f64>>,
    /// Per object: responsibilities over the components at the fitted placements.
    pub responsibilities: Vec<Vec<f64>>,
    /// Final log-likelihood (Eq. 5); `-inf` when no K poses explain every object.
    pub log_likelihood: f64,
    /// The fitted placement of each object (0 for given objects), conflict-free when
    /// the initial placements could be.
    pub placements: Vec<usize>,
    /// Log-likelihood of the winning restart after initialisation and after each
    /// EM iteration (never decreasing).
    pub trace: Vec<f64>,
    /// The winning restart.
    pub restart: usize,
}

/// Fits Eq. 5 on `post` by EM; restart `r` draws from `run.child("fmm", r)`
/// ([`SamplerSettings::chain_rng`]).
/// Restarts run in parallel; the best log-likelihood wins (the lowest restart on a
/// tie), so the result is the same for any thread count.
pub fn fit_fmm<P: Posterior>(
    post: &P,
    settings: &FmmSettings,
    run: Stream,
) -> crate::Result<FmmResult> {
    settings.validate()?;
    let n = post.n_objects();
    if n == 0 {
        return Ok(FmmResult::default());
    }
    if post.n_poses() == 0 {
        return Err(crate::Error::invalid(
            "posterior",
            "it has no candidate poses",
        ));
    }
    if let Some(i) = (0..n).find(|&i| post.n_placements(i) == 0) {
        return Err(crate::Error::invalid(
            "posterior",
            format!("object {i} has no candidate placements"),
        ));
    }
    let fits: Vec<Fit> = (0..settings.restarts)
        .into_par_iter()
        .map(|r| {
            let rng = FmmSettings::chain_rng(&run, r);
            Em::new(post, settings.components, rng).fit(settings.iterations)
        })
        .collect::<crate::Result<_>>()?;
    let mut best = 0;
    for (r, f) in fits.iter().enumerate() {
        if f.trace.last() > fits[best].trace.last() {
            best = r;
        }
    }
    let fit = fits.into_iter().nth(best).expect("restarts >= 1");
    let placement_probs = (0..n)
        .map(|i| placement_distribution(post, i, &fit.poses, &fit.weights))
        .collect::<crate::Result<_>>()?;
    Ok(FmmResult {
        log_likelihood: *fit.trace.last().expect("trace holds the initial value"),
        poses: fit.poses,
        weights: fit.weights,
        placement_probs,
        responsibilities: fit.responsibilities,
        placements: fit.placements,
        trace: fit.trace,
        restart: best,
    })
}

/// One restart's outcome.
struct Fit {
    poses: Vec<usize>,
    weights: Vec<f64>,
    placements: Vec<usize>,
    responsibilities: Vec<Vec<f64>>,
    trace: Vec<f64>,
}

/// ln Psi checked for NaN / `+inf`.
fn ln_psi<P: Posterior>(post: &P, i: usize, o: usize, h: usize) -> crate::Result<f64> {
    let v = post.ln_psi(i, o, h);
    if v.is_nan() || v == f64::INFINITY {
        return Err(bad_psi(i, o, h, v));
    }
    Ok(v)
}

/// ln sum_k exp(a_k), `-inf` when every term is.
fn log_sum_exp(a: &[f64]) -> f64 {
    let max = a.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if max == f64::NEG_INFINITY {
        return max;
    }
    max + a.iter().map(|v| (v - max).exp()).sum::<f64>().ln()
}

/// ln sum_k w_k Psi(o, H_k) for object `i` at placement `o`.
fn ln_mixture<P: Posterior>(
    post: &P,
    i: usize,
    o: usize,
    poses: &[usize],
    weights: &[f64],
    buf: &mut Vec<f64>,
) -> crate::Result<f64> {
    buf.clear();
    for (&h, &w) in poses.iter().zip(weights) {
        if w > 0.0 {
            buf.push(w.ln() + ln_psi(post, i, o, h)?);
        }
    }
    Ok(log_sum_exp(buf))
}

/// Object `i`'s placement distribution under the mixture (uniform when zero everywhere).
fn placement_distribution<P: Posterior>(
    post: &P,
    i: usize,
    poses: &[usize],
    weights: &[f64],
) -> crate::Result<Vec<f64>> {
    let np = if post.is_given(i) {
        1
    } else {
        post.n_placements(i)
    };
    let mut buf = Vec::new();
    let lw: Vec<f64> = (0..np)
        .map(|o| ln_mixture(post, i, o, poses, weights, &mut buf))
        .collect::<crate::Result<_>>()?;
    let max = lw.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if max == f64::NEG_INFINITY {
        return Ok(vec![1.0 / np as f64; np]);
    }
    let e: Vec<f64> = lw.iter().map(|v| (v - max).exp()).collect();
    let s: f64 = e.iter().sum();
    Ok(e.into_iter().map(|v| v / s).collect())
}

/// The EM state of one restart.
struct Em<'a, P: Posterior> {
    post: &'a P,
    k: usize,
    rng: crate::rng::Rng,
    cache: RowCache,
    poses: Vec<usize>,
    weights: Vec<f64>,
    o: Vec<usize>,
    buf: Vec<f64>,
    score: Vec<f64>,
}

impl<'a, P: Posterior> Em<'a, P> {
    fn new(post: &'a P, k: usize, rng: crate::rng::Rng) -> Self {
        let n = post.n_objects();
        Em {
            post,
            k,
            rng,
            cache: RowCache::new(post.n_poses(), n + 2),
            poses: Vec::with_capacity(k),
            weights: vec![1.0 / k as f64; k],
            o: vec![0; n],
            buf: Vec::new(),
            score: vec![0.0; post.n_poses()],
        }
    }

    /// Initial poses: each drawn uniformly among the poses with finite Psi for a
    /// uniformly drawn object at a uniformly drawn placement (any pose after 1000
    /// fruitless draws). Then the free objects, in index order, take their best
    /// placement free of conflict with the objects placed so far.
    fn initialise(&mut self) -> crate::Result<()> {
        let post = self.post;
        let n = post.n_objects();
        let mut tries = 0;
        while self.poses.len() < self.k {
            tries += 1;
            if tries > 1000 {
                let h = self.rng.random_range(0..post.n_poses());
                self.poses.push(h);
                continue;
            }
            let i = self.rng.random_range(0..n);
            let o = if post.is_given(i) {
                0
            } else {
                self.rng.random_range(0..post.n_placements(i))
            };
            let row = self.cache.get(post, i, o)?;
            let finite = row.iter().filter(|v| v.is_finite()).count();
            if finite > 0 {
                let t = self.rng.random_range(0..finite);
                let h = row
                    .iter()
                    .enumerate()
                    .filter(|(_, v)| v.is_finite())
                    .nth(t)
                    .map(|(h, _)| h)
                    .expect("t < finite");
                self.poses.push(h);
            }
        }
        let mut placed: Vec<usize> = (0..n).filter(|&i| post.is_given(i)).collect();
        for i in 0..n {
            if !post.is_given(i) {
                if let Some(o) = self.best_placement(i, &placed, None)? {
                    self.o[i] = o;
                }
                placed.push(i);
            }
        }
        Ok(())
    }

    /// The placement of free object `i` maximising ln sum_k w_k Psi among those free
    /// of conflict with `others`; the current one `keep` unless another is strictly
    /// better. `None` when nothing is feasible and there is no current one.
    fn best_placement(
        &mut self,
        i: usize,
        others: &[usize],
        keep: Option<usize>,
    ) -> crate::Result<Option<usize>> {
        let post = self.post;
        let mut best = match keep {
            Some(o) => Some((
                o,
                ln_mixture(post, i, o, &self.poses, &self.weights, &mut self.buf)?,
            )),
            None => None,
        };
        for o in 0..post.n_placements(i) {
            if Some(o) == keep {
                continue;
            }
            let v = ln_mixture(post, i, o, &self.poses, &self.weights, &mut self.buf)?;
            if best.is_some_and(|(_, b)| v <= b) {
                continue;
            }
            if others
                .iter()
                .any(|&j| j != i && post.conflicts(i, o, j, self.o[j]))
            {
                continue;
            }
            best = Some((o, v));
        }
        Ok(best.map(|b| b.0))
    }

    fn log_likelihood(&mut self) -> crate::Result<f64> {
        let mut ll = 0.0;
        for i in 0..self.post.n_objects() {
            ll += ln_mixture(
                self.post,
                i,
                self.o[i],
                &self.poses,
                &self.weights,
                &mut self.buf,
            )?;
        }
        Ok(ll)
    }

    /// r_ik ∝ w_k Psi(O_i, H_k); uniform when every term is zero.
    fn responsibilities(&self) -> crate::Result<Vec<Vec<f64>>> {
        let post = self.post;
        (0..post.n_objects())
            .map(|i| {
                let lw: Vec<f64> = self
                    .poses
                    .iter()
                    .zip(&self.weights)
                    .map(|(&h, &w)| {
                        Ok(if w > 0.0 {
                            w.ln() + ln_psi(post, i, self.o[i], h)?
                        } else {
                            f64::NEG_INFINITY
                        })
                    })
                    .collect::<crate::Result<_>>()?;
                let max = lw.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                if max == f64::NEG_INFINITY {
                    return Ok(vec![1.0 / self.k as f64; self.k]);
                }
                let e: Vec<f64> = lw.iter().map(|v| (v - max).exp()).collect();
                let s: f64 = e.iter().sum();
                Ok(e.into_iter().map(|v| v / s).collect())
            })
            .collect()
    }

    /// H_k = argmax_h sum_i r_ik ln Psi(O_i, h), kept unless strictly better in f64.
    fn update_pose(&mut self, k: usize, r: &[Vec<f64>]) -> crate::Result<()> {
        let post = self.post;
        let n = post.n_objects();
        let members: Vec<usize> = (0..n).filter(|&i| r[i][k] > 0.0).collect();
        if members.is_empty() {
            return Ok(());
        }
        self.score.fill(0.0);
        for &i in &members {
            let ri = r[i][k];
            let row = self.cache.get(post, i, self.o[i])?;
            for (s, &v) in self.score.iter_mut().zip(row) {
                *s += ri * v as f64;
            }
        }
        let mut best = None;
        for (h, &s) in self.score.iter().enumerate() {
            if s > f64::NEG_INFINITY && best.is_none_or(|(_, b)| s > b) {
                best = Some((h, s));
            }
        }
        let Some((h, _)) = best else { return Ok(()) };
        // Rows are f32: confirm in f64 so the objective cannot drop by rounding.
        let q = |h: usize| -> crate::Result<f64> {
            let mut q = 0.0;
            for &i in &members {
                q += r[i][k] * ln_psi(post, i, self.o[i], h)?;
            }
            Ok(q)
        };
        if q(h)? > q(self.poses[k])? {
            self.poses[k] = h;
        }
        Ok(())
    }

    fn fit(mut self, iterations: usize) -> crate::Result<Fit> {
        self.initialise()?;
        let post = self.post;
        let n = post.n_objects();
        let all: Vec<usize> = (0..n).collect();
        let mut ll = self.log_likelihood()?;
        let mut trace = vec![ll];
        for _ in 0..iterations {
            let r = self.responsibilities()?;
            for k in 0..self.k {
                self.weights[k] = r.iter().map(|ri| ri[k]).sum::<f64>() / n as f64;
            }
            for k in 0..self.k {
                self.update_pose(k, &r)?;
            }
            for i in 0..n {
                if !post.is_given(i) {
                    if let Some(o) = self.best_placement(i, &all, Some(self.o[i]))? {
                        self.o[i] = o;
                    }
                }
            }
            let new = self.log_likelihood()?;
            trace.push(new);
            let improved = new > ll + 1e-10 * ll.abs().max(1.0);
            ll = new;
            if !improved {
                break;
            }
        }
        let responsibilities = self.responsibilities()?;
        Ok(Fit {
            poses: self.poses,
            weights: self.weights,
            placements: self.o,
            responsibilities,
            trace,
        })
    }
}
