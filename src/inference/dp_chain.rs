//! One chain of the DP Gibbs sampler (Neal 2000, algorithm 8): its state, its
//! initialisation, the three steps of a sweep (c, H by Eq. 2, O by Eq. 3) and what it
//! records of every kept sweep.
//!
//! Components live in slots: `pose[s]` and `count[s]` for slot `s`, active while
//! `count[s] > 0`; emptied slots are reused last-in first-out. Kept states are
//! relabelled by first appearance, so the labels do not depend on slot history.

use super::categorical::{cumulate_linear, draw_cumulative, sample_log, PoseTable, RemovalSampler};
use super::conflict_index::ConflictIndex;
use super::dp_settings::{ChainState, GibbsSettings};
use super::jump_proposal::JumpProposal;
use super::psi_rows::{bad_psi, compute_row, ColumnCache, RowCache};
use super::Posterior;
use rand::Rng;
use std::collections::BTreeMap;

/// Infeasible candidates the placement step removes one by one (sampling without
/// replacement) before zeroing every conflicting candidate at once.
const REMOVALS: usize = 256;
/// Prior draws tried when initialising a free object before scanning its candidates.
const INIT_TRIES: usize = 32;

/// What the chains share: the posterior, the settings, P0 and the given objects' rows.
pub(crate) struct Shared<'a, P: Posterior> {
    pub post: &'a P,
    pub settings: GibbsSettings,
    pub p0: PoseTable,
    /// Row of each given object (empty for free objects).
    pub fixed_rows: Vec<Vec<f32>>,
    /// Jump proposal of each free object (`None` for given objects or without jumps).
    pub jumps: Vec<Option<JumpProposal>>,
}

/// What one chain saw over its kept sweeps.
#[derive(Debug, Default)]
pub(crate) struct ChainOutput {
    pub placement_counts: Vec<Vec<u32>>,
    pub placement_conditionals: Vec<Vec<f64>>,
    pub pose_counts: Vec<BTreeMap<usize, u32>>,
    pub joint_counts: Vec<BTreeMap<(usize, usize), u32>>,
    pub components: Vec<u32>,
    pub states: Vec<ChainState>,
    /// Psi evaluations made by this chain (rows and placement steps).
    pub psi_evals: u64,
    /// Placement jumps tried (a proposal other than the current placement) and taken.
    pub jumps_tried: u64,
    pub jumps_taken: u64,
    /// Kept states whose conditionals were recorded.
    pub conditional_records: usize,
}

/// A chain's state and scratch buffers.
pub(crate) struct Chain<'s, 'a, P: Posterior> {
    sh: &'s Shared<'a, P>,
    rng: crate::rng::Rng,
    /// c: slot of each object.
    c: Vec<usize>,
    /// O: placement of each object.
    o: Vec<usize>,
    pose: Vec<usize>,
    count: Vec<usize>,
    empty: Vec<usize>,
    cache: RowCache,
    cols: ColumnCache,
    /// Pose-sized scratch (Eq. 2 weights).
    w: Vec<f64>,
    /// Placement-sized scratch (Eq. 3 weights: running sums, and linear).
    wo: Vec<f64>,
    wl: Vec<f64>,
    removal: RemovalSampler,
    /// Assignment-step scratch: weights and what each stands for.
    cw: Vec<f64>,
    cwho: Vec<Choice>,
    aux: Vec<usize>,
    /// The placed objects at their current placements, for feasibility tests.
    placed: ConflictIndex,
    /// Pose-step scratch: the members of each slot.
    members: Vec<Vec<usize>>,
    psi_evals: u64,
    jumps_tried: u64,
    jumps_taken: u64,
    /// Kept states recorded so far.
    kept: usize,
}

#[derive(Debug, Clone, Copy)]
enum Choice {
    Slot(usize),
    Aux(usize),
}

/// The row of object `i` at placement `o`: shared for given objects, cached otherwise.
fn row<'r, P: Posterior>(
    sh: &'r Shared<'_, P>,
    cache: &'r mut RowCache,
    i: usize,
    o: usize,
) -> crate::Result<&'r [f32]> {
    if sh.post.is_given(i) {
        Ok(&sh.fixed_rows[i])
    } else {
        cache.get(sh.post, i, o)
    }
}

impl<'s, 'a, P: Posterior> Chain<'s, 'a, P> {
    /// A chain drawing from `rng`, initialised as documented on [`Chain::initialise`].
    pub fn new(sh: &'s Shared<'a, P>, rng: crate::rng::Rng) -> crate::Result<Self> {
        let post = sh.post;
        let n = post.n_objects();
        let max_pl = (0..n).map(|i| post.n_placements(i)).max().unwrap_or(0);
        let mut chain = Chain {
            sh,
            rng,
            c: vec![0; n],
            o: vec![0; n],
            pose: Vec::with_capacity(n + sh.settings.auxiliary),
            count: Vec::with_capacity(n + sh.settings.auxiliary),
            empty: Vec::new(),
            cache: RowCache::new(post.n_poses(), 2 * n + 2),
            cols: ColumnCache::default(),
            w: vec![0.0; post.n_poses()],
            wo: vec![0.0; max_pl],
            wl: vec![0.0; max_pl],
            removal: RemovalSampler::default(),
            cw: Vec::with_capacity(n + sh.settings.auxiliary),
            cwho: Vec::with_capacity(n + sh.settings.auxiliary),
            aux: vec![0; sh.settings.auxiliary],
            placed: ConflictIndex::new(post),
            members: Vec::new(),
            psi_evals: 0,
            jumps_tried: 0,
            jumps_taken: 0,
            kept: 0,
        };
        chain.initialise()?;
        Ok(chain)
    }

    /// Every object in its own component. Given objects first: H drawn from
    /// P0(h) Psi(G_i, h). Then each free object in index order, generatively: a pose
    /// h' from P0, O_i from Psi(O_i, h') among the placements free of conflict with
    /// the objects placed so far, then H from P0(h) Psi(O_i, h). After
    /// `INIT_TRIES` prior draws that allow no placement, the candidates are scanned
    /// for one with a possible pose, conflict-free if any is. An object with no
    /// possible (placement, pose) at all is an error: the posterior is zero.
    fn initialise(&mut self) -> crate::Result<()> {
        let post = self.sh.post;
        let n = post.n_objects();
        let order: Vec<usize> = (0..n)
            .filter(|&i| post.is_given(i))
            .chain((0..n).filter(|&i| !post.is_given(i)))
            .collect();
        for &i in &order {
            let o = if post.is_given(i) {
                0
            } else {
                self.initial_placement(i)?
            };
            self.o[i] = o;
            self.placed.set(post, i, o);
            let h = self.draw_pose_for(&[i])?.ok_or_else(|| {
                crate::Error::invalid(
                    "posterior",
                    format!("object {i}: P0(h) Psi(O_i, h) is zero for every pose"),
                )
            })?;
            self.c[i] = self.pose.len();
            self.pose.push(h);
            self.count.push(1);
        }
        Ok(())
    }

    /// A placement for free object `i` at initialisation (see [`Chain::initialise`]).
    fn initial_placement(&mut self, i: usize) -> crate::Result<usize> {
        let post = self.sh.post;
        let np = post.n_placements(i);
        if np == 0 {
            return Err(crate::Error::invalid(
                "posterior",
                format!("free object {i} has no candidate placements"),
            ));
        }
        for _ in 0..INIT_TRIES {
            let h = self.sh.p0.draw(&mut self.rng);
            if let Some(o) = self.draw_placement(i, h)? {
                return Ok(o);
            }
        }
        // Scan: the first candidate (conflict-free first) with some possible pose.
        let mut fallback = None;
        for o in 0..np {
            let feasible = !self.placed.conflicts(post, i, o);
            if !feasible && fallback.is_some() {
                continue;
            }
            let mut r = std::mem::take(&mut self.w);
            compute_row(post, i, o, &mut r)?;
            self.psi_evals += r.len() as u64;
            let possible = r
                .iter()
                .zip(&self.sh.p0.ln_p0)
                .any(|(a, b)| (a + b) > f64::NEG_INFINITY);
            self.w = r;
            if possible {
                if feasible {
                    return Ok(o);
                }
                fallback = Some(o);
            }
        }
        fallback.ok_or_else(|| {
            crate::Error::invalid(
                "posterior",
                format!("free object {i}: Psi is zero for every placement and pose"),
            )
        })
    }

    /// Draws a placement of free object `i` from Psi(o, h) over the candidates free of
    /// conflict with the placed objects at their current placements (Eq. 3).
    /// `None` when none is both possible and free. Cost: a binary search over the
    /// cached column when the first draw is free; else draws without replacement
    /// (O(log m) each), and after `REMOVALS` of them one feasibility test per
    /// candidate (m = the object's placements).
    fn draw_placement(&mut self, i: usize, h: usize) -> crate::Result<Option<usize>> {
        let post = self.sh.post;
        let np = post.n_placements(i);
        let col = self.cols.get(post, i, h)?;
        let Some(total) = col.total else {
            return Ok(None);
        };
        let placed = &self.placed;
        let feasible = |o: usize| !placed.conflicts(post, i, o);
        // Sampling without replacement until a feasible draw is exact for the
        // restricted distribution: removing infeasible candidates keeps the odds
        // among the feasible ones.
        let o = draw_cumulative(&col.cum, total, &mut self.rng);
        if feasible(o) {
            return Ok(Some(o));
        }
        let wl = &mut self.wl[..np];
        let mut prev = 0.0;
        for (l, &c) in wl.iter_mut().zip(col.cum.iter()) {
            *l = c - prev;
            prev = c;
        }
        wl[o] = 0.0;
        self.removal.build(wl);
        for _ in 0..REMOVALS {
            let Some(o) = self.removal.draw(wl, &mut self.rng) else {
                return Ok(None);
            };
            if feasible(o) {
                return Ok(Some(o));
            }
            self.removal.remove(wl, o);
        }
        // Many conflicting favourites: zero every candidate in conflict.
        for (o, w) in wl.iter_mut().enumerate() {
            if *w > 0.0 && !feasible(o) {
                *w = 0.0;
            }
        }
        let wo = &mut self.wo[..np];
        wo.copy_from_slice(wl);
        Ok(cumulate_linear(wo).map(|t| draw_cumulative(wo, t, &mut self.rng)))
    }

    /// Draws a pose from P0(h) prod_{i in members} Psi(O_i, h) (Eq. 2), exactly by
    /// enumeration; `None` when it is zero everywhere.
    fn draw_pose_for(&mut self, members: &[usize]) -> crate::Result<Option<usize>> {
        let sh = self.sh;
        let w = &mut self.w;
        w.copy_from_slice(&sh.p0.ln_p0);
        for &i in members {
            let r = row(sh, &mut self.cache, i, self.o[i])?;
            for (a, &b) in w.iter_mut().zip(r) {
                *a += b as f64;
            }
        }
        Ok(sample_log(w, &mut self.rng))
    }

    /// The reassignment jump of free object `j`: a Metropolis-Hastings move of
    /// (c_j, O_j) given everything else, with the pose of a new component
    /// marginalised. Targets pi(k, o) = n_{-j,k} Psi(o, H_k) for each of the K other
    /// components and pi(new, o) = alpha Z(o), Z(o) = sum_h P0(h) Psi(o, h) with P0
    /// normalised (the conditional of algorithm 8 before its auxiliary poses are
    /// drawn; j alone counts as new). The proposal is independent of the state: a new component with
    /// probability 1/2 (1 when K = 0), else one of the K uniformly, and o' from the
    /// fixed q; accepted with min(1, pi(x') Q(x) / (pi(x) Q(x'))). A new component
    /// then draws H from P0(h) Psi(o', h); a conflicting o' is rejected. Lets an
    /// object that shares its pose leave for a distant surface that the Gibbs steps,
    /// moving O and c one at a time, would not reach.
    fn jump(&mut self, j: usize) -> crate::Result<()> {
        let sh = self.sh;
        let Some(q) = sh.jumps[j].as_ref() else {
            return Ok(());
        };
        let post = sh.post;
        let s = self.c[j];
        let alone = self.count[s] == 1;
        // The other components, in slot order (no allocation on this hot path).
        let count = &self.count;
        let other = move |t: &usize| count[*t] > 0 && !(alone && *t == s);
        let k = (0..self.pose.len()).filter(other).count();
        let p_new = if k == 0 { 1.0 } else { 0.5 };
        let ln_rho = |to: Option<usize>| match to {
            None => f64::ln(p_new),
            Some(_) => ((1.0 - p_new) / k as f64).ln(),
        };
        let o = self.o[j];
        let o2 = q.draw(&mut self.rng);
        let to = if k == 0 || self.rng.random::<f64>() < p_new {
            None
        } else {
            let r = self.rng.random_range(0..k);
            (0..self.pose.len()).filter(other).nth(r)
        };
        let from = if alone { None } else { Some(s) };
        if to == from && o2 == o {
            return Ok(());
        }
        self.jumps_tried += 1;
        if o2 != o && self.placed.conflicts(post, j, o2) {
            return Ok(());
        }
        let alpha = sh.settings.alpha;
        let ln_pi = |chain: &mut Self, to: Option<usize>, o: usize| -> crate::Result<f64> {
            Ok(match to {
                None => {
                    alpha.ln() + chain.cache.ln_evidence(post, j, o, &sh.p0.ln_p0)? - sh.p0.ln_total
                }
                Some(t) => {
                    let n_t = chain.count[t] - usize::from(chain.c[j] == t);
                    // One value, not the whole row: most of these moves are rejected.
                    let h = chain.pose[t];
                    let psi = post.ln_psi(j, o, h);
                    chain.psi_evals += 1;
                    if psi.is_nan() || psi == f64::INFINITY {
                        return Err(bad_psi(j, o, h, psi));
                    }
                    (n_t as f64).ln() + psi
                }
            })
        };
        let ln_new = ln_pi(self, to, o2)?;
        if ln_new == f64::NEG_INFINITY {
            return Ok(());
        }
        let ln_cur = ln_pi(self, from, o)?;
        let log_a = ln_new - ln_cur + ln_rho(from) + q.ln_q[o] - ln_rho(to) - q.ln_q[o2];
        if log_a < 0.0 && self.rng.random::<f64>().ln() >= log_a {
            return Ok(());
        }
        self.o[j] = o2;
        self.placed.set(post, j, o2);
        match to {
            None => {
                let t = if alone {
                    s
                } else {
                    self.count[s] -= 1;
                    let t = self.take_slot();
                    self.c[j] = t;
                    self.count[t] = 1;
                    t
                };
                if let Some(h) = self.draw_pose_for(&[j])? {
                    self.pose[t] = h;
                }
            }
            Some(t) => {
                self.count[s] -= 1;
                if self.count[s] == 0 {
                    self.empty.push(s);
                }
                self.c[j] = t;
                self.count[t] += 1;
            }
        }
        self.jumps_taken += 1;
        Ok(())
    }

    /// An empty slot for a new component (reused last-in first-out), its count 0.
    fn take_slot(&mut self) -> usize {
        match self.empty.pop() {
            Some(s) => s,
            None => {
                self.pose.push(0);
                self.count.push(0);
                self.pose.len() - 1
            }
        }
    }

    /// One sweep: every c_i, then every H_k, then every free O_j, then the jumps.
    pub fn sweep(&mut self) -> crate::Result<()> {
        let n = self.sh.post.n_objects();
        for i in 0..n {
            self.update_assignment(i)?;
        }
        // Each slot's members, in object order, from one pass over the objects.
        let mut members = std::mem::take(&mut self.members);
        members.resize_with(self.pose.len(), Vec::new);
        members.iter_mut().for_each(Vec::clear);
        for i in 0..n {
            members[self.c[i]].push(i);
        }
        for (s, m) in members.iter().enumerate() {
            if self.count[s] == 0 {
                continue;
            }
            if let Some(h) = self.draw_pose_for(m)? {
                self.pose[s] = h;
            }
        }
        self.members = members;
        for j in 0..n {
            if self.sh.post.is_given(j) {
                continue;
            }
            let h = self.pose[self.c[j]];
            if let Some(o) = self.draw_placement(j, h)? {
                self.o[j] = o;
                self.placed.set(self.sh.post, j, o);
            }
        }
        for j in 0..n {
            self.jump(j)?;
        }
        Ok(())
    }

    /// Algorithm 8's update of c_i with z auxiliary poses: existing component k with
    /// weight n_{-i,k} Psi(O_i, H_k), each auxiliary with (alpha / z) Psi(O_i, H_aux).
    /// When every weight is zero (only possible from an impossible state) c_i stays.
    fn update_assignment(&mut self, i: usize) -> crate::Result<()> {
        let sh = self.sh;
        let z = sh.settings.auxiliary;
        let k = self.c[i];
        self.count[k] -= 1;
        let singleton = self.count[k] == 0;
        for a in 0..z {
            self.aux[a] = if a == 0 && singleton {
                self.pose[k]
            } else {
                sh.p0.draw(&mut self.rng)
            };
        }
        if singleton {
            self.empty.push(k);
        }
        let r = row(sh, &mut self.cache, i, self.o[i])?;
        self.cw.clear();
        self.cwho.clear();
        for s in 0..self.pose.len() {
            if self.count[s] > 0 {
                self.cw
                    .push((self.count[s] as f64).ln() + r[self.pose[s]] as f64);
                self.cwho.push(Choice::Slot(s));
            }
        }
        let ln_aux = (sh.settings.alpha / z as f64).ln();
        for a in 0..z {
            self.cw.push(ln_aux + r[self.aux[a]] as f64);
            self.cwho.push(Choice::Aux(a));
        }
        match sample_log(&mut self.cw, &mut self.rng).map(|x| self.cwho[x]) {
            Some(Choice::Slot(s)) => {
                self.c[i] = s;
                self.count[s] += 1;
            }
            Some(Choice::Aux(a)) => {
                let s = self.take_slot();
                self.pose[s] = self.aux[a];
                self.count[s] = 1;
                self.c[i] = s;
            }
            None => {
                if singleton {
                    self.empty.pop();
                }
                self.count[k] += 1;
            }
        }
        Ok(())
    }

    /// The current state, components relabelled by first appearance.
    pub fn state(&self) -> ChainState {
        let mut label = vec![usize::MAX; self.pose.len()];
        let mut poses = Vec::new();
        let assignment = self
            .c
            .iter()
            .map(|&s| {
                if label[s] == usize::MAX {
                    label[s] = poses.len();
                    poses.push(self.pose[s]);
                }
                label[s]
            })
            .collect();
        ChainState {
            assignment,
            poses,
            placements: self.o.clone(),
        }
    }

    /// An empty output sized for this chain's posterior.
    pub fn output(&self) -> ChainOutput {
        let post = self.sh.post;
        let n = post.n_objects();
        ChainOutput {
            placement_counts: (0..n).map(|i| vec![0; post.n_placements(i)]).collect(),
            placement_conditionals: (0..n)
                .map(|i| {
                    vec![
                        0.0;
                        if post.is_given(i) {
                            0
                        } else {
                            post.n_placements(i)
                        }
                    ]
                })
                .collect(),
            pose_counts: vec![BTreeMap::new(); n],
            joint_counts: vec![BTreeMap::new(); n],
            components: vec![0; n + 1],
            ..ChainOutput::default()
        }
    }

    /// Runs `sweeps` burn-in sweeps, pushing each one's [`Chain::summary`] on `trace`
    /// when given.
    pub fn burn(
        &mut self,
        sweeps: usize,
        mut trace: Option<&mut Vec<[f64; 2]>>,
    ) -> crate::Result<()> {
        for _ in 0..sweeps {
            self.sweep()?;
            if let Some(t) = trace.as_deref_mut() {
                t.push(self.summary());
            }
        }
        Ok(())
    }

    /// Runs `states` kept states of `thin` sweeps each, recording each in `out` (its
    /// Rao-Blackwellised conditional every `conditional_every`-th kept state of the
    /// chain, the first included).
    pub fn keep(
        &mut self,
        states: usize,
        conditional_every: usize,
        out: &mut ChainOutput,
    ) -> crate::Result<()> {
        for _ in 0..states {
            for _ in 0..self.sh.settings.thin {
                self.sweep()?;
            }
            let conditional = self.kept.is_multiple_of(conditional_every.max(1));
            self.record(out, conditional)?;
            self.kept += 1;
        }
        Ok(())
    }

    /// What the convergence check follows of the current state: sum_i ln Psi(O_i,
    /// H_{c_i}) (Eq. 1 over every object) and the number of components.
    pub fn summary(&mut self) -> [f64; 2] {
        let post = self.sh.post;
        let n = self.c.len();
        let ln_psi: f64 = (0..n)
            .map(|i| post.ln_psi(i, self.o[i], self.pose[self.c[i]]))
            .sum();
        self.psi_evals += n as u64;
        let k = self.count.iter().filter(|&&c| c > 0).count();
        [ln_psi, k as f64]
    }

    /// Sets the chain's counters in `out`.
    pub fn finish(&self, out: &mut ChainOutput) {
        let post = self.sh.post;
        out.psi_evals =
            self.psi_evals + self.cache.misses * post.n_poses() as u64 + self.cols.evals;
        out.jumps_tried = self.jumps_tried;
        out.jumps_taken = self.jumps_taken;
    }

    /// Records the current state in `out`; with `conditional`, also each free
    /// object's full conditional of O.
    fn record(&mut self, out: &mut ChainOutput, conditional: bool) -> crate::Result<()> {
        let n = self.c.len();
        if conditional {
            out.conditional_records += 1;
        }
        for i in 0..n {
            let o = self.o[i];
            let h = self.pose[self.c[i]];
            out.placement_counts[i][o] += 1;
            if conditional && !self.sh.post.is_given(i) {
                // Rao-Blackwellised estimate: the full conditional of O_i (Eq. 3:
                // Psi(o, H_{c_i}) over the candidates free of the others' current
                // placements), normalised; only the significant candidates count.
                let post = self.sh.post;
                let col = self.cols.get(post, i, h)?;
                let placed = &self.placed;
                let w = &mut self.wo[..col.significant.len()];
                let mut sum = 0.0;
                for (x, &(o, e)) in w.iter_mut().zip(&col.significant) {
                    *x = if placed.conflicts(post, i, o as usize) {
                        0.0
                    } else {
                        e
                    };
                    sum += *x;
                }
                if sum > 0.0 {
                    let acc = &mut out.placement_conditionals[i];
                    for (&x, &(o, _)) in w.iter().zip(&col.significant) {
                        acc[o as usize] += x / sum;
                    }
                }
            }
            *out.pose_counts[i].entry(h).or_insert(0) += 1;
            *out.joint_counts[i].entry((o, h)).or_insert(0) += 1;
        }
        let k = self.count.iter().filter(|&&c| c > 0).count();
        out.components[k] += 1;
        if self.sh.settings.keep_states {
            out.states.push(self.state());
        }
        Ok(())
    }
}
