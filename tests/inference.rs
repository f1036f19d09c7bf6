//! The samplers of `place_cloud::inference` against exact answers: brute-force
//! enumeration of a tiny DP posterior, the Ewens distribution of the number of
//! components when Psi is constant, determinism across thread counts, validation, and
//! the finite mixture's EM.

use place_cloud::inference::{
    sample_posterior, sample_posterior_with, DpSampler, FmmSettings, GibbsSettings, Posterior,
    SamplerSettings, Samples, StopRule,
};
use place_cloud::rng::Stream;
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
    // (partition, H per block, O per object, log weight)
    type Term = (Vec<usize>, Vec<usize>, Vec<usize>, f64);
    let mut terms: Vec<Term> = Vec::new();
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
    let s = sample_posterior(post, settings, place_cloud::rng::Stream::root(seed)).unwrap();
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

/// Jumps taken by a short run of `settings` (to check the move is exercised).
fn s_jumps(post: &TablePosterior, settings: &GibbsSettings) -> u64 {
    let s = GibbsSettings {
        samples: 2000,
        ..*settings
    };
    let out = sample_posterior(post, &s, place_cloud::rng::Stream::root(1)).unwrap();
    assert!(out.jumps_taken <= out.jumps_tried);
    out.jumps_taken
}

/// The tiny scene's Gibbs marginals match enumeration, with the placement jumps on
/// (the other brute-force test runs without them).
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
        jumps: true,
    };
    let tvs = compare(&post, alpha, &settings, 5);
    assert!(
        s_jumps(&post, &settings) > 1000,
        "the jumps were not exercised"
    );
    eprintln!("brute force TV: {tvs:?}");
    for (what, d) in tvs {
        assert!(d < 0.02, "{what}: total variation {d} >= 0.02");
    }
}

#[test]
fn gibbs_matches_brute_force_when_the_best_placements_conflict() {
    // Object 1's favourite placement 2 collides with the given object, so the
    // placement step mostly rejects and falls back to weighing every candidate.
    let mut post = tiny();
    for h in 0..post.n_poses {
        post.ln_psi[1][2][h] = 6.0;
    }
    post.conflicts.push((1, 2, 0, 0));
    let alpha = 0.7;
    let settings = GibbsSettings {
        alpha,
        auxiliary: 2,
        burn_in: 100,
        samples: 15_000,
        thin: 1,
        chains: 4,
        keep_states: true,
        jumps: false,
    };
    let tvs = compare(&post, alpha, &settings, 9);
    eprintln!("brute force TV (conflicting favourites): {tvs:?}");
    for (what, d) in tvs {
        assert!(d < 0.02, "{what}: total variation {d} >= 0.02");
    }
}

#[test]
fn gibbs_matches_brute_force_with_many_conflicting_favourites() {
    // Object 1 has 310 placements; 300 of them, its favourites, collide with the given
    // object: the placement step exhausts its 256 removals and zeroes every
    // conflicting candidate at once.
    let mut post = tiny();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
    post.ln_psi[1] = (0..310)
        .map(|o| {
            (0..post.n_poses)
                .map(|_| rng.random_range(-1.0..1.0) + if o < 300 { 6.0 } else { 0.0 })
                .collect()
        })
        .collect();
    post.conflicts = (0..300).map(|o| (1, o, 0, 0)).collect();
    post.conflicts.push((1, 305, 2, 1));
    let alpha = 1.0;
    let settings = GibbsSettings {
        alpha,
        auxiliary: 3,
        burn_in: 100,
        samples: 10_000,
        thin: 1,
        chains: 4,
        keep_states: true,
        jumps: true,
    };
    let ex = exact(&post, alpha);
    let s = sample_posterior(&post, &settings, place_cloud::rng::Stream::root(13)).unwrap();
    let g = gibbs_marginals(&post, &s);
    let d_o1 = tv(&ex.placement[1], &g.placement[1]);
    let d_o2 = tv(&ex.placement[2], &g.placement[2]);
    let d_h1 = tv(&ex.pose[1], &g.pose[1]);
    eprintln!("brute force TV (300 conflicting favourites): O1 {d_o1} O2 {d_o2} H1 {d_h1}");
    assert!(g.placement[1][..300].iter().all(|&p| p == 0.0));
    for d in [d_o1, d_o2, d_h1] {
        assert!(d < 0.02, "TV {d}");
    }
}

/// Unsigned Stirling numbers of the first kind |s(n, k)|, k = 0..=n.
fn stirling1(n: usize) -> Vec<f64> {
    let mut s = vec![1.0];
    for m in 0..n {
        let mut next = vec![0.0; s.len() + 1];
        for (k, &v) in s.iter().enumerate() {
            next[k] += m as f64 * v;
            next[k + 1] += v;
        }
        s = next;
    }
    s
}

/// P(K = k) = alpha^k |s(n,k)| / (alpha)_(n).
fn ewens(n: usize, alpha: f64) -> Vec<f64> {
    let rising: f64 = (0..n).map(|m| alpha + m as f64).product();
    stirling1(n)
        .iter()
        .enumerate()
        .map(|(k, s)| alpha.powi(k as i32) * s / rising)
        .collect()
}

#[test]
fn ewens_numbers_are_right() {
    assert_eq!(stirling1(4), vec![0.0, 6.0, 11.0, 6.0, 1.0]);
    let p = ewens(6, 2.0);
    assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
}

#[test]
fn with_constant_psi_the_number_of_components_is_ewens() {
    // Six given objects, Psi = 1: c is a CRP whatever the poses are.
    let n = 6;
    let post = TablePosterior {
        given: vec![true; n],
        n_poses: 3,
        ln_p0: vec![0.0, -1.0, 0.5],
        ln_psi: vec![vec![vec![0.0; 3]]; n],
        conflicts: vec![],
    };
    for alpha in [0.5, 2.0] {
        let settings = GibbsSettings {
            alpha,
            auxiliary: 3,
            burn_in: 50,
            samples: 10_000,
            thin: 1,
            chains: 4,
            keep_states: false,
            jumps: true,
        };
        let s = sample_posterior(&post, &settings, place_cloud::rng::Stream::root(21)).unwrap();
        let got: Vec<f64> = s
            .components
            .iter()
            .map(|&c| c as f64 / s.sweeps as f64)
            .collect();
        let want = ewens(n, alpha);
        assert_eq!(got.len(), want.len());
        let d = tv(&got, &want);
        eprintln!("Ewens alpha {alpha}: TV {d}; got {got:?}, want {want:?}");
        assert!(d < 0.02, "alpha {alpha}: TV {d} >= 0.02");
    }
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

/// `s` run on `post` as `run` under 1 and 2 threads, and as another run, printed.
fn three_runs<S>(s: &S, post: &TablePosterior, run: Stream) -> [String; 3]
where
    S: SamplerSettings,
    S::Output: std::fmt::Debug,
{
    let one = in_pool(1, || format!("{:?}", s.sample(post, run).unwrap()));
    let two = in_pool(2, || format!("{:?}", s.sample(post, run).unwrap()));
    let other = format!("{:?}", s.sample(post, run.child("other", 0)).unwrap());
    [one, two, other]
}

#[test]
fn one_settings_trait_runs_the_dp_and_the_fmm_from_a_stream() {
    let post = random_table(3, 5, 8, 20);
    let run = Stream::root(5).child("arrange", 0);
    let dp = DpSampler {
        gibbs: GibbsSettings {
            burn_in: 50,
            samples: 100,
            chains: 2,
            ..GibbsSettings::default()
        },
        stop: StopRule::default(),
    };
    let [a, b, c] = three_runs(&dp, &post, run);
    assert_eq!(a, b, "the DP depends on the thread count");
    assert_ne!(a, c, "two runs of the DP gave the same samples");
    let direct = sample_posterior_with(&post, &dp.gibbs, &dp.stop, run).unwrap();
    assert_eq!(a, format!("{direct:?}"));
    let fmm = FmmSettings::default();
    let [a, b, c] = three_runs(&fmm, &post, run);
    assert_eq!(a, b, "the FMM depends on the thread count");
    assert_ne!(a, c, "two runs of the FMM gave the same fit");
    // Chain k of a run is the run's child (stage, k), whatever the sampler.
    let first = |mut r: place_cloud::rng::Rng| r.random::<u64>();
    assert_eq!(
        first(DpSampler::chain_rng(&run, 1)),
        first(run.child("gibbs", 1).rng())
    );
    assert_eq!(
        first(FmmSettings::chain_rng(&run, 2)),
        first(run.child("fmm", 2).rng())
    );
    assert_ne!(
        first(DpSampler::chain_rng(&run, 0)),
        first(FmmSettings::chain_rng(&run, 0))
    );
}

#[test]
fn same_seed_same_samples_for_any_thread_count() {
    let post = tiny();
    let settings = GibbsSettings {
        samples: 500,
        chains: 3,
        keep_states: true,
        ..GibbsSettings::default()
    };
    let one = in_pool(1, || {
        sample_posterior(&post, &settings, place_cloud::rng::Stream::root(77)).unwrap()
    });
    let two = in_pool(2, || {
        sample_posterior(&post, &settings, place_cloud::rng::Stream::root(77)).unwrap()
    });
    assert_eq!(one.states, two.states);
    assert_eq!(one.placement_counts, two.placement_counts);
    assert_eq!(one.pose_counts, two.pose_counts);
    assert_eq!(one.joint_counts, two.joint_counts);
    assert_eq!(one.components, two.components);
    assert_eq!(one.psi_evaluations, two.psi_evaluations);
    let other = sample_posterior(&post, &settings, place_cloud::rng::Stream::root(78)).unwrap();
    assert_ne!(one.states, other.states);
}

/// The stopping rule (checks between lockstep blocks) gives the same samples for
/// any thread count, stops within its bounds, and its Rao-Blackwellised placement
/// estimate still matches enumeration; without `converge` it is the fixed run.
#[test]
fn the_stop_rule_is_deterministic_bounded_and_matches_brute_force() {
    let post = tiny();
    let alpha = 1.3;
    let settings = GibbsSettings {
        alpha,
        burn_in: 1000,
        samples: 20_000,
        chains: 4,
        ..GibbsSettings::default()
    };
    let stop = StopRule {
        min_samples: 2000,
        ..StopRule::default()
    };
    let one = in_pool(1, || {
        sample_posterior_with(&post, &settings, &stop, place_cloud::rng::Stream::root(3)).unwrap()
    });
    let two = in_pool(2, || {
        sample_posterior_with(&post, &settings, &stop, place_cloud::rng::Stream::root(3)).unwrap()
    });
    assert_eq!(one.placement_counts, two.placement_counts);
    assert_eq!(one.placement_conditionals, two.placement_conditionals);
    assert_eq!((one.burn_in, one.sweeps), (two.burn_in, two.sweeps));
    let kept = one.sweeps / settings.chains;
    assert!((stop.min_burn_in..=settings.burn_in).contains(&one.burn_in));
    assert!(
        (stop.min_samples..=settings.samples).contains(&kept),
        "{kept}"
    );
    assert!(kept < settings.samples, "never stopped early");
    let records = kept.div_ceil(stop.conditional_every);
    assert_eq!(one.conditional_sweeps, settings.chains * records);
    let ex = exact(&post, alpha);
    for i in 1..post.n_objects() {
        let est: Vec<f64> = one.placement_conditionals[i]
            .iter()
            .map(|&c| c / one.conditional_sweeps as f64)
            .collect();
        let d = tv(&ex.placement[i], &est);
        eprintln!("stop rule: O of object {i}: TV {d} after {kept} kept sweeps");
        assert!(d < 0.03, "O of object {i}: total variation {d} >= 0.03");
    }
    let fixed = StopRule {
        converge: false,
        conditional_every: 1,
        ..stop
    };
    let short = GibbsSettings {
        samples: 300,
        ..settings
    };
    let a =
        sample_posterior_with(&post, &short, &fixed, place_cloud::rng::Stream::root(4)).unwrap();
    let b = sample_posterior(&post, &short, place_cloud::rng::Stream::root(4)).unwrap();
    assert_eq!(a.placement_counts, b.placement_counts);
    assert_eq!(a.placement_conditionals, b.placement_conditionals);
    assert_eq!(a.sweeps, b.sweeps);
}

#[test]
fn samples_are_consistent() {
    let post = tiny();
    let settings = GibbsSettings {
        samples: 300,
        thin: 2,
        chains: 2,
        keep_states: true,
        ..GibbsSettings::default()
    };
    let s = sample_posterior(&post, &settings, place_cloud::rng::Stream::root(1)).unwrap();
    assert_eq!(s.sweeps, 600);
    assert_eq!(s.states.len(), 600);
    assert_eq!(s.components.len(), 4);
    assert_eq!(s.components.iter().sum::<u32>(), 600);
    for i in 0..3 {
        assert_eq!(s.placement_counts[i].iter().sum::<u32>(), 600);
        assert_eq!(s.pose_counts[i].iter().map(|p| p.1).sum::<u32>(), 600);
        assert_eq!(s.joint_counts[i].iter().map(|p| p.2).sum::<u32>(), 600);
        assert!(s.pose_counts[i].windows(2).all(|w| w[0].0 < w[1].0));
        assert!(s.joint_counts[i]
            .windows(2)
            .all(|w| (w[0].0, w[0].1) < (w[1].0, w[1].1)));
    }
    for st in &s.states {
        // Labels by first appearance, one pose per label, given object at 0.
        assert_eq!(st.assignment[0], 0);
        let k = st.assignment.iter().max().unwrap() + 1;
        assert_eq!(st.poses.len(), k);
        assert_eq!(st.placements[0], 0);
    }
    assert!(s.psi_evaluations > 0);
}

#[test]
fn bad_settings_are_named() {
    let ok = GibbsSettings::default();
    assert!(ok.validate().is_ok());
    let cases: Vec<(GibbsSettings, &str)> = vec![
        (GibbsSettings { alpha: 0.0, ..ok }, "alpha"),
        (GibbsSettings { alpha: -1.0, ..ok }, "alpha"),
        (
            GibbsSettings {
                alpha: f64::NAN,
                ..ok
            },
            "alpha",
        ),
        (
            GibbsSettings {
                alpha: f64::INFINITY,
                ..ok
            },
            "alpha",
        ),
        (GibbsSettings { auxiliary: 0, ..ok }, "auxiliary"),
        (GibbsSettings { samples: 0, ..ok }, "samples"),
        (GibbsSettings { thin: 0, ..ok }, "thin"),
        (GibbsSettings { chains: 0, ..ok }, "chains"),
    ];
    let post = tiny();
    for (s, name) in cases {
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains(name), "{e} does not name {name}");
        let e = sample_posterior(&post, &s, place_cloud::rng::Stream::root(0))
            .unwrap_err()
            .to_string();
        assert!(e.contains(name), "{e} does not name {name}");
    }
    // burn-in 0 is fine.
    assert!(GibbsSettings { burn_in: 0, ..ok }.validate().is_ok());
}

#[test]
fn bad_posteriors_are_errors_not_panics() {
    let s = GibbsSettings {
        samples: 5,
        burn_in: 0,
        ..GibbsSettings::default()
    };
    let err = |p: &TablePosterior| {
        sample_posterior(p, &s, place_cloud::rng::Stream::root(0))
            .unwrap_err()
            .to_string()
    };
    let mut p = tiny();
    p.ln_psi[1][1][2] = f64::NAN;
    let e = err(&p);
    assert!(e.contains("ln_psi") && e.contains("NaN"), "{e}");
    let mut p = tiny();
    p.ln_p0 = vec![f64::NEG_INFINITY; 4];
    assert!(err(&p).contains("ln_p0"));
    let mut p = tiny();
    p.ln_p0[1] = f64::NAN;
    assert!(err(&p).contains("ln_p0"));
    let mut p = tiny();
    p.ln_psi[2] = vec![];
    assert!(err(&p).contains("no candidate placements"));
    let mut p = tiny();
    p.n_poses = 0;
    p.ln_p0.clear();
    assert!(err(&p).contains("no candidate poses"));
    // A given object that no pose can explain makes the posterior zero.
    let mut p = tiny();
    p.ln_psi[0][0] = vec![f64::NEG_INFINITY; 4];
    assert!(err(&p).contains("object 0"));
    // A free object impossible everywhere likewise.
    let mut p = tiny();
    p.ln_psi[1] = vec![vec![f64::NEG_INFINITY; 4]; 3];
    assert!(err(&p).contains("object 1"));
    // No objects: nothing to sample, but the sweeps are counted.
    let p = TablePosterior {
        given: vec![],
        n_poses: 0,
        ln_p0: vec![],
        ln_psi: vec![],
        conflicts: vec![],
    };
    let out = sample_posterior(&p, &s, place_cloud::rng::Stream::root(0)).unwrap();
    assert_eq!(out.sweeps, 10);
    assert_eq!(out.components, vec![10]);
}

#[test]
fn impossible_poses_of_p0_are_never_used() {
    let mut p = tiny();
    p.ln_p0[2] = f64::NEG_INFINITY;
    let s = sample_posterior(
        &p,
        &GibbsSettings {
            samples: 2000,
            ..GibbsSettings::default()
        },
        place_cloud::rng::Stream::root(3),
    )
    .unwrap();
    for i in 0..3 {
        assert!(s.pose_counts[i].iter().all(|&(h, _)| h != 2));
    }
}

// ---------------------------------------------------------------------------------
// The finite mixture (Eq. 5).

use place_cloud::inference::fit_fmm;

/// Poses on a 0.25 m grid over [-2, 12] x [-2, 2]; Psi a ring of radius 0.5 m around
/// the pose. Objects 0-2 (given) sit on the ring around (0, 0), objects 3-5 (given) on
/// the ring around (10, 0); object 6 is free with candidates (10.5, 0) (taken by
/// object 3), (10, 0.5) (on B's ring), (5, 0) and (0, -1.5).
fn two_groups() -> (TablePosterior, Vec<[f64; 2]>) {
    let mut grid = Vec::new();
    for ix in 0..=56 {
        for iy in 0..=16 {
            grid.push([-2.0 + 0.25 * ix as f64, -2.0 + 0.25 * iy as f64]);
        }
    }
    let objects: Vec<Vec<[f64; 2]>> = vec![
        vec![[0.5, 0.0]],
        vec![[0.0, 0.5]],
        vec![[-0.5, 0.0]],
        vec![[10.5, 0.0]],
        vec![[10.0, -0.5]],
        vec![[9.5, 0.0]],
        vec![[10.5, 0.0], [10.0, 0.5], [5.0, 0.0], [0.0, -1.5]],
    ];
    let ring = |p: [f64; 2], q: [f64; 2]| {
        let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt() - 0.5;
        -d * d / (2.0 * 0.2 * 0.2)
    };
    let post = TablePosterior {
        given: vec![true, true, true, true, true, true, false],
        n_poses: grid.len(),
        ln_p0: vec![0.0; grid.len()],
        ln_psi: objects
            .iter()
            .map(|pl| {
                pl.iter()
                    .map(|&p| grid.iter().map(|&q| ring(p, q)).collect())
                    .collect()
            })
            .collect(),
        conflicts: vec![(6, 0, 3, 0)],
    };
    (post, grid)
}

#[test]
fn fmm_finds_two_separated_pose_groups() {
    let (post, grid) = two_groups();
    let s = FmmSettings {
        components: 2,
        iterations: 100,
        restarts: 6,
    };
    let fit = fit_fmm(&post, &s, place_cloud::rng::Stream::root(3)).unwrap();
    let mut centres: Vec<[f64; 2]> = fit.poses.iter().map(|&h| grid[h]).collect();
    centres.sort_by(|a, b| a[0].total_cmp(&b[0]));
    eprintln!(
        "fmm two groups: poses {centres:?} weights {:?} ll {}",
        fit.weights, fit.log_likelihood
    );
    let near = |p: [f64; 2], q: [f64; 2]| (p[0] - q[0]).abs() < 1e-9 && (p[1] - q[1]).abs() < 1e-9;
    assert!(near(centres[0], [0.0, 0.0]), "{centres:?}");
    assert!(near(centres[1], [10.0, 0.0]), "{centres:?}");
    // The free object goes on B's ring, not onto object 3.
    assert_eq!(fit.placements[6], 1);
    let b = if near(grid[fit.poses[0]], [10.0, 0.0]) {
        0
    } else {
        1
    };
    assert!(
        (fit.weights[b] - 4.0 / 7.0).abs() < 1e-6,
        "{:?}",
        fit.weights
    );
    assert!((fit.weights.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    for r in &fit.responsibilities {
        assert!((r.iter().sum::<f64>() - 1.0).abs() < 1e-9);
    }
    for (i, p) in fit.placement_probs.iter().enumerate() {
        assert_eq!(p.len(), post.n_placements(i));
        assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-9);
    }
    // Candidates 0 and 1 are both on B's ring: equal mixture probability.
    let p6 = &fit.placement_probs[6];
    assert!((p6[0] - p6[1]).abs() < 1e-9 && p6[1] > 0.49, "{p6:?}");
}

fn random_table(seed: u64, objects: usize, placements: usize, poses: usize) -> TablePosterior {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let given: Vec<bool> = (0..objects).map(|i| i % 3 == 0).collect();
    TablePosterior {
        ln_psi: given
            .iter()
            .map(|&g| {
                let m = if g { 1 } else { placements };
                (0..m)
                    .map(|_| (0..poses).map(|_| rng.random_range(-6.0..0.0)).collect())
                    .collect()
            })
            .collect(),
        given,
        n_poses: poses,
        ln_p0: vec![0.0; poses],
        conflicts: vec![(1, 0, 2, 0), (1, 1, 2, 1), (4, 2, 5, 2)],
    }
}

#[test]
fn fmm_log_likelihood_never_decreases() {
    for seed in 0..8 {
        let post = random_table(seed, 7, 12, 40);
        let s = FmmSettings {
            components: 3,
            iterations: 200,
            restarts: 2,
        };
        let fit = fit_fmm(&post, &s, place_cloud::rng::Stream::root(seed)).unwrap();
        assert!(fit.trace.len() >= 2);
        for w in fit.trace.windows(2) {
            assert!(
                w[1] >= w[0] - 1e-9 * w[0].abs(),
                "seed {seed}: {:?}",
                fit.trace
            );
        }
        assert_eq!(fit.log_likelihood, *fit.trace.last().unwrap());
        // The reported log-likelihood is Eq. 5 at the fitted state.
        let mut ll = 0.0;
        for i in 0..post.n_objects() {
            let terms: f64 = fit
                .poses
                .iter()
                .zip(&fit.weights)
                .map(|(&h, &w)| w * post.ln_psi(i, fit.placements[i], h).exp())
                .sum();
            ll += terms.ln();
        }
        assert!((ll - fit.log_likelihood).abs() < 1e-9 * ll.abs().max(1.0));
        // Fitted placements are conflict-free.
        for &(i, a, j, b) in &post.conflicts {
            assert!(!(fit.placements[i] == a && fit.placements[j] == b));
        }
    }
}

#[test]
fn fmm_is_deterministic_and_validates() {
    let post = random_table(5, 7, 12, 40);
    let s = FmmSettings::default();
    let one = in_pool(1, || {
        fit_fmm(&post, &s, place_cloud::rng::Stream::root(4)).unwrap()
    });
    let two = in_pool(2, || {
        fit_fmm(&post, &s, place_cloud::rng::Stream::root(4)).unwrap()
    });
    assert_eq!(one.poses, two.poses);
    assert_eq!(one.weights, two.weights);
    assert_eq!(one.placements, two.placements);
    assert_eq!(one.trace, two.trace);
    assert_eq!(one.placement_probs, two.placement_probs);
    for (bad, name) in [
        (FmmSettings { components: 0, ..s }, "components"),
        (FmmSettings { iterations: 0, ..s }, "iterations"),
        (FmmSettings { restarts: 0, ..s }, "restarts"),
    ] {
        let e = fit_fmm(&post, &bad, place_cloud::rng::Stream::root(0))
            .unwrap_err()
            .to_string();
        assert!(e.contains(name), "{e}");
    }
    let mut p = post.clone();
    p.ln_psi[1][3][7] = f64::NAN;
    let s1 = FmmSettings { restarts: 1, ..s };
    // NaN is an error wherever the fit meets it (it reads every placement of object 1).
    assert!(fit_fmm(&p, &s1, place_cloud::rng::Stream::root(0))
        .unwrap_err()
        .to_string()
        .contains("ln_psi"));
}

/// One free object, placements in two clusters 3 m apart, poses around both, the
/// poses near cluster B ten times likelier under P0: P(O = o) is exactly
/// Z(o) = sum_h P0(h) Psi(o, h), normalised. Psi is sharp (a ring of radius 0.5 m,
/// sd 0.1 m), so plain Gibbs moves O and H by small steps and rarely crosses between
/// the clusters; the placement jumps must.
fn two_clusters() -> TablePosterior {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
    let mut pt = |cx: f64| {
        [
            cx + rng.random_range(-0.6..0.6),
            rng.random_range(-0.6..0.6),
        ]
    };
    let placements: Vec<[f64; 2]> = (0..60)
        .map(|k| pt(if k % 2 == 0 { 0.0 } else { 3.0 }))
        .collect();
    let poses: Vec<[f64; 2]> = (0..200)
        .map(|k| pt(if k % 2 == 0 { 0.0 } else { 3.0 }))
        .collect();
    let ring = |p: [f64; 2], q: [f64; 2]| {
        let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt() - 0.5;
        -d * d / (2.0 * 0.1 * 0.1)
    };
    TablePosterior {
        given: vec![false],
        n_poses: poses.len(),
        ln_p0: (0..poses.len())
            .map(|k| if k % 2 == 0 { 0.0 } else { 10f64.ln() })
            .collect(),
        ln_psi: vec![placements
            .iter()
            .map(|&p| poses.iter().map(|&q| ring(p, q)).collect())
            .collect()],
        conflicts: vec![],
    }
}

#[test]
fn placement_jumps_cross_between_modes() {
    let post = two_clusters();
    let z: Vec<f64> = (0..60)
        .map(|o| {
            (0..post.n_poses)
                .map(|h| (post.ln_p0[h] + post.ln_psi[0][o][h]).exp())
                .sum()
        })
        .collect();
    let total: f64 = z.iter().sum();
    let exact: Vec<f64> = z.iter().map(|v| v / total).collect();
    let cluster_b = |p: &[f64]| p.iter().skip(1).step_by(2).sum::<f64>();
    let run = |jumps: bool| {
        let settings = GibbsSettings {
            burn_in: 20,
            samples: 20_000,
            chains: 4,
            jumps,
            ..GibbsSettings::default()
        };
        let s = sample_posterior(&post, &settings, place_cloud::rng::Stream::root(2)).unwrap();
        let p: Vec<f64> = s.placement_counts[0]
            .iter()
            .map(|&c| c as f64 / s.sweeps as f64)
            .collect();
        (tv(&p, &exact), cluster_b(&p), s.jumps_taken, s.jumps_tried)
    };
    let (with, b_with, taken, tried) = run(true);
    let (without, b_without, _, _) = run(false);
    eprintln!(
        "two clusters: exact P(B) {:.3}; with jumps TV {with:.4} P(B) {b_with:.3} \
         ({taken}/{tried} jumps taken); without TV {without:.4} P(B) {b_without:.3}",
        cluster_b(&exact)
    );
    assert!(with < 0.02, "TV {with} with jumps");
    assert!((b_with - cluster_b(&exact)).abs() < 0.01, "P(B) {b_with}");
    // Without jumps the chain stays in the cluster it starts in: P(B) within 0.001 of
    // 0 or 1, so its TV is at least the other cluster's mass (0.094 here) less 0.005.
    let minor = cluster_b(&exact).min(1.0 - cluster_b(&exact));
    assert!(
        b_without.min(1.0 - b_without) < 0.001,
        "P(B) {b_without} without jumps"
    );
    assert!(
        without > minor - 0.005,
        "TV {without} without jumps, minor cluster {minor}"
    );
}

#[test]
fn frequencies_and_explaining_poses_follow_the_counts() {
    let post = tiny();
    let s = sample_posterior(
        &post,
        &GibbsSettings {
            samples: 1000,
            ..GibbsSettings::default()
        },
        place_cloud::rng::Stream::root(8),
    )
    .unwrap();
    for i in 0..3 {
        let f = s.placement_frequencies(i);
        assert!((f.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        for (o, &p) in f.iter().enumerate() {
            match s.explaining_pose(i, o) {
                None => assert_eq!(p, 0.0),
                Some((h, share)) => {
                    let there: Vec<_> = s.joint_counts[i].iter().filter(|t| t.0 == o).collect();
                    let max = there.iter().map(|t| t.2).max().unwrap();
                    let sum: u32 = there.iter().map(|t| t.2).sum();
                    assert!(there.iter().any(|t| t.1 == h && t.2 == max));
                    assert!((share - max as f64 / sum as f64).abs() < 1e-12);
                }
            }
        }
    }
}

/// The Rao-Blackwellised placement marginal (`placement_conditionals`) matches the
/// exact marginal of O, with and without conflicting favourites.
#[test]
fn rao_blackwellised_placements_match_brute_force() {
    for conflict in [false, true] {
        let mut post = tiny();
        if conflict {
            for h in 0..post.n_poses {
                post.ln_psi[1][2][h] = 3.0;
            }
            post.conflicts.push((1, 2, 0, 0));
        }
        let alpha = 0.9;
        let settings = GibbsSettings {
            alpha,
            auxiliary: 2,
            burn_in: 100,
            samples: 5_000,
            thin: 1,
            chains: 2,
            keep_states: false,
            jumps: true,
        };
        let ex = exact(&post, alpha);
        let s = sample_posterior(&post, &settings, place_cloud::rng::Stream::root(21)).unwrap();
        for i in 0..post.n_objects() {
            if post.is_given(i) {
                assert!(s.placement_conditionals[i].is_empty());
                continue;
            }
            let rb: Vec<f64> = s.placement_conditionals[i]
                .iter()
                .map(|&w| w / s.sweeps as f64)
                .collect();
            assert!((rb.iter().sum::<f64>() - 1.0).abs() < 1e-9);
            let d = tv(&ex.placement[i], &rb);
            eprintln!("object {i} (conflict {conflict}): Rao-Blackwell TV {d:.4}");
            assert!(d < 0.02, "object {i}: total variation {d}");
        }
    }
}

/// A given object at cluster A and a free one with placements at A and B (3 m apart,
/// B's poses ten times likelier under P0), Psi a sharp ring as in [`two_clusters`]:
/// sharing the given object's pose holds the free one at A, and only the jump that
/// moves (c, O) together takes it to B in one step. The exact posterior, by hand:
/// w(o) = S(o) / (1 + alpha) + alpha Z_g Z(o) / (1 + alpha), S(o) = sum_h P0(h)
/// Psi(g, h) Psi(o, h), Z(o) = sum_h P0(h) Psi(o, h) (P0 normalised).
#[test]
fn jumps_take_an_object_away_from_a_shared_pose_exactly() {
    let mut post = two_clusters();
    let ring = post.ln_psi[0].clone();
    // The given object: placement 0 of the free one's (even = cluster A).
    post.given = vec![true, false];
    post.ln_psi = vec![vec![ring[0].clone()], ring];
    let alpha = 1.0;
    let ln_total = {
        let m = post.ln_p0.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        m + post.ln_p0.iter().map(|v| (v - m).exp()).sum::<f64>().ln()
    };
    let p0: Vec<f64> = post.ln_p0.iter().map(|v| (v - ln_total).exp()).collect();
    let psi = |i: usize, o: usize, h: usize| post.ln_psi[i][o][h].exp();
    let zg: f64 = p0.iter().enumerate().map(|(h, p)| p * psi(0, 0, h)).sum();
    let m = post.ln_psi[1].len();
    let (mut same, mut diff) = (vec![0.0; m], vec![0.0; m]);
    for o in 0..m {
        for (h, &p) in p0.iter().enumerate() {
            same[o] += p * psi(0, 0, h) * psi(1, o, h) / (1.0 + alpha);
            diff[o] += alpha * zg * p * psi(1, o, h) / (1.0 + alpha);
        }
    }
    let total: f64 = same.iter().sum::<f64>() + diff.iter().sum::<f64>();
    let exact: Vec<f64> = (0..m).map(|o| (same[o] + diff[o]) / total).collect();
    let exact_same = same.iter().sum::<f64>() / total;
    let settings = GibbsSettings {
        alpha,
        burn_in: 20,
        samples: 20_000,
        chains: 4,
        keep_states: true,
        ..GibbsSettings::default()
    };
    let s = sample_posterior(&post, &settings, place_cloud::rng::Stream::root(6)).unwrap();
    let p: Vec<f64> = s.placement_counts[1]
        .iter()
        .map(|&c| c as f64 / s.sweeps as f64)
        .collect();
    let shared = s
        .states
        .iter()
        .filter(|st| st.assignment[0] == st.assignment[1])
        .count() as f64
        / s.states.len() as f64;
    let b = |p: &[f64]| p.iter().skip(1).step_by(2).sum::<f64>();
    let d = tv(&p, &exact);
    eprintln!(
        "shared pose: exact P(B) {:.3} P(shared) {exact_same:.3}; sampled TV {d:.4} \
         P(B) {:.3} P(shared) {shared:.3} ({}/{} jumps taken)",
        b(&exact),
        b(&p),
        s.jumps_taken,
        s.jumps_tried
    );
    // Both modes matter, or the test could not fail.
    assert!(
        exact_same > 0.05 && b(&exact) > 0.3,
        "{exact_same} {}",
        b(&exact)
    );
    assert!(d < 0.02, "TV {d}");
    assert!((shared - exact_same).abs() < 0.01, "P(shared) {shared}");
}
