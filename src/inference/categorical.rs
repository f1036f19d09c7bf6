//! Drawing from a categorical distribution given by unnormalised log weights, and the
//! fixed prior P0 over poses as a cumulative table (built once per run).

use super::Posterior;
use rand::Rng;

/// Log weights more than this below the largest are treated as zero: exp(-50) is about
/// 2e-22, so even 1e5 of them change a total of at least 1 by less than f64 rounding.
pub(crate) const LOG_CUTOFF: f64 = 50.0;

/// Turns the log weights `w` into the running sums of `exp(w - max)` in place and
/// returns the total, or `None` when every weight is `-inf` (or `w` is empty).
/// `w` must hold no NaN.
pub(crate) fn cumulate_log(w: &mut [f64]) -> Option<f64> {
    let max = w.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if max == f64::NEG_INFINITY {
        return None;
    }
    let floor = max - LOG_CUTOFF;
    let mut acc = 0.0;
    for v in w.iter_mut() {
        if *v > floor {
            acc += (*v - max).exp();
        }
        *v = acc;
    }
    Some(acc)
}

/// Turns non-negative linear weights into running sums in place; the total, or `None`
/// when it is zero.
pub(crate) fn cumulate_linear(w: &mut [f64]) -> Option<f64> {
    let mut acc = 0.0;
    for v in w.iter_mut() {
        acc += *v;
        *v = acc;
    }
    (acc > 0.0).then_some(acc)
}

/// Draws an index from running sums `cum` with total `total` (> 0): the first index
/// whose running sum exceeds a uniform draw in [0, total), which always has a
/// positive weight.
pub(crate) fn draw_cumulative<R: Rng + ?Sized>(cum: &[f64], total: f64, rng: &mut R) -> usize {
    let u = rng.random::<f64>() * total;
    cum.partition_point(|&c| c <= u).min(cum.len() - 1)
}

/// Draws an index with probability proportional to `exp(w)`; `w` is overwritten by
/// running sums. `None` when every weight is `-inf`.
pub(crate) fn sample_log<R: Rng + ?Sized>(w: &mut [f64], rng: &mut R) -> Option<usize> {
    let total = cumulate_log(w)?;
    Some(draw_cumulative(w, total, rng))
}

/// The prior P0 over poses: its log values and a cumulative table to draw from.
#[derive(Debug, Clone)]
pub(crate) struct PoseTable {
    /// ln P0(h), unnormalised, as the posterior gives it.
    pub ln_p0: Vec<f64>,
    cum: Vec<f64>,
    total: f64,
}

impl PoseTable {
    /// Reads P0 from `post`; an error when it is empty, holds NaN or `+inf`, or is
    /// zero everywhere.
    pub fn new<P: Posterior>(post: &P) -> crate::Result<Self> {
        let n = post.n_poses();
        if n == 0 {
            return Err(crate::Error::invalid(
                "posterior",
                "it has no candidate poses",
            ));
        }
        let mut ln_p0 = Vec::with_capacity(n);
        for h in 0..n {
            let v = post.ln_p0(h);
            if v.is_nan() || v == f64::INFINITY {
                return Err(crate::Error::invalid(
                    "ln_p0",
                    format!("pose {h} has ln P0 = {v}; expected a finite value or -inf"),
                ));
            }
            ln_p0.push(v);
        }
        let mut cum = ln_p0.clone();
        let total = cumulate_log(&mut cum)
            .ok_or_else(|| crate::Error::invalid("ln_p0", "P0 is zero (-inf) for every pose"))?;
        Ok(PoseTable { ln_p0, cum, total })
    }

    /// Draws a pose from P0.
    pub fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> usize {
        draw_cumulative(&self.cum, self.total, rng)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn sample_log_matches_the_weights() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let lw = [0.0f64, f64::NEG_INFINITY, 1.0, -1.0, -100.0];
        let p: Vec<f64> = {
            let e: Vec<f64> = lw.iter().map(|v| v.exp()).collect();
            let s: f64 = e.iter().sum();
            e.iter().map(|v| v / s).collect()
        };
        let n = 200_000;
        let mut counts = [0usize; 5];
        let mut w = [0.0; 5];
        for _ in 0..n {
            w.copy_from_slice(&lw);
            counts[sample_log(&mut w, &mut rng).unwrap()] += 1;
        }
        assert_eq!(counts[1], 0, "an impossible outcome was drawn");
        for k in 0..5 {
            let f = counts[k] as f64 / n as f64;
            assert!((f - p[k]).abs() < 0.005, "outcome {k}: {f} vs {}", p[k]);
        }
    }

    #[test]
    fn all_impossible_is_none() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut w = [f64::NEG_INFINITY; 3];
        assert_eq!(sample_log(&mut w, &mut rng), None);
        assert_eq!(sample_log(&mut [], &mut rng), None);
    }

    #[test]
    fn huge_log_weights_do_not_overflow() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut w = [1e300, 1e300 - 1000.0];
        assert_eq!(sample_log(&mut w, &mut rng), Some(0));
        let mut w = [-1e300, -1e300 + 0.5];
        assert!(sample_log(&mut w, &mut rng).is_some());
    }
}
