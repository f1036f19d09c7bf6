//! Modified Bessel functions of the first kind for the von Mises normaliser:
//! `ln I0(x)` and `A(x) = I1(x) / I0(x)`, x >= 0, in a form that never overflows.
//!
//! Polynomial approximations of Abramowitz & Stegun 9.8.1-9.8.4 below x = 30 (relative
//! error below 2e-7 for I0, 3e-7 for I1), the asymptotic series 9.7.1 above; for
//! x >= 3.75 the factor `e^x / sqrt(x)` is kept in log space, so `ln I0(1e6)` is as
//! accurate as `ln I0(1)`.

/// `ln I0(x)` for x >= 0 (A&S 9.8.1, 9.8.2). NaN for negative or NaN x.
pub fn ln_i0(x: f64) -> f64 {
    if x.is_nan() || x < 0.0 {
        return f64::NAN;
    }
    if x < 3.75 {
        let t = (x / 3.75) * (x / 3.75);
        (1.0 + t
            * (3.515_622_9
                + t * (3.089_942_4
                    + t * (1.206_749_2 + t * (0.265_973_2 + t * (0.036_076_8 + t * 0.004_581_3))))))
            .ln()
    } else if x < ASYMPTOTIC_FROM {
        x - 0.5 * x.ln() + i0_scaled_poly(3.75 / x).ln()
    } else {
        x - 0.5 * (std::f64::consts::TAU * x).ln() + asymptotic_sum(0.0, x).ln()
    }
}

/// From here on the asymptotic expansion is used (its error, about the first omitted
/// term, is below 1e-15 for 14 terms at x = 30).
const ASYMPTOTIC_FROM: f64 = 30.0;

/// `sqrt(2 pi x) e^-x I_nu(x)` by the asymptotic series (A&S 9.7.1):
/// sum_k (-1)^k prod_{j=1..k} (4 nu^2 - (2j-1)^2) / (k! (8x)^k), 14 terms.
fn asymptotic_sum(nu: f64, x: f64) -> f64 {
    let mu = 4.0 * nu * nu;
    let (mut term, mut sum) = (1.0, 1.0);
    for k in 1..=14 {
        let j = (2 * k - 1) as f64;
        term *= -(mu - j * j) / (k as f64 * 8.0 * x);
        sum += term;
    }
    sum
}

/// `sqrt(x) e^-x I0(x)` as a polynomial in t = 3.75 / x (A&S 9.8.2), x >= 3.75.
fn i0_scaled_poly(t: f64) -> f64 {
    0.398_942_28
        + t * (0.013_285_92
            + t * (0.002_253_19
                + t * (-0.001_575_65
                    + t * (0.009_162_81
                        + t * (-0.020_577_06
                            + t * (0.026_355_37 + t * (-0.016_476_33 + t * 0.003_923_77)))))))
}

/// `sqrt(x) e^-x I1(x)` as a polynomial in t = 3.75 / x (A&S 9.8.4), x >= 3.75.
fn i1_scaled_poly(t: f64) -> f64 {
    0.398_942_28
        + t * (-0.039_880_24
            + t * (-0.003_620_18
                + t * (0.001_638_01
                    + t * (-0.010_315_55
                        + t * (0.022_829_67
                            + t * (-0.028_953_12 + t * (0.017_876_54 - t * 0.004_200_59)))))))
}

/// `A(x) = I1(x) / I0(x)` for x >= 0: the mean resultant length of a von Mises with
/// concentration x; increasing from 0 (x = 0) towards 1 (x -> inf).
pub fn bessel_ratio(x: f64) -> f64 {
    if x.is_nan() || x < 0.0 {
        return f64::NAN;
    }
    if x < 3.75 {
        let t = (x / 3.75) * (x / 3.75);
        let i1 = x
            * (0.5
                + t * (0.878_905_94
                    + t * (0.514_988_69
                        + t * (0.150_849_34
                            + t * (0.026_587_33 + t * (0.003_015_32 + t * 0.000_324_11))))));
        i1 / ln_i0(x).exp()
    } else if x < ASYMPTOTIC_FROM {
        let t = 3.75 / x;
        i1_scaled_poly(t) / i0_scaled_poly(t)
    } else {
        asymptotic_sum(1.0, x) / asymptotic_sum(0.0, x)
    }
}

/// The x with `A(x) = r`, 0 <= r < 1: the maximum-likelihood von Mises concentration
/// for mean resultant length r (bisection on the increasing A, to 1e-10 relative).
/// Returns 0 for r <= 0 and `f64::INFINITY` for r >= 1.
pub fn inverse_bessel_ratio(r: f64) -> f64 {
    if r.is_nan() {
        return f64::NAN;
    }
    if r <= 0.0 {
        return 0.0;
    }
    if r >= 1.0 {
        return f64::INFINITY;
    }
    // A(x) ~ 1 - 1/(2x) for large x, so x <= 1/(1-r) brackets the root.
    let (mut lo, mut hi) = (0.0, 1.0 / (1.0 - r) + 1.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if bessel_ratio(mid) < r {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-10 * hi.max(1e-10) {
            break;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `ln I0(x)` and `ln I1(x)` by their power series summed in log space
    /// (sum_k (x/2)^(2k+nu) / (k! (k+nu)!)), exact to f64 rounding for moderate x.
    fn series(x: f64, nu: u32) -> f64 {
        let lx = (x / 2.0).ln();
        let terms: Vec<f64> = (0..4000u32)
            .map(|k| {
                let k = k as f64;
                (2.0 * k + nu as f64) * lx - ln_gamma(k + 1.0) - ln_gamma(k + nu as f64 + 1.0)
            })
            .collect();
        let m = terms.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        m + terms.iter().map(|t| (t - m).exp()).sum::<f64>().ln()
    }

    /// ln Gamma by Stirling with the 1/(12x) .. terms after shifting x above 10.
    fn ln_gamma(mut x: f64) -> f64 {
        let mut shift = 0.0;
        while x < 10.0 {
            shift -= x.ln();
            x += 1.0;
        }
        shift + (x - 0.5) * x.ln() - x + 0.5 * (2.0 * std::f64::consts::PI).ln() + 1.0 / (12.0 * x)
            - 1.0 / (360.0 * x.powi(3))
            + 1.0 / (1260.0 * x.powi(5))
    }

    #[test]
    fn ln_i0_matches_the_power_series() {
        for &x in &[
            1e-6, 0.1, 0.5, 1.0, 2.0, 3.7, 3.75, 3.8, 5.0, 10.0, 50.0, 200.0, 700.0,
        ] {
            let want = series(x, 0);
            let got = ln_i0(x);
            // 2e-7 relative on I0 is 2e-7 absolute on ln I0.
            assert!((got - want).abs() < 3e-7, "x = {x}: {got} vs {want}");
        }
        assert_eq!(ln_i0(0.0), 0.0);
        assert!(ln_i0(-1.0).is_nan());
        // No overflow far beyond f64's exp range: ln I0(x) ~ x - ln(2 pi x)/2.
        let x = 1e6;
        let asym = x - 0.5 * (2.0 * std::f64::consts::PI * x).ln();
        assert!((ln_i0(x) - asym).abs() < 1e-6);
    }

    #[test]
    fn the_ratio_matches_the_series_and_inverts() {
        for &x in &[1e-4, 0.3, 1.0, 3.0, 3.75, 4.0, 8.0, 30.0, 300.0] {
            let want = (series(x, 1) - series(x, 0)).exp();
            assert!((bessel_ratio(x) - want).abs() < 1e-6, "x = {x}");
            let back = inverse_bessel_ratio(bessel_ratio(x));
            assert!((back - x).abs() <= 1e-6 * x.max(1.0), "x = {x}: {back}");
        }
        assert_eq!(inverse_bessel_ratio(0.0), 0.0);
        assert_eq!(inverse_bessel_ratio(1.0), f64::INFINITY);
        // A is increasing.
        let mut last = 0.0;
        for k in 1..2000 {
            let a = bessel_ratio(k as f64 * 0.01);
            assert!(a > last);
            last = a;
        }
    }
}
