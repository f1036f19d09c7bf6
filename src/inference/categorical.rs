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

/// Draws without replacement from non-negative weights: a Fenwick tree, so each draw
/// and each removal costs O(log n). Rebuilt exactly from the weights whenever the
/// remaining mass falls below 1e-6 of the mass at the last build (or a draw lands on
/// a removed entry through rounding), so rounding stays far below the weights.
#[derive(Debug, Default)]
pub(crate) struct RemovalSampler {
    tree: Vec<f64>,
    total: f64,
    built_total: f64,
}

impl RemovalSampler {
    /// Builds the tree over `w`.
    pub fn build(&mut self, w: &[f64]) {
        let n = w.len();
        self.tree.clear();
        self.tree.push(0.0);
        self.tree.extend_from_slice(w);
        for i in 1..=n {
            let j = i + (i & i.wrapping_neg());
            if j <= n {
                let v = self.tree[i];
                self.tree[j] += v;
            }
        }
        self.total = w.iter().sum();
        self.built_total = self.total;
    }

    /// Sets `w[o]` to zero.
    pub fn remove(&mut self, w: &mut [f64], o: usize) {
        let d = w[o];
        if d == 0.0 {
            return;
        }
        w[o] = 0.0;
        self.total -= d;
        let n = w.len();
        let mut i = o + 1;
        while i <= n {
            self.tree[i] -= d;
            i += i & i.wrapping_neg();
        }
        if self.total < 1e-6 * self.built_total {
            self.build(w);
        }
    }

    /// Draws an index with probability `w[o] / sum(w)`; `None` when every weight is
    /// zero.
    pub fn draw<R: Rng + ?Sized>(&mut self, w: &[f64], rng: &mut R) -> Option<usize> {
        let n = w.len();
        for attempt in 0..2 {
            if self.total <= 0.0 {
                return None;
            }
            let mut u = rng.random::<f64>() * self.total;
            let mut pos = 0;
            let mut mask = if n == 0 {
                0
            } else {
                1 << (usize::BITS - 1 - n.leading_zeros())
            };
            while mask > 0 {
                let next = pos + mask;
                if next <= n && self.tree[next] <= u {
                    u -= self.tree[next];
                    pos = next;
                }
                mask >>= 1;
            }
            if pos < n && w[pos] > 0.0 {
                return Some(pos);
            }
            if attempt == 0 {
                self.build(w);
            }
        }
        // After an exact rebuild a draw lands on a positive weight unless rounding
        // at the very end of the range: take the last positive one.
        w.iter().rposition(|&v| v > 0.0)
    }
}

/// The prior P0 over poses: its log values and a cumulative table to draw from.
#[derive(Debug, Clone)]
pub(crate) struct PoseTable {
    /// ln P0(h), unnormalised, as the posterior gives it.
    pub ln_p0: Vec<f64>,
    /// ln sum_h P0(h), so ln P0(h) - ln_total is normalised.
    pub ln_total: f64,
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
        let max = ln_p0.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let ln_total = max + ln_p0.iter().map(|v| (v - max).exp()).sum::<f64>().ln();
        Ok(PoseTable {
            ln_p0,
            ln_total,
            cum,
            total,
        })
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
    fn removal_sampler_draws_the_remaining_weights() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let base = [0.5, 0.0, 2.0, 1.0, 1e-3, 3.0, 0.25];
        let mut counts = [0usize; 7];
        let n = 100_000;
        let mut fw = RemovalSampler::default();
        for _ in 0..n {
            let mut w = base;
            fw.build(&w);
            fw.remove(&mut w, 5);
            fw.remove(&mut w, 2);
            counts[fw.draw(&w, &mut rng).unwrap()] += 1;
        }
        let rest: f64 = [0.5, 1.0, 1e-3, 0.25].iter().sum();
        for (k, &c) in counts.iter().enumerate() {
            let want = if [1, 2, 5].contains(&k) {
                0.0
            } else {
                base[k] / rest
            };
            let got = c as f64 / n as f64;
            assert!((got - want).abs() < 0.006, "{k}: {got} vs {want}");
        }
        // Removing everything leaves nothing to draw.
        let mut w = base;
        fw.build(&w);
        for o in 0..7 {
            fw.remove(&mut w, o);
        }
        assert_eq!(fw.draw(&w, &mut rng), None);
        // A tiny survivor among huge removed weights is still found exactly.
        let mut w = vec![1e12; 1000];
        w[637] = 1e-3;
        fw.build(&w);
        for o in (0..1000).filter(|&o| o != 637) {
            fw.remove(&mut w, o);
        }
        assert_eq!(fw.draw(&w, &mut rng), Some(637));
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
        let mut w = [1e10, 1e10 - 1000.0];
        assert_eq!(sample_log(&mut w, &mut rng), Some(0));
        let mut w = [-1e300, -1e300 + 0.5];
        assert!(sample_log(&mut w, &mut rng).is_some());
    }
}
