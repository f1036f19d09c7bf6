//! Agreement between raters: Krippendorff's alpha (nominal) and Fleiss' kappa on the
//! correct/incorrect labels, and the mean pairwise Spearman rank correlation of the
//! 0-5 scores.
//!
//! Krippendorff's alpha is the headline statistic: it takes any number of raters per
//! item and items that only some raters labelled. Fleiss' kappa is given when every
//! item has the same number of raters (its precondition).

/// Krippendorff's alpha for nominal data (Krippendorff 2011, "Computing
/// Krippendorff's alpha-reliability", the coincidence-matrix form).
///
/// `units[u]` holds the labels the raters gave unit `u` (category indices, one per
/// rater who labelled it); units with fewer than two labels are not pairable and are
/// skipped. `None` when fewer than two pairable values exist or every value is the
/// same category (expected disagreement 0: alpha is undefined).
pub fn krippendorff_alpha_nominal(units: &[Vec<usize>]) -> Option<f64> {
    let k = units.iter().flatten().copied().max()? + 1;
    // o[c][d]: the coincidences of categories c and d.
    let mut o = vec![vec![0.0f64; k]; k];
    for u in units.iter().filter(|u| u.len() >= 2) {
        let w = 1.0 / (u.len() - 1) as f64;
        for (i, &c) in u.iter().enumerate() {
            for (j, &d) in u.iter().enumerate() {
                if i != j {
                    o[c][d] += w;
                }
            }
        }
    }
    let n_c: Vec<f64> = o.iter().map(|row| row.iter().sum()).collect();
    let n: f64 = n_c.iter().sum();
    if n < 2.0 {
        return None;
    }
    let (mut observed, mut expected) = (0.0, 0.0);
    for c in 0..k {
        for d in 0..k {
            if c != d {
                observed += o[c][d];
                expected += n_c[c] * n_c[d];
            }
        }
    }
    if expected <= 0.0 {
        return None;
    }
    Some(1.0 - (n - 1.0) * observed / expected)
}

/// Fleiss' kappa (Fleiss 1971). `counts[i][c]` is how many raters put item `i` in
/// category `c`; every item must have the same number of raters n >= 2. `None` when
/// that fails, there are no items, or chance agreement is 1 (one category only).
pub fn fleiss_kappa(counts: &[Vec<usize>]) -> Option<f64> {
    let n = counts.first()?.iter().sum::<usize>();
    if n < 2 || counts.iter().any(|row| row.iter().sum::<usize>() != n) {
        return None;
    }
    let k = counts.iter().map(Vec::len).max()?;
    let items = counts.len() as f64;
    let nf = n as f64;
    let mut p_j = vec![0.0f64; k];
    let mut p_bar = 0.0;
    for row in counts {
        for (c, &v) in row.iter().enumerate() {
            p_j[c] += v as f64;
        }
        let agree: f64 = row.iter().map(|&v| (v * v) as f64).sum::<f64>() - nf;
        p_bar += agree / (nf * (nf - 1.0));
    }
    p_bar /= items;
    let p_e: f64 = p_j.iter().map(|s| (s / (items * nf)).powi(2)).sum();
    if (1.0 - p_e).abs() < 1e-12 {
        return None;
    }
    Some((p_bar - p_e) / (1.0 - p_e))
}

/// Ranks of `x` (1-based), ties given their mean rank.
fn ranks(x: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..x.len()).collect();
    order.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let mut r = vec![0.0; x.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && x[order[j + 1]] == x[order[i]] {
            j += 1;
        }
        let mean = (i + j) as f64 / 2.0 + 1.0;
        for &o in &order[i..=j] {
            r[o] = mean;
        }
        i = j + 1;
    }
    r
}

/// Pearson's correlation; `None` for fewer than two pairs or a constant side.
pub fn pearson(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.len() != y.len() || x.len() < 2 {
        return None;
    }
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx) * (a - mx);
        syy += (b - my) * (b - my);
    }
    if sxx <= 0.0 || syy <= 0.0 {
        return None;
    }
    Some(sxy / (sxx * syy).sqrt())
}

/// Spearman's rank correlation: Pearson's on the ranks (ties get mean ranks).
pub fn spearman(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.len() != y.len() {
        return None;
    }
    pearson(&ranks(x), &ranks(y))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Krippendorff (2011), section C: 4 observers, 12 units, nominal data with
    /// missing values; the paper computes alpha = 0.743.
    #[test]
    fn alpha_matches_krippendorffs_worked_example() {
        let rows: [[u8; 12]; 4] = [
            [1, 2, 3, 3, 2, 1, 4, 1, 2, 0, 0, 0],
            [1, 2, 3, 3, 2, 2, 4, 1, 2, 5, 0, 3],
            [0, 3, 3, 3, 2, 3, 4, 2, 2, 5, 1, 0],
            [1, 2, 3, 3, 2, 4, 4, 1, 2, 5, 1, 0],
        ];
        let units: Vec<Vec<usize>> = (0..12)
            .map(|u| {
                rows.iter()
                    .map(|r| r[u] as usize)
                    .filter(|&v| v > 0)
                    .collect()
            })
            .collect();
        let a = krippendorff_alpha_nominal(&units).unwrap();
        assert!((a - 0.743).abs() < 5e-4, "alpha {a}");
    }

    #[test]
    fn alpha_is_one_for_perfect_agreement_and_undefined_for_one_category() {
        let perfect = vec![vec![0, 0], vec![1, 1], vec![1, 1], vec![0, 0]];
        assert!((krippendorff_alpha_nominal(&perfect).unwrap() - 1.0).abs() < 1e-12);
        assert_eq!(krippendorff_alpha_nominal(&[vec![1, 1], vec![1, 1]]), None);
        assert_eq!(krippendorff_alpha_nominal(&[vec![1]]), None);
        assert_eq!(krippendorff_alpha_nominal(&[]), None);
        // Systematic disagreement is worse than chance.
        let opposed = vec![vec![0, 1], vec![1, 0], vec![0, 1], vec![1, 0]];
        assert!(krippendorff_alpha_nominal(&opposed).unwrap() < 0.0);
    }

    /// Fleiss (1971) as worked on Wikipedia's "Fleiss' kappa" page: 10 subjects,
    /// 14 raters, 5 categories; P-bar 0.378, P-bar-e 0.213, kappa 0.210.
    #[test]
    fn kappa_matches_the_worked_example() {
        let counts = vec![
            vec![0, 0, 0, 0, 14],
            vec![0, 2, 6, 4, 2],
            vec![0, 0, 3, 5, 6],
            vec![0, 3, 9, 2, 0],
            vec![2, 2, 8, 1, 1],
            vec![7, 7, 0, 0, 0],
            vec![3, 2, 6, 3, 0],
            vec![2, 5, 3, 2, 2],
            vec![6, 5, 2, 1, 0],
            vec![0, 2, 2, 3, 7],
        ];
        let k = fleiss_kappa(&counts).unwrap();
        assert!((k - 0.210).abs() < 1e-3, "kappa {k}");
        // Unequal raters per item: not Fleiss' precondition.
        assert_eq!(fleiss_kappa(&[vec![1, 1], vec![2, 1]]), None);
    }

    /// Wikipedia's "Spearman's rank correlation coefficient" example (IQ against
    /// hours of TV): rho = -29/165.
    #[test]
    fn spearman_matches_the_worked_example() {
        let iq = [106., 86., 100., 101., 99., 103., 97., 113., 112., 110.];
        let tv = [7., 0., 27., 50., 28., 29., 20., 12., 6., 17.];
        let rho = spearman(&iq, &tv).unwrap();
        assert!((rho + 29.0 / 165.0).abs() < 1e-12, "rho {rho}");
        // Ties take mean ranks; a monotone map gives 1.
        let a = [1., 2., 2., 3.];
        let b = [10., 20., 20., 35.];
        assert!((spearman(&a, &b).unwrap() - 1.0).abs() < 1e-12);
        assert_eq!(ranks(&[3., 1., 3., 2.]), vec![3.5, 1.0, 3.5, 2.0]);
        assert_eq!(spearman(&[1., 1.], &[1., 2.]), None);
    }
}
