//! The von Mises distribution of an angle (the relative-angle and orientation terms of
//! Eq. 1), in log space, with its maximum-likelihood fit and a sampler.

use super::bessel::{inverse_bessel_ratio, ln_i0};
use rand::Rng;
use std::f64::consts::{PI, TAU};

/// Most concentration a fit may return (default cap): 400 is a spread of about 3°.
pub const KAPPA_MAX: f64 = 400.0;

/// A von Mises distribution: mean direction `mu` (radians) and concentration `kappa`
/// (0 = uniform on the circle).
#[derive(
    Debug, Clone, Copy, PartialEq, schemars::JsonSchema, serde::Serialize, serde::Deserialize,
)]
#[serde(try_from = "Params", into = "Params")]
pub struct VonMises {
    mu: f64,
    kappa: f64,
    ln_norm: f64,
}

/// The stored form: `{"mu": .., "kappa": ..}`, validated when read.
#[derive(schemars::JsonSchema, serde::Serialize, serde::Deserialize)]
struct Params {
    mu: f64,
    kappa: f64,
}

impl TryFrom<Params> for VonMises {
    type Error = crate::Error;
    fn try_from(p: Params) -> crate::Result<Self> {
        VonMises::new(p.mu, p.kappa)
    }
}

impl From<VonMises> for Params {
    fn from(v: VonMises) -> Self {
        Params {
            mu: v.mu,
            kappa: v.kappa,
        }
    }
}

impl VonMises {
    /// Validated at construction: `mu` finite (wrapped to (-pi, pi]), `kappa` finite
    /// and >= 0.
    pub fn new(mu: f64, kappa: f64) -> crate::Result<Self> {
        if !mu.is_finite() || !kappa.is_finite() || kappa < 0.0 {
            return Err(crate::Error::invalid(
                "von Mises",
                format!("needs a finite mean and a finite concentration >= 0, got mu = {mu}, kappa = {kappa}"),
            ));
        }
        Ok(VonMises {
            mu: crate::math::wrap_angle(mu),
            kappa,
            ln_norm: -(TAU.ln() + ln_i0(kappa)),
        })
    }

    /// Mean direction, radians in (-pi, pi].
    pub fn mu(&self) -> f64 {
        self.mu
    }

    /// Concentration.
    pub fn kappa(&self) -> f64 {
        self.kappa
    }

    /// `ln p(theta) = kappa cos(theta - mu) - ln(2 pi I0(kappa))`.
    pub fn ln_pdf(&self, theta: f64) -> f64 {
        self.kappa * (theta - self.mu).cos() + self.ln_norm
    }

    /// Maximum-likelihood fit to weighted angles: mu = the mean direction, kappa =
    /// A^-1(R) with R the weighted mean resultant length (SPEC 4), capped at
    /// `kappa_max`. `None` when the total weight is not positive.
    pub fn fit(angles: &[f64], weights: Option<&[f64]>, kappa_max: f64) -> Option<Self> {
        let (mut c, mut s, mut w) = (0.0, 0.0, 0.0);
        for (i, &a) in angles.iter().enumerate() {
            let wi = weights.map_or(1.0, |ws| ws[i]);
            if !(a.is_finite() && wi.is_finite() && wi > 0.0) {
                continue;
            }
            c += wi * a.cos();
            s += wi * a.sin();
            w += wi;
        }
        if w <= 0.0 {
            return None;
        }
        let r = (c * c + s * s).sqrt() / w;
        let kappa = inverse_bessel_ratio(r.min(1.0)).min(kappa_max);
        let mu = if r > 0.0 { s.atan2(c) } else { 0.0 };
        VonMises::new(mu, kappa).ok()
    }

    /// One draw (Best & Fisher 1979), radians in (-pi, pi].
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        if self.kappa < 1e-8 {
            return crate::math::wrap_angle(rng.random_range(-PI..PI));
        }
        let k = self.kappa;
        let tau = 1.0 + (1.0 + 4.0 * k * k).sqrt();
        let rho = (tau - (2.0 * tau).sqrt()) / (2.0 * k);
        let r = (1.0 + rho * rho) / (2.0 * rho);
        loop {
            let u1: f64 = rng.random();
            let z = (PI * u1).cos();
            let f = (1.0 + r * z) / (r + z);
            let c = k * (r - f);
            let u2: f64 = rng.random();
            if c * (2.0 - c) - u2 > 0.0 || (c / u2).ln() + 1.0 - c >= 0.0 {
                let u3: f64 = rng.random();
                let theta = if u3 > 0.5 { f.acos() } else { -f.acos() };
                return crate::math::wrap_angle(self.mu + theta);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stored_form_is_validated() {
        let vm = VonMises::new(0.5, 2.0).unwrap();
        let text = serde_json::to_string(&vm).unwrap();
        assert_eq!(serde_json::from_str::<VonMises>(&text).unwrap(), vm);
        assert!(serde_json::from_str::<VonMises>(r#"{"mu":0,"kappa":-1}"#).is_err());
    }

    #[test]
    fn the_density_integrates_to_one() {
        for &k in &[0.0, 0.3, 2.0, 20.0, 300.0] {
            let vm = VonMises::new(1.0, k).unwrap();
            let n = 200_000;
            let h = TAU / n as f64;
            let total: f64 = (0..n)
                .map(|i| vm.ln_pdf(-PI + (i as f64 + 0.5) * h).exp() * h)
                .sum();
            assert!((total - 1.0).abs() < 1e-5, "kappa {k}: {total}");
        }
        assert!(VonMises::new(0.0, -1.0).is_err());
        assert!(VonMises::new(f64::NAN, 1.0).is_err());
    }

    #[test]
    fn fitting_samples_recovers_the_parameters() {
        let mut rng = crate::rng::stream(7, "test-von-mises", 0);
        for &(mu, k) in &[(0.5, 0.5), (-2.0, 4.0), (3.0, 40.0)] {
            let vm = VonMises::new(mu, k).unwrap();
            let xs: Vec<f64> = (0..20_000).map(|_| vm.sample(&mut rng)).collect();
            let fit = VonMises::fit(&xs, None, KAPPA_MAX).unwrap();
            let dmu = crate::math::wrap_angle(fit.mu() - mu).abs();
            assert!(dmu < 0.05, "mu {mu}: {}", fit.mu());
            assert!(
                (fit.kappa() / k - 1.0).abs() < 0.05,
                "kappa {k}: {}",
                fit.kappa()
            );
        }
        // Identical angles hit the cap; no data gives None.
        let fit = VonMises::fit(&[0.2; 5], None, KAPPA_MAX).unwrap();
        assert_eq!(fit.kappa(), KAPPA_MAX);
        assert!(VonMises::fit(&[], None, KAPPA_MAX).is_none());
    }

    /// Samples follow the density: a chi-square-like check on 36 bins, each bin's
    /// count within 5 standard deviations of its expectation.
    #[test]
    fn samples_follow_the_density() {
        let vm = VonMises::new(-1.0, 3.0).unwrap();
        let mut rng = crate::rng::stream(3, "test-von-mises", 1);
        let n = 100_000;
        let bins = 36;
        let mut counts = vec![0usize; bins];
        for _ in 0..n {
            let t = vm.sample(&mut rng);
            let b = (((t + PI) / TAU) * bins as f64).floor() as usize;
            counts[b.min(bins - 1)] += 1;
        }
        for (b, &c) in counts.iter().enumerate() {
            let (a0, a1) = (
                -PI + b as f64 * TAU / 36.0,
                -PI + (b + 1) as f64 * TAU / 36.0,
            );
            let p: f64 = (0..100)
                .map(|i| {
                    vm.ln_pdf(a0 + (i as f64 + 0.5) * (a1 - a0) / 100.0).exp() * (a1 - a0) / 100.0
                })
                .sum();
            let e = p * n as f64;
            assert!(
                (c as f64 - e).abs() < 5.0 * e.sqrt() + 1.0,
                "bin {b}: {c} vs {e:.1}"
            );
        }
    }
}
