//! L2-regularised logistic regression fitted by Newton's method (IRLS), on
//! standardised features, for the classifier baseline.
//!
//! Minimises sum_i w_i [log(1 + exp(z_i)) - y_i z_i] + (lambda / 2) |beta|^2 with
//! z_i = b + beta . x_i (the bias b is not penalised), x standardised by the training
//! rows' mean and standard deviation (a constant feature gets weight 0).

use nalgebra::{DMatrix, DVector};

/// Fitting settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogisticSettings {
    /// L2 penalty on the standardised weights (default 1.0).
    pub lambda: f64,
    /// Newton iterations at most (default 50).
    pub max_iter: usize,
    /// Stop when the largest step component is below this (default 1e-8).
    pub tol: f64,
}

impl Default for LogisticSettings {
    fn default() -> Self {
        LogisticSettings {
            lambda: 1.0,
            max_iter: 50,
            tol: 1e-8,
        }
    }
}

/// A fitted model.
#[derive(Debug, Clone, PartialEq)]
pub struct Logistic {
    /// Feature means (standardisation).
    pub mean: Vec<f64>,
    /// Feature scales (standardisation; 0 for a constant feature).
    pub inv_std: Vec<f64>,
    /// Bias.
    pub bias: f64,
    /// Weights on standardised features.
    pub weights: Vec<f64>,
    /// Newton iterations used.
    pub iterations: usize,
}

/// log(1 + exp(z)) without overflow.
fn softplus(z: f64) -> f64 {
    if z > 0.0 {
        z + (-z).exp().ln_1p()
    } else {
        z.exp().ln_1p()
    }
}

/// The logistic function.
pub fn sigmoid(z: f64) -> f64 {
    if z >= 0.0 {
        1.0 / (1.0 + (-z).exp())
    } else {
        let e = z.exp();
        e / (1.0 + e)
    }
}

impl Logistic {
    /// Fits rows `x` (each of the same length) with labels `y` (true = positive) and
    /// row weights `w`. Errors on empty or ragged input or non-finite values.
    pub fn fit(
        x: &[Vec<f64>],
        y: &[bool],
        w: &[f64],
        settings: &LogisticSettings,
    ) -> crate::Result<Logistic> {
        let n = x.len();
        if n == 0 || y.len() != n || w.len() != n {
            return Err(crate::Error::invalid(
                "logistic regression data",
                format!("{n} rows, {} labels, {} weights", y.len(), w.len()),
            ));
        }
        let d = x[0].len();
        if x.iter()
            .any(|r| r.len() != d || r.iter().any(|v| !v.is_finite()))
            || w.iter().any(|v| !v.is_finite() || *v < 0.0)
        {
            return Err(crate::Error::invalid(
                "logistic regression data",
                "rows must have equal length and finite values, weights finite and >= 0",
            ));
        }
        if !(settings.lambda.is_finite() && settings.lambda > 0.0) {
            return Err(crate::Error::invalid(
                "logistic lambda",
                format!("{} must be > 0", settings.lambda),
            ));
        }
        let wsum: f64 = w.iter().sum();
        let mut mean = vec![0.0; d];
        for (r, &wi) in x.iter().zip(w) {
            for k in 0..d {
                mean[k] += wi * r[k] / wsum.max(1e-300);
            }
        }
        let mut var = vec![0.0; d];
        for (r, &wi) in x.iter().zip(w) {
            for k in 0..d {
                var[k] += wi * (r[k] - mean[k]).powi(2) / wsum.max(1e-300);
            }
        }
        let inv_std: Vec<f64> = var
            .iter()
            .map(|&v| if v > 1e-12 { 1.0 / v.sqrt() } else { 0.0 })
            .collect();
        // Design matrix with the bias column first.
        let m = d + 1;
        let mut a = DMatrix::<f64>::zeros(n, m);
        for (i, r) in x.iter().enumerate() {
            a[(i, 0)] = 1.0;
            for k in 0..d {
                a[(i, k + 1)] = (r[k] - mean[k]) * inv_std[k];
            }
        }
        let yv: Vec<f64> = y.iter().map(|&b| if b { 1.0 } else { 0.0 }).collect();
        let mut beta = DVector::<f64>::zeros(m);
        let mut iterations = 0;
        for it in 0..settings.max_iter {
            iterations = it + 1;
            let z = &a * &beta;
            let mut grad = DVector::<f64>::zeros(m);
            let mut hess = DMatrix::<f64>::zeros(m, m);
            let mut aw = a.clone();
            for i in 0..n {
                let p = sigmoid(z[i]);
                let g = w[i] * (p - yv[i]);
                let h = (w[i] * p * (1.0 - p)).max(1e-12 * w[i]);
                for k in 0..m {
                    grad[k] += g * a[(i, k)];
                    aw[(i, k)] *= h;
                }
            }
            hess.gemm_tr(1.0, &a, &aw, 0.0);
            for k in 1..m {
                grad[k] += settings.lambda * beta[k];
                hess[(k, k)] += settings.lambda;
            }
            // A tiny ridge on the bias too, so a separable one-class set stays solvable.
            hess[(0, 0)] += 1e-9;
            let Some(chol) = hess.cholesky() else {
                return Err(crate::Error::invalid(
                    "logistic regression",
                    "the Newton system is not positive definite",
                ));
            };
            let step = chol.solve(&grad);
            // Backtracking on the objective keeps Newton monotone far from the optimum.
            let f0 = objective(&a, &yv, w, &beta, settings.lambda);
            let mut t = 1.0;
            let mut next = &beta - &step * t;
            while objective(&a, &yv, w, &next, settings.lambda) > f0 + 1e-12 && t > 1e-6 {
                t *= 0.5;
                next = &beta - &step * t;
            }
            let moved = (&step * t).amax();
            beta = next;
            if moved < settings.tol {
                break;
            }
        }
        Ok(Logistic {
            mean,
            inv_std,
            bias: beta[0],
            weights: beta.iter().skip(1).copied().collect(),
            iterations,
        })
    }

    /// The linear score z = b + beta . standardised(x).
    pub fn logit(&self, x: &[f64]) -> f64 {
        self.bias
            + x.iter()
                .zip(&self.mean)
                .zip(&self.inv_std)
                .zip(&self.weights)
                .map(|(((v, m), s), b)| (v - m) * s * b)
                .sum::<f64>()
    }

    /// P(positive | x).
    pub fn probability(&self, x: &[f64]) -> f64 {
        sigmoid(self.logit(x))
    }
}

/// The penalised negative log-likelihood of `beta` on the standardised design `a`.
fn objective(a: &DMatrix<f64>, y: &[f64], w: &[f64], beta: &DVector<f64>, lambda: f64) -> f64 {
    let z = a * beta;
    let nll: f64 = (0..a.nrows())
        .map(|i| w[i] * (softplus(z[i]) - y[i] * z[i]))
        .sum();
    nll + 0.5 * lambda * beta.iter().skip(1).map(|b| b * b).sum::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng as _;

    /// The objective in raw (unstandardised) terms, for finite differences.
    fn raw_objective(m: &Logistic, x: &[Vec<f64>], y: &[bool], w: &[f64], lambda: f64) -> f64 {
        let nll: f64 = x
            .iter()
            .zip(y)
            .zip(w)
            .map(|((r, &yi), wi)| {
                let z = m.logit(r);
                wi * (softplus(z) - if yi { z } else { 0.0 })
            })
            .sum();
        nll + 0.5 * lambda * m.weights.iter().map(|b| b * b).sum::<f64>()
    }

    fn data(n: usize, truth: &[f64], bias: f64, seed: u64) -> (Vec<Vec<f64>>, Vec<bool>) {
        let mut rng = crate::rng::stream(seed, "logistic-test", 0);
        let mut x = Vec::new();
        let mut y = Vec::new();
        for _ in 0..n {
            let r: Vec<f64> = truth.iter().map(|_| rng.random_range(-2.0..2.0)).collect();
            let z = bias + r.iter().zip(truth).map(|(a, b)| a * b).sum::<f64>();
            y.push(rng.random_range(0.0..1.0) < sigmoid(z));
            x.push(r);
        }
        (x, y)
    }

    #[test]
    fn gradient_vanishes_at_the_fit_by_finite_differences() {
        let (x, y) = data(300, &[1.5, -0.7, 0.0], 0.3, 1);
        let w = vec![1.0; x.len()];
        let lambda = 2.0;
        let m = Logistic::fit(
            &x,
            &y,
            &w,
            &LogisticSettings {
                lambda,
                ..Default::default()
            },
        )
        .unwrap();
        let f0 = raw_objective(&m, &x, &y, &w, lambda);
        let h = 1e-5;
        for k in 0..=m.weights.len() {
            let mut p = m.clone();
            let mut q = m.clone();
            if k == 0 {
                p.bias += h;
                q.bias -= h;
            } else {
                p.weights[k - 1] += h;
                q.weights[k - 1] -= h;
            }
            let g = (raw_objective(&p, &x, &y, &w, lambda) - raw_objective(&q, &x, &y, &w, lambda))
                / (2.0 * h);
            assert!(g.abs() < 1e-4, "d/d{k} = {g}");
            // And it is a minimum: moving away raises the objective.
            assert!(raw_objective(&p, &x, &y, &w, lambda) >= f0 - 1e-9);
        }
    }

    #[test]
    fn matches_brute_force_gradient_descent() {
        let (x, y) = data(120, &[0.8, -1.2], -0.4, 2);
        let w: Vec<f64> = (0..x.len()).map(|i| 1.0 + (i % 3) as f64).collect();
        let lambda = 0.5;
        let m = Logistic::fit(
            &x,
            &y,
            &w,
            &LogisticSettings {
                lambda,
                ..Default::default()
            },
        )
        .unwrap();
        // Plain gradient descent on the same standardised problem.
        let mut gd = m.clone();
        gd.bias = 0.0;
        gd.weights.iter_mut().for_each(|b| *b = 0.0);
        for _ in 0..20_000 {
            let mut gb = 0.0;
            let mut gw = vec![0.0; gd.weights.len()];
            for ((r, &yi), wi) in x.iter().zip(&y).zip(&w) {
                let e = wi * (gd.probability(r) - if yi { 1.0 } else { 0.0 });
                gb += e;
                for (k, g) in gw.iter_mut().enumerate() {
                    *g += e * (r[k] - gd.mean[k]) * gd.inv_std[k];
                }
            }
            gd.bias -= 1e-3 * gb;
            for (b, g) in gd.weights.iter_mut().zip(&gw) {
                *b -= 1e-3 * (g + lambda * *b);
            }
        }
        assert!((gd.bias - m.bias).abs() < 1e-4, "{} vs {}", gd.bias, m.bias);
        for k in 0..m.weights.len() {
            assert!((gd.weights[k] - m.weights[k]).abs() < 1e-4);
        }
    }

    #[test]
    fn recovers_the_generating_weights_and_separates_a_separable_set() {
        // Large noisy sample: weights near the truth (standardised by std of U(-2,2)).
        let truth = [2.0, -1.0, 0.5];
        let (x, y) = data(20_000, &truth, 0.5, 3);
        let w = vec![1.0; x.len()];
        let m = Logistic::fit(&x, &y, &w, &LogisticSettings::default()).unwrap();
        let sd = (16.0f64 / 12.0).sqrt();
        for (k, t) in truth.iter().enumerate() {
            let raw = m.weights[k] * m.inv_std[k];
            assert!(
                (raw - t).abs() < 0.1,
                "weight {k}: {raw} vs {t} (scaled {})",
                m.weights[k] / sd
            );
        }
        // Separable: x0 > 0.3 is positive. Every training row is classified right.
        let xs: Vec<Vec<f64>> = (0..200)
            .map(|i| vec![i as f64 / 100.0 - 1.0, (i % 7) as f64])
            .collect();
        let ys: Vec<bool> = xs.iter().map(|r| r[0] > 0.3).collect();
        let ws = vec![1.0; xs.len()];
        let s = Logistic::fit(
            &xs,
            &ys,
            &ws,
            &LogisticSettings {
                lambda: 1e-3,
                ..Default::default()
            },
        )
        .unwrap();
        for (r, &yi) in xs.iter().zip(&ys) {
            assert_eq!(s.probability(r) > 0.5, yi, "row {r:?}");
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        let s = LogisticSettings::default();
        assert!(Logistic::fit(&[], &[], &[], &s).is_err());
        assert!(Logistic::fit(
            &[vec![1.0], vec![1.0, 2.0]],
            &[true, false],
            &[1.0, 1.0],
            &s
        )
        .is_err());
        assert!(Logistic::fit(&[vec![f64::NAN]], &[true], &[1.0], &s).is_err());
        let bad = LogisticSettings { lambda: 0.0, ..s };
        assert!(Logistic::fit(&[vec![1.0]], &[true], &[1.0], &bad).is_err());
        // A constant column is fine.
        let m = Logistic::fit(
            &[vec![1.0, 3.0], vec![2.0, 3.0]],
            &[true, false],
            &[1.0, 1.0],
            &s,
        )
        .unwrap();
        assert_eq!(m.inv_std[1], 0.0);
    }
}
