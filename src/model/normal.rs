//! The normal (height term of Eq. 1) and log-normal (distance term) distributions in
//! log space, with closed-form maximum-likelihood fits and a floor on sigma.

use std::f64::consts::TAU;

/// Smallest sigma a fit may return (default floor), in the data's units.
pub const SIGMA_MIN: f64 = 0.02;

fn check(what: &'static str, mu: f64, sigma: f64) -> crate::Result<()> {
    if !mu.is_finite() || !sigma.is_finite() || sigma <= 0.0 {
        return Err(crate::Error::invalid(
            what,
            format!("needs a finite mean and a finite sigma > 0, got mu = {mu}, sigma = {sigma}"),
        ));
    }
    Ok(())
}

/// Weighted mean and standard deviation of the finite values with positive weight.
fn moments(xs: impl Iterator<Item = (f64, f64)>) -> Option<(f64, f64)> {
    let (mut w, mut s1, mut s2) = (0.0, 0.0, 0.0);
    for (x, wi) in xs {
        if x.is_finite() && wi.is_finite() && wi > 0.0 {
            w += wi;
            s1 += wi * x;
            s2 += wi * x * x;
        }
    }
    if w <= 0.0 {
        return None;
    }
    let mean = s1 / w;
    Some((mean, (s2 / w - mean * mean).max(0.0).sqrt()))
}

/// The stored form: `{"mu": .., "sigma": ..}`, validated when read.
#[derive(schemars::JsonSchema, serde::Serialize, serde::Deserialize)]
struct Params {
    mu: f64,
    sigma: f64,
}

/// A normal distribution N(mu, sigma^2).
#[derive(
    Debug, Clone, Copy, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize,
)]
#[serde(try_from = "Params", into = "Params")]
pub struct Normal {
    mu: f64,
    sigma: f64,
}

impl TryFrom<Params> for Normal {
    type Error = crate::Error;
    fn try_from(p: Params) -> crate::Result<Self> {
        Normal::new(p.mu, p.sigma)
    }
}

impl From<Normal> for Params {
    fn from(v: Normal) -> Self {
        Params {
            mu: v.mu,
            sigma: v.sigma,
        }
    }
}

impl Normal {
    /// Validated: finite mu, finite sigma > 0.
    pub fn new(mu: f64, sigma: f64) -> crate::Result<Self> {
        check("normal", mu, sigma)?;
        Ok(Normal { mu, sigma })
    }

    /// Mean.
    pub fn mu(&self) -> f64 {
        self.mu
    }

    /// Standard deviation.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// `ln p(x)`.
    pub fn ln_pdf(&self, x: f64) -> f64 {
        let z = (x - self.mu) / self.sigma;
        -0.5 * z * z - self.sigma.ln() - 0.5 * TAU.ln()
    }

    /// Weighted maximum-likelihood fit (mean, and the biased sd floored at `sigma_min`);
    /// `None` without positive weight.
    pub fn fit(xs: &[f64], weights: Option<&[f64]>, sigma_min: f64) -> Option<Self> {
        let (mu, sd) = moments(
            xs.iter()
                .enumerate()
                .map(|(i, &x)| (x, weights.map_or(1.0, |w| w[i]))),
        )?;
        Normal::new(mu, sd.max(sigma_min)).ok()
    }
}

/// A log-normal distribution: ln d ~ N(mu, sigma^2), d > 0.
#[derive(
    Debug, Clone, Copy, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize,
)]
#[serde(try_from = "Params", into = "Params")]
pub struct LogNormal {
    mu: f64,
    sigma: f64,
}

impl TryFrom<Params> for LogNormal {
    type Error = crate::Error;
    fn try_from(p: Params) -> crate::Result<Self> {
        LogNormal::new(p.mu, p.sigma)
    }
}

impl From<LogNormal> for Params {
    fn from(v: LogNormal) -> Self {
        Params {
            mu: v.mu,
            sigma: v.sigma,
        }
    }
}

impl LogNormal {
    /// Validated: finite mu, finite sigma > 0.
    pub fn new(mu: f64, sigma: f64) -> crate::Result<Self> {
        check("log-normal", mu, sigma)?;
        Ok(LogNormal { mu, sigma })
    }

    /// Mean of ln d.
    pub fn mu(&self) -> f64 {
        self.mu
    }

    /// Standard deviation of ln d.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// The median, e^mu.
    pub fn median(&self) -> f64 {
        self.mu.exp()
    }

    /// `ln p(d) = -ln d - ln sigma - ln(2 pi)/2 - (ln d - mu)^2 / (2 sigma^2)`;
    /// -inf for d <= 0.
    pub fn ln_pdf(&self, d: f64) -> f64 {
        if d.is_nan() || d <= 0.0 {
            return f64::NEG_INFINITY;
        }
        let l = d.ln();
        let z = (l - self.mu) / self.sigma;
        -l - 0.5 * z * z - self.sigma.ln() - 0.5 * TAU.ln()
    }

    /// Weighted maximum-likelihood fit on ln d of the positive values (sigma floored
    /// at `sigma_min`, on the log scale); `None` without positive weight.
    pub fn fit(ds: &[f64], weights: Option<&[f64]>, sigma_min: f64) -> Option<Self> {
        let logs = ds
            .iter()
            .enumerate()
            .filter(|(_, &d)| d > 0.0)
            .map(|(i, &d)| (d.ln(), weights.map_or(1.0, |w| w[i])));
        let (mu, sd) = moments(logs)?;
        LogNormal::new(mu, sd.max(sigma_min)).ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn integral(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
        let n = 400_000;
        let h = (b - a) / n as f64;
        (0..n).map(|i| f(a + (i as f64 + 0.5) * h).exp() * h).sum()
    }

    #[test]
    fn densities_integrate_to_one() {
        let n = Normal::new(0.7, 0.1).unwrap();
        assert!((integral(|x| n.ln_pdf(x), -1.0, 2.5) - 1.0).abs() < 1e-6);
        let l = LogNormal::new(-0.5, 0.4).unwrap();
        assert!((integral(|d| l.ln_pdf(d), 1e-9, 20.0) - 1.0).abs() < 1e-5);
        assert_eq!(l.ln_pdf(0.0), f64::NEG_INFINITY);
        assert!(Normal::new(0.0, 0.0).is_err());
        assert!(LogNormal::new(f64::INFINITY, 1.0).is_err());
    }

    #[test]
    fn closed_form_fits_match_the_textbook_estimates() {
        let xs = [0.5, 0.7, 0.9, 1.1];
        let n = Normal::fit(&xs, None, 1e-9).unwrap();
        assert!((n.mu() - 0.8).abs() < 1e-12);
        assert!((n.sigma() - 0.05f64.sqrt()).abs() < 1e-12);
        // Weights act as repeats.
        let w = Normal::fit(&[0.5, 1.1], Some(&[3.0, 1.0]), 1e-9).unwrap();
        let r = Normal::fit(&[0.5, 0.5, 0.5, 1.1], None, 1e-9).unwrap();
        assert!((w.mu() - r.mu()).abs() < 1e-12 && (w.sigma() - r.sigma()).abs() < 1e-12);
        // The floor guards a category seen once.
        assert_eq!(
            Normal::fit(&[0.3], None, SIGMA_MIN).unwrap().sigma(),
            SIGMA_MIN
        );
        let l = LogNormal::fit(&[1.0, std::f64::consts::E], None, 1e-9).unwrap();
        assert!((l.mu() - 0.5).abs() < 1e-12 && (l.sigma() - 0.5).abs() < 1e-12);
        assert!(LogNormal::fit(&[0.0, -1.0], None, SIGMA_MIN).is_none());
        let text = serde_json::to_string(&l).unwrap();
        assert_eq!(serde_json::from_str::<LogNormal>(&text).unwrap(), l);
        assert!(serde_json::from_str::<Normal>(r#"{"mu":0,"sigma":0}"#).is_err());
    }
}
