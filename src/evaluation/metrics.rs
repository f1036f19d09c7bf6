//! Summaries of errors: mean, standard error and count per category, and the average
//! over categories (Table 1's AVG row).

/// Mean, standard error of the mean and sample count of some errors, metres.
#[derive(Debug, Clone, Copy, PartialEq, schemars::JsonSchema, serde::Serialize)]
pub struct Summary {
    /// Mean (`null` in JSON when n = 0).
    #[schemars(with = "Option<f64>")]
    pub mean: f64,
    /// Standard error of the mean: sample standard deviation (n - 1) / sqrt(n);
    /// 0 when n < 2 (`null` in JSON when n = 0).
    #[schemars(with = "Option<f64>")]
    pub stderr: f64,
    /// Samples.
    pub n: usize,
}

impl Summary {
    /// The summary of `samples` (summed in order, so the result is deterministic).
    /// An empty slice gives mean NaN and n = 0.
    pub fn of(samples: &[f64]) -> Summary {
        let n = samples.len();
        if n == 0 {
            return Summary {
                mean: f64::NAN,
                stderr: f64::NAN,
                n,
            };
        }
        let mean = samples.iter().sum::<f64>() / n as f64;
        let stderr = if n < 2 {
            0.0
        } else {
            let var = samples.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64;
            (var / n as f64).sqrt()
        };
        Summary { mean, stderr, n }
    }

    /// Table 1's AVG: the unweighted mean of the category means (each category counts
    /// once, however many instances it has), with standard error
    /// sqrt(sum of squared category standard errors) / (number of categories), the
    /// error of a mean of independent estimates; n is the total sample count.
    /// Categories with no samples are skipped.
    pub fn average(categories: &[Summary]) -> Summary {
        let used: Vec<&Summary> = categories.iter().filter(|s| s.n > 0).collect();
        if used.is_empty() {
            return Summary::of(&[]);
        }
        let k = used.len() as f64;
        Summary {
            mean: used.iter().map(|s| s.mean).sum::<f64>() / k,
            stderr: used.iter().map(|s| s.stderr * s.stderr).sum::<f64>().sqrt() / k,
            n: used.iter().map(|s| s.n).sum(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_made_numbers() {
        let s = Summary::of(&[1.0, 2.0, 3.0, 6.0]);
        assert_eq!(s.n, 4);
        assert!((s.mean - 3.0).abs() < 1e-12);
        // var = (4 + 1 + 0 + 9) / 3 = 14/3; se = sqrt(14/3 / 4).
        assert!((s.stderr - (14.0f64 / 12.0).sqrt()).abs() < 1e-12);
        let one = Summary::of(&[0.5]);
        assert_eq!((one.mean, one.stderr, one.n), (0.5, 0.0, 1));
        let avg = Summary::average(&[s, one, Summary::of(&[])]);
        assert!((avg.mean - 1.75).abs() < 1e-12);
        assert!((avg.stderr - s.stderr / 2.0).abs() < 1e-12);
        assert_eq!(avg.n, 5);
    }
}
