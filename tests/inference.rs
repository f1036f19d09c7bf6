//! The samplers of `place_cloud::inference` against exact answers: brute-force
//! enumeration of a tiny DP posterior, the Ewens distribution of the number of
//! components when Psi is constant, determinism across thread counts, validation, and
//! the finite mixture's EM.

use place_cloud::inference::{sample_posterior, GibbsSettings, Posterior, Samples};
use rand::{Rng, SeedableRng};
use std::collections::HashMap;

/// A posterior given by tables.
#[derive(Debug, Clone)]
pub struct TablePosterior {
    pub given: Vec<bool>,
    pub n_poses: usize,
    pub ln_p0: Vec<f64>,
    /// ln_psi[i][o][h].
    pub ln_psi: Vec<Vec<Vec<f64>>>,
    /// Conflicting pairs (i, a, j, b), stored one way; looked up both ways.
    pub conflicts: Vec<(usize, usize, usize, usize)>,
}

impl Posterior for TablePosterior {
    fn n_objects(&self) -> usize {
        self.given.len()
    }
    fn is_given(&self, i: usize) -> bool {
        self.given[i]
    }
    fn n_placements(&self, i: usize) -> usize {
        self.ln_psi[i].len()
    }
    fn n_poses(&self) -> usize {
        self.n_poses
    }
    fn ln_p0(&self, pose: usize) -> f64 {
        self.ln_p0[pose]
    }
    fn ln_psi(&self, i: usize, placement: usize, pose: usize) -> f64 {
        self.ln_psi[i][placement][pose]
    }
    fn conflicts(&self, i: usize, a: usize, j: usize, b: usize) -> bool {
        self.conflicts
            .iter()
            .any(|&c| c == (i, a, j, b) || c == (j, b, i, a))
    }
}

/// Restricted growth strings of length n: every set partition once, labelled by first
/// appearance (as `ChainState::assignment` is).
fn partitions(n: usize) -> Vec<Vec<usize>> {
    fn rec(cur: &mut Vec<usize>, n: usize, out: &mut Vec<Vec<usize>>) {
        if cur.len() == n {
            out.push(cur.clone());
            return;
        }
        let next = cur.iter().copied().max().map_or(0, |m| m + 1);
        for l in 0..=next {
            cur.push(l);
            rec(cur, n, out);
            cur.pop();
        }
    }
    let mut out = Vec::new();
    rec(&mut Vec::new(), n, &mut out);
    out
}

/// Exact marginals of the DP posterior, by enumeration of (partition, H per block, O).
#[derive(Debug, Default)]
struct Exact {
    partition: HashMap<Vec<usize>, f64>,
    /// pose[i][h] = P(H_{c_i} = h).
    pose: Vec<Vec<f64>>,
    /// placement[i][o] = P(O_i = o).
    placement: Vec<Vec<f64>>,
}

fn ln_factorial(k: usize) -> f64 {
    (1..=k).map(|x| (x as f64).ln()).sum()
}

fn exact(post: &TablePosterior, alpha: f64) -> Exact {
    let n = post.n_objects();
    let np = post.n_poses;
    let max_p0 = post.ln_p0.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let z0: f64 = post.ln_p0.iter().map(|v| (v - max_p0).exp()).sum();
    let ln_p0n: Vec<f64> = post.ln_p0.iter().map(|v| v - max_p0 - z0.ln()).collect();
    let mut terms: Vec<(Vec<usize>, Vec<usize>, Vec<usize>, f64)> = Vec::new();
    for part in partitions(n) {
        let k = part.iter().max().unwrap() + 1;
        let sizes: Vec<usize> = (0..k)
            .map(|b| part.iter().filter(|&&c| c == b).count())
            .collect();
        let ln_crp =
            k as f64 * alpha.ln() + sizes.iter().map(|&s| ln_factorial(s - 1)).sum::<f64>();
        let n_h = np.pow(k as u32);
        let n_o: usize = (0..n).map(|i| post.n_placements(i)).product();
        for hc in 0..n_h {
            let hs: Vec<usize> = (0..k).map(|b| (hc / np.pow(b as u32)) % np).collect();
            for oc in 0..n_o {
                let mut rest = oc;
                let os: Vec<usize> = (0..n)
                    .map(|i| {
                        let m = post.n_placements(i);
                        let o = rest % m;
                        rest /= m;
                        o
                    })
                    .collect();
                let conflict =
                    (0..n).any(|i| (i + 1..n).any(|j| post.conflicts(i, os[i], j, os[j])));
                if conflict {
                    continue;
                }
                let mut lw = ln_crp + hs.iter().map(|&h| ln_p0n[h]).sum::<f64>();
                for i in 0..n {
                    lw += post.ln_psi(i, os[i], hs[part[i]]);
                }
                if lw > f64::NEG_INFINITY {
                    terms.push((part.clone(), hs.clone(), os, lw));
                }
            }
        }
    }
    let max = terms.iter().map(|t| t.3).fold(f64::NEG_INFINITY, f64::max);
    let total: f64 = terms.iter().map(|t| (t.3 - max).exp()).sum();
    let mut ex = Exact {
        partition: HashMap::new(),
        pose: vec![vec![0.0; np]; n],
        placement: (0..n).map(|i| vec![0.0; post.n_placements(i)]).collect(),
    };
    for (part, hs, os, lw) in terms {
        let p = (lw - max).exp() / total;
        *ex.partition.entry(part.clone()).or_insert(0.0) += p;
        for i in 0..n {
            ex.pose[i][hs[part[i]]] += p;
            ex.placement[i][os[i]] += p;
        }
    }
    ex
}

fn tv(a: &[f64], b: &[f64]) -> f64 {
    0.5 * a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum::<f64>()
}

/// The tiny scene: object 0 given, objects 1 and 2 free with 3 placements each,
/// 4 poses with a non-uniform (unnormalised) P0, a random Psi table with one
/// impossible entry, and placements (1, 0) and (2, 1) in conflict.
fn tiny() -> TablePosterior {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let np = 4;
    let n_pl = [1, 3, 3];
    let mut ln_psi: Vec<Vec<Vec<f64>>> = n_pl
        .iter()
        .map(|&m| {
            (0..m)
                .map(|_| (0..np).map(|_| rng.random_range(-2.5..1.0)).collect())
                .collect()
        })
        .collect();
    ln_psi[2][2][3] = f64::NEG_INFINITY;
    TablePosterior {
        given: vec![true, false, false],
        n_poses: np,
        ln_p0: [0.45f64, 0.3, 0.15, 0.1]
            .iter()
            .map(|p| p.ln() + 3.0)
            .collect(),
        ln_psi,
        conflicts: vec![(1, 0, 2, 1)],
    }
}

/// Gibbs marginals in the shape of [`Exact`].
fn gibbs_marginals(post: &TablePosterior, s: &Samples) -> Exact {
    let n = post.n_objects();
    let total = s.sweeps as f64;
    let mut ex = Exact {
        partition: HashMap::new(),
        pose: vec![vec![0.0; post.n_poses]; n],
        placement: (0..n).map(|i| vec![0.0; post.n_placements(i)]).collect(),
    };
    for st in &s.states {
        *ex.partition.entry(st.assignment.clone()).or_insert(0.0) += 1.0 / total;
    }
    for i in 0..n {
        for &(h, c) in &s.pose_counts[i] {
            ex.pose[i][h] = c as f64 / total;
        }
        for (o, &c) in s.placement_counts[i].iter().enumerate() {
            ex.placement[i][o] = c as f64 / total;
        }
    }
    ex
}

fn compare(
    post: &TablePosterior,
    alpha: f64,
    settings: &GibbsSettings,
    seed: u64,
) -> Vec<(String, f64)> {
    let ex = exact(post, alpha);
    let s = sample_posterior(post, settings, seed).unwrap();
    assert_eq!(s.sweeps, settings.chains * settings.samples);
    assert_eq!(s.states.len(), s.sweeps);
    let g = gibbs_marginals(post, &s);
    let parts = partitions(post.n_objects());
    let pe: Vec<f64> = parts
        .iter()
        .map(|p| ex.partition.get(p).copied().unwrap_or(0.0))
        .collect();
    let pg: Vec<f64> = parts
        .iter()
        .map(|p| g.partition.get(p).copied().unwrap_or(0.0))
        .collect();
    let mut out = vec![("partition".to_string(), tv(&pe, &pg))];
    for i in 0..post.n_objects() {
        out.push((format!("H of object {i}"), tv(&ex.pose[i], &g.pose[i])));
        if !post.is_given(i) {
            out.push((
                format!("O of object {i}"),
                tv(&ex.placement[i], &g.placement[i]),
            ));
        }
    }
    // The conflicting pair and the impossible entry never appear.
    for st in &s.states {
        assert!(
            !(st.placements[1] == 0 && st.placements[2] == 1),
            "conflict sampled"
        );
        assert!(
            !(st.placements[2] == 2 && st.poses[st.assignment[2]] == 3),
            "impossible state sampled"
        );
    }
    out
}

#[test]
fn gibbs_matches_brute_force_on_a_tiny_scene() {
    let post = tiny();
    let alpha = 1.3;
    let settings = GibbsSettings {
        alpha,
        auxiliary: 3,
        burn_in: 100,
        samples: 20_000,
        thin: 1,
        chains: 4,
        keep_states: true,
    };
    let tvs = compare(&post, alpha, &settings, 5);
    eprintln!("brute force TV: {tvs:?}");
    for (what, d) in tvs {
        assert!(d < 0.02, "{what}: total variation {d} >= 0.02");
    }
}
