//! Learning Theta (paper section 4.3, Eq. 4): the maximum-likelihood M-step over
//! weighted (object, pose) observations, and the alternation with DP sampling of the
//! latent poses until the log-likelihood stops improving.

use super::bessel::{bessel_ratio, inverse_bessel_ratio};
use super::scene_posterior::ObjectSlot;
use super::{features, CategoryTheta, HumanModel, LogNormal, Normal, ScenePosterior, VonMises};
use crate::humans::{Activity, Joint, PoseCandidate, PoseSet, PoseType};
use crate::inference::{GibbsSettings, Samples};
use crate::math::Point3;
use crate::objects::Category;
use crate::rng::Stream;
use rayon::prelude::*;

/// One weighted observation for Eq. 4: an object and the pose (with activity) it was
/// assigned to in a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// The object's category.
    pub category: Category,
    /// Its bottom centre.
    pub position: Point3,
    /// Its yaw.
    pub yaw: f32,
    /// The pose.
    pub pose: PoseCandidate,
    /// The pose's activity.
    pub activity: Activity,
    /// Weight (share of samples), > 0.
    pub weight: f64,
}

/// Settings of learning, with defaults.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LearnSettings {
    /// Floor on sigma of the distance and height terms (default 0.02 m / log-units).
    pub sigma_min: f64,
    /// Cap on kappa (default 400, [`super::von_mises::KAPPA_MAX`]).
    pub kappa_max: f64,
    /// Laplace pseudo-count on the activity and type tables (default 1).
    pub laplace: f64,
    /// Pseudo-observations of the prior per category, so a rare category cannot
    /// collapse (default 2).
    pub prior_weight: f64,
    /// Alternations at most (default 10; 1-[`LearnSettings::MAX_ITERATIONS`]).
    pub iterations: usize,
    /// Stop when the mean log-likelihood per object improves by less (default 1e-3).
    pub tolerance: f64,
    /// The DP sampler of the E-like step.
    pub gibbs: GibbsSettings,
}

impl Default for LearnSettings {
    fn default() -> Self {
        LearnSettings {
            sigma_min: 0.02,
            kappa_max: super::von_mises::KAPPA_MAX,
            laplace: 1.0,
            prior_weight: 2.0,
            iterations: 10,
            tolerance: 1e-3,
            gibbs: GibbsSettings::default(),
        }
    }
}

/// One training scene: its candidate poses and its labelled objects (all given).
#[derive(Debug, Clone)]
pub struct TrainingScene {
    /// Candidate poses of the scene.
    pub poses: PoseSet,
    /// The labelled objects, each `given` with one placement.
    pub objects: Vec<ObjectSlot>,
}

impl LearnSettings {
    /// Most alternations (each samples every scene).
    pub const MAX_ITERATIONS: usize = 100;

    /// An error naming the bad field, or Ok.
    pub fn validate(&self) -> crate::Result<()> {
        let bad = |name: &'static str, what: &str, v: f64| {
            Err(crate::Error::invalid(name, format!("{what}, got {v}")))
        };
        if !(self.sigma_min.is_finite() && self.sigma_min > 0.0) {
            return bad("sigma_min", "must be finite and > 0", self.sigma_min);
        }
        if !(self.kappa_max.is_finite() && self.kappa_max > 0.0) {
            return bad("kappa_max", "must be finite and > 0", self.kappa_max);
        }
        if !(self.laplace.is_finite() && self.laplace >= 0.0) {
            return bad("laplace", "must be finite and >= 0", self.laplace);
        }
        if !(self.prior_weight.is_finite() && self.prior_weight >= 0.0) {
            return bad("prior_weight", "must be finite and >= 0", self.prior_weight);
        }
        if !(1..=Self::MAX_ITERATIONS).contains(&self.iterations) {
            return Err(crate::Error::invalid(
                "iterations",
                format!(
                    "must be 1-{}, got {}",
                    Self::MAX_ITERATIONS,
                    self.iterations
                ),
            ));
        }
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            return bad("tolerance", "must be finite and >= 0", self.tolerance);
        }
        Ok(())
    }
}

/// Weighted sums of x and x^2: a normal's sufficient statistics.
#[derive(Debug, Clone, Copy, Default)]
struct Moments {
    w: f64,
    s1: f64,
    s2: f64,
}

impl Moments {
    fn add(&mut self, x: f64, w: f64) {
        self.w += w;
        self.s1 += w * x;
        self.s2 += w * x * x;
    }

    fn mean_var(&self) -> (f64, f64) {
        let m = self.s1 / self.w;
        (m, (self.s2 / self.w - m * m).max(0.0))
    }

    /// Combined with `w0` pseudo-observations of N(mu0, sigma0^2). When `same_mean` is
    /// false only the spread is pooled (the prior's mean refers to another joint).
    fn pooled(
        &self,
        w0: f64,
        mu0: f64,
        sigma0: f64,
        same_mean: bool,
        sigma_min: f64,
    ) -> (f64, f64) {
        let (m, v) = self.mean_var();
        let w = self.w;
        let (mean, var) = if same_mean {
            let mean = (w * m + w0 * mu0) / (w + w0);
            let s2 = w * (v + m * m) + w0 * (sigma0 * sigma0 + mu0 * mu0);
            (mean, (s2 / (w + w0) - mean * mean).max(0.0))
        } else {
            (m, (w * v + w0 * sigma0 * sigma0) / (w + w0))
        };
        (mean, var.sqrt().max(sigma_min))
    }
}

/// The von Mises fit of weighted angles pooled with `w0` pseudo-observations of
/// `prior` (whose mean resultant vector is A(kappa0) (cos mu0, sin mu0)).
fn fit_von_mises(angles: &[(f64, f64)], prior: &VonMises, w0: f64, kappa_max: f64) -> VonMises {
    let r0 = bessel_ratio(prior.kappa()) * w0;
    let (mut c, mut s, mut w) = (r0 * prior.mu().cos(), r0 * prior.mu().sin(), w0);
    for &(a, wi) in angles {
        c += wi * a.cos();
        s += wi * a.sin();
        w += wi;
    }
    let r = ((c * c + s * s).sqrt() / w).min(1.0);
    let kappa = inverse_bessel_ratio(r).min(kappa_max);
    let mu = if r > 0.0 { s.atan2(c) } else { 0.0 };
    VonMises::new(mu, kappa).unwrap_or(*prior)
}

/// Theta_c from the category's observations (non-empty, positive weights).
fn fit_category(obs: &[&Observation], prior: &CategoryTheta, s: &LearnSettings) -> CategoryTheta {
    let w_total: f64 = obs.iter().map(|o| o.weight).sum();
    // The prior's pseudo-observations: `prior_weight` of them while the category has
    // at most as many observations, then fading as prior_weight^2 / W, so they guard
    // a rare category without biasing a well-observed one (a von Mises of kappa 25
    // seen 150 times would lose a quarter of its kappa to 2 fixed loose ones).
    let w0 = s.prior_weight * (s.prior_weight / w_total).min(1.0);
    // rel and ori do not depend on the joint.
    let mut rel = Vec::with_capacity(obs.len());
    let mut ori = Vec::with_capacity(obs.len());
    let mut act = [0.0; 5];
    for o in obs {
        let f = features(&o.position, o.yaw, prior.joint, &o.pose);
        rel.push((f.rel, o.weight));
        ori.push((f.ori, o.weight));
        act[o.activity.index()] += o.weight;
    }
    // The designated joint: the highest weighted log-likelihood of the distance and
    // height terms under each joint's own MLE (sigma floored). With fewer than
    // `prior_weight` observations the prior's joint stays.
    let stats = |j: Joint| {
        let (mut ld, mut dz) = (Moments::default(), Moments::default());
        let mut ds = Vec::with_capacity(obs.len());
        for o in obs {
            let f = features(&o.position, o.yaw, j, &o.pose);
            ds.push((f.d, f.dz, o.weight));
            if f.d > 0.0 {
                ld.add(f.d.ln(), o.weight);
            }
            dz.add(f.dz, o.weight);
        }
        (ld, dz, ds)
    };
    let mut joint = prior.joint;
    if w_total >= s.prior_weight {
        let mut best = f64::NEG_INFINITY;
        for j in Joint::ALL {
            let (ld, dz, ds) = stats(j);
            if ld.w <= 0.0 {
                continue;
            }
            let (m, v) = ld.mean_var();
            let (mh, vh) = dz.mean_var();
            let (Ok(dist), Ok(height)) = (
                LogNormal::new(m, v.sqrt().max(s.sigma_min)),
                Normal::new(mh, vh.sqrt().max(s.sigma_min)),
            ) else {
                continue;
            };
            let ll: f64 = ds
                .iter()
                .map(|&(d, z, w)| w * (dist.ln_pdf(d) + height.ln_pdf(z)))
                .sum();
            // Ties keep the prior's joint, else the earlier joint.
            if ll > best || (ll == best && j == prior.joint) {
                best = ll;
                joint = j;
            }
        }
    }
    let (ld, dz, _) = stats(joint);
    let same = joint == prior.joint;
    let dist = if ld.w > 0.0 {
        let (m, sd) = ld.pooled(w0, prior.dist.mu(), prior.dist.sigma(), same, s.sigma_min);
        LogNormal::new(m, sd).unwrap_or(prior.dist)
    } else {
        prior.dist
    };
    let (mh, sh) = dz.pooled(
        w0,
        prior.height.mu(),
        prior.height.sigma(),
        same,
        s.sigma_min,
    );
    let height = Normal::new(mh, sh).unwrap_or(prior.height);
    let mut activity = [0.0; 5];
    let denom = w_total + 5.0 * s.laplace;
    for a in 0..5 {
        activity[a] = if denom > 0.0 {
            (act[a] + s.laplace) / denom
        } else {
            prior.activity[a]
        };
    }
    CategoryTheta {
        joint,
        dist,
        rel: fit_von_mises(&rel, &prior.rel, w0, s.kappa_max),
        ori: fit_von_mises(&ori, &prior.ori, w0, s.kappa_max),
        height,
        activity,
    }
}

/// Normalises `counts + laplace`, or keeps `fallback` when there is nothing to count.
fn smoothed<const N: usize>(counts: &[f64; N], laplace: f64, fallback: &[f64; N]) -> [f64; N] {
    let total: f64 = counts.iter().sum::<f64>() + N as f64 * laplace;
    if total.is_nan() || total <= 0.0 || counts.iter().all(|&c| c <= 0.0) {
        return *fallback;
    }
    counts.map(|c| (c + laplace) / total)
}

fn usable(o: &Observation) -> bool {
    o.weight.is_finite()
        && o.weight > 0.0
        && o.position.iter().all(|v| v.is_finite())
        && o.yaw.is_finite()
}

/// The M-step of Eq. 4: Theta, the tables and the type prior maximising the weighted
/// log-likelihood of `observations`, guarded by `prior` (pseudo-observations) so a
/// rarely seen category cannot collapse. The designated joint of each category is
/// the one with the highest likelihood.
///
/// Per category with observations: for each of the 15 joints the log-normal of d
/// and the normal of dz by the weighted closed forms, keeping the joint with the
/// highest weighted log-likelihood (the prior's joint when the category's weight is
/// below `prior_weight`); then every density is pooled with `prior_weight`
/// pseudo-observations of the prior's, fading as `prior_weight^2 / W` once the
/// category's weight W exceeds `prior_weight` (sufficient statistics combined: the mean too
/// when the joint is the prior's, the spread only otherwise; the von Mises resultant
/// with A(kappa0) (cos mu0, sin mu0) each), sigma floored at `sigma_min` and kappa
/// capped at `kappa_max` (kappa = A^-1(R)). P(activity | category), P(activity |
/// type) and the type prior are counted with `laplace` pseudo-counts; the type prior
/// counts each distinct pose once, with the largest weight any object gives it (a
/// pose shared by several objects is one component). A category without
/// observations keeps the prior's Theta; alpha and the training facts are the
/// prior's.
pub fn fit_theta(
    observations: &[Observation],
    prior: &HumanModel,
    settings: &LearnSettings,
) -> HumanModel {
    let mut model = prior.clone();
    let obs: Vec<&Observation> = observations.iter().filter(|o| usable(o)).collect();
    let mut by_cat: Vec<Vec<&Observation>> = vec![Vec::new(); Category::ALL.len()];
    for o in &obs {
        by_cat[o.category.index()].push(o);
    }
    for c in Category::ALL {
        let list = &by_cat[c.index()];
        if !list.is_empty() {
            model.categories[c.index()] = fit_category(list, prior.theta(c), settings);
        }
    }
    let mut pa = [[0.0; 5]; 6];
    for o in &obs {
        pa[o.pose.kind.index()][o.activity.index()] += o.weight;
    }
    for t in PoseType::ALL {
        let k = t.index();
        model.pose_activity[k] = smoothed(&pa[k], settings.laplace, &prior.pose_activity[k]);
    }
    // Distinct poses by their exact coordinates, each counted once at its largest weight.
    let key = |p: &PoseCandidate| {
        (
            p.kind.index(),
            p.root.x.to_bits(),
            p.root.y.to_bits(),
            p.root.z.to_bits(),
            p.yaw.to_bits(),
        )
    };
    let mut keyed: Vec<_> = obs.iter().map(|o| (key(&o.pose), o.weight)).collect();
    keyed.sort_by(|a, b| a.0.cmp(&b.0).then(b.1.total_cmp(&a.1)));
    let mut types = [0.0; 6];
    let mut last = None;
    for (k, w) in keyed {
        if last != Some(k) {
            types[k.0] += w;
            last = Some(k);
        }
    }
    model.type_prior = smoothed(&types, settings.laplace, &prior.type_prior);
    model
}

/// The weighted mean of ln Psi (Eq. 1) over `observations`: Eq. 4's objective per
/// object. NaN without usable observations.
pub fn mean_log_likelihood(model: &HumanModel, observations: &[Observation]) -> f64 {
    let (mut s, mut w) = (0.0, 0.0);
    for o in observations.iter().filter(|o| usable(o)) {
        s += o.weight * model.ln_psi(o.category, &o.position, o.yaw, &o.pose, o.activity);
        w += o.weight;
    }
    s / w
}

/// The run of scene `scene` at iteration `iteration` of [`learn`].
fn scene_run(seed: u64, iteration: usize, scene: usize) -> Stream {
    Stream::root(seed).child("learn", ((iteration as u64) << 32) ^ scene as u64)
}

/// One scene's weighted observations: each object with each pose it was assigned
/// to, weighted by the share of kept sweeps.
fn scene_observations<F>(
    model: &HumanModel,
    scene: &TrainingScene,
    gibbs: &GibbsSettings,
    run: Stream,
    sampler: &F,
) -> crate::Result<Vec<Observation>>
where
    F: Fn(&ScenePosterior, &GibbsSettings, Stream) -> crate::Result<Samples> + Sync,
{
    let post = ScenePosterior::new(model, &scene.poses, scene.objects.clone());
    let samples = sampler(&post, gibbs, run)?;
    let mut out = Vec::new();
    for (i, o) in scene.objects.iter().enumerate() {
        let at = o.placements[0];
        let Some(counts) = samples.pose_counts.get(i) else {
            continue;
        };
        let total: u32 = counts.iter().map(|&(_, n)| n).sum();
        for &(h, n) in counts {
            if n == 0 || total == 0 {
                continue;
            }
            let (g, a) = post.pose_of(h);
            out.push(Observation {
                category: o.category,
                position: at.position,
                yaw: at.yaw,
                pose: scene.poses.candidates[g],
                activity: a,
                weight: n as f64 / total as f64,
            });
        }
    }
    Ok(out)
}

/// Eq. 4's alternation: from `init`, sample (c, H) per scene with the DP (O fixed),
/// refit Theta on all samples, until the mean log-likelihood stops improving.
///
/// Each iteration samples every scene with `settings.gibbs` (alpha taken from the
/// current model) on the run `Stream::root(seed).child("learn", iteration << 32 ^
/// scene)`, in parallel (collected in scene order, so the result does not depend on
/// the thread count), then [`fit_theta`] with `init` as the guarding prior. Stops
/// after `iterations`, or when the mean log-likelihood per object improves by less
/// than `tolerance`. Scenes without candidate poses or objects are skipped. The
/// training facts record the examples used, the iterations, the final
/// log-likelihood and the seed (`rooms` = examples; the caller may know better).
pub fn learn(
    scenes: &[TrainingScene],
    init: &HumanModel,
    settings: &LearnSettings,
    seed: u64,
) -> crate::Result<HumanModel> {
    settings.gibbs.validate()?;
    learn_with(scenes, init, settings, seed, |post, gibbs, run| {
        crate::inference::sample_posterior(post, gibbs, run)
    })
}

/// [`learn`] with another sampler of (c, H) in place of the DP's
/// [`crate::inference::sample_posterior`] (same contract: only
/// [`Samples::pose_counts`] is read), e.g. a finite mixture's or, in tests, an exact
/// one.
pub fn learn_with<F>(
    scenes: &[TrainingScene],
    init: &HumanModel,
    settings: &LearnSettings,
    seed: u64,
    sampler: F,
) -> crate::Result<HumanModel>
where
    F: Fn(&ScenePosterior, &GibbsSettings, Stream) -> crate::Result<Samples> + Sync,
{
    settings.validate()?;
    for (k, sc) in scenes.iter().enumerate() {
        if let Some(o) = sc
            .objects
            .iter()
            .find(|o| !o.given || o.placements.len() != 1)
        {
            return Err(crate::Error::invalid(
                "training scene",
                format!(
                    "scene {k}: every object must be given with exactly one placement ({} has {})",
                    o.category.name(),
                    o.placements.len()
                ),
            ));
        }
    }
    let used: Vec<&TrainingScene> = scenes
        .iter()
        .filter(|s| !s.poses.candidates.is_empty() && !s.objects.is_empty())
        .collect();
    if used.is_empty() {
        return Err(crate::Error::invalid(
            "training scenes",
            "none has both candidate poses and objects",
        ));
    }
    let mut model = init.clone();
    let mut prev = f64::NEG_INFINITY;
    let mut ll = f64::NAN;
    let mut done = 0;
    for it in 0..settings.iterations {
        let gibbs = GibbsSettings {
            alpha: model.alpha,
            ..settings.gibbs
        };
        let per_scene: Vec<crate::Result<Vec<Observation>>> = used
            .par_iter()
            .enumerate()
            .map(|(k, sc)| scene_observations(&model, sc, &gibbs, scene_run(seed, it, k), &sampler))
            .collect();
        let mut obs = Vec::new();
        for r in per_scene {
            obs.extend(r?);
        }
        let next = fit_theta(&obs, init, settings);
        ll = mean_log_likelihood(&next, &obs);
        model = next;
        done = it + 1;
        let gain = ll - prev;
        if gain.is_nan() || gain < settings.tolerance {
            break;
        }
        prev = ll;
    }
    model.training = super::TrainingFacts {
        rooms: used.len(),
        examples: used.len(),
        iterations: done,
        log_likelihood: if ll.is_finite() { ll } else { 0.0 },
        seed,
        source: "learned by Eq. 4 (DP sampling of poses, maximum likelihood of Theta)".into(),
    };
    Ok(model)
}
