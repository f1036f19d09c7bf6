//! Rows ln Psi(O_i = placement, h) over every pose h, the unit of work of the pose step
//! (Eq. 2) and of the assignment step, kept in a bounded least-recently-used cache per
//! chain (a chain revisits few placements). Values are stored as f32: ample for log
//! weights, and half the memory.

use super::Posterior;
use std::collections::HashMap;

/// Bytes of rows each chain may keep (default 32 MiB).
pub(crate) const CACHE_BYTES: usize = 32 << 20;

/// One row per (object, placement) key; evicts the least recently used row when full.
#[derive(Debug)]
pub(crate) struct RowCache {
    n_poses: usize,
    capacity: usize,
    index: HashMap<(usize, usize), usize>,
    rows: Vec<Row>,
    tick: u64,
    scratch: Vec<f64>,
    /// Rows computed so far (cache misses), each `n_poses` Psi evaluations.
    pub misses: u64,
}

#[derive(Debug)]
struct Row {
    key: (usize, usize),
    last: u64,
    data: Vec<f32>,
    /// ln sum_h P0(h) Psi(o, h), once asked for.
    ln_evidence: Option<f64>,
}

impl RowCache {
    /// A cache of rows of `n_poses` values, holding at least `min_rows` rows.
    pub fn new(n_poses: usize, min_rows: usize) -> Self {
        let capacity = (CACHE_BYTES / (4 * n_poses.max(1))).max(min_rows).max(1);
        RowCache {
            n_poses,
            capacity,
            index: HashMap::new(),
            rows: Vec::new(),
            tick: 0,
            scratch: vec![0.0; n_poses],
            misses: 0,
        }
    }

    /// The row of object `i` at `placement`, computed on a miss. An error when Psi
    /// is NaN or `+inf` somewhere in it.
    pub fn get<P: Posterior>(
        &mut self,
        post: &P,
        i: usize,
        placement: usize,
    ) -> crate::Result<&[f32]> {
        self.tick += 1;
        let key = (i, placement);
        if let Some(&slot) = self.index.get(&key) {
            self.rows[slot].last = self.tick;
            return Ok(&self.rows[slot].data);
        }
        self.misses += 1;
        compute_row(post, i, placement, &mut self.scratch)?;
        let slot = if self.rows.len() < self.capacity {
            self.rows.push(Row {
                key,
                last: 0,
                data: vec![0.0; self.n_poses],
                ln_evidence: None,
            });
            self.rows.len() - 1
        } else {
            let slot = (0..self.rows.len())
                .min_by_key(|&s| self.rows[s].last)
                .expect("capacity >= 1");
            self.index.remove(&self.rows[slot].key);
            slot
        };
        let row = &mut self.rows[slot];
        row.key = key;
        row.last = self.tick;
        row.ln_evidence = None;
        for (d, &s) in row.data.iter_mut().zip(&self.scratch) {
            *d = s as f32;
        }
        self.index.insert(key, slot);
        Ok(&self.rows[slot].data)
    }
}

impl RowCache {
    /// ln Z(o) = ln sum_h P0(h) Psi(O_i = o, h), the evidence of a placement with its
    /// pose marginalised, from the cached row (computed once per row).
    pub fn ln_evidence<P: Posterior>(
        &mut self,
        post: &P,
        i: usize,
        placement: usize,
        ln_p0: &[f64],
    ) -> crate::Result<f64> {
        self.get(post, i, placement)?;
        let slot = self.index[&(i, placement)];
        let row = &mut self.rows[slot];
        if let Some(z) = row.ln_evidence {
            return Ok(z);
        }
        let max = row
            .data
            .iter()
            .zip(ln_p0)
            .map(|(&a, &b)| a as f64 + b)
            .fold(f64::NEG_INFINITY, f64::max);
        let z = if max == f64::NEG_INFINITY {
            max
        } else {
            let s: f64 = row
                .data
                .iter()
                .zip(ln_p0)
                .map(|(&a, &b)| a as f64 + b - max)
                .filter(|&v| v > -super::categorical::LOG_CUTOFF)
                .map(f64::exp)
                .sum();
            max + s.ln()
        };
        row.ln_evidence = Some(z);
        Ok(z)
    }
}

/// Fills `out` with ln Psi(i, placement, h) for every pose, checking for NaN / `+inf`.
pub(crate) fn compute_row<P: Posterior>(
    post: &P,
    i: usize,
    placement: usize,
    out: &mut [f64],
) -> crate::Result<()> {
    post.ln_psi_row(i, placement, out);
    if let Some(h) = out.iter().position(|v| v.is_nan() || *v == f64::INFINITY) {
        return Err(bad_psi(i, placement, h, out[h]));
    }
    Ok(())
}

/// The error for a NaN or `+inf` potential.
pub(crate) fn bad_psi(i: usize, placement: usize, pose: usize, v: f64) -> crate::Error {
    crate::Error::invalid(
        "ln_psi",
        format!(
            "object {i}, placement {placement}, pose {pose} has ln Psi = {v}; \
             expected a finite value or -inf"
        ),
    )
}

/// The f32 row of a given object, computed once per run and shared by the chains.
pub(crate) fn fixed_row<P: Posterior>(post: &P, i: usize) -> crate::Result<Vec<f32>> {
    let mut out = vec![0.0; post.n_poses()];
    compute_row(post, i, 0, &mut out)?;
    Ok(out.iter().map(|&v| v as f32).collect())
}
