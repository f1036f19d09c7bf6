//! Rows ln Psi(O_i = placement, h) over every pose h, the unit of work of the pose step
//! (Eq. 2) and of the assignment step, kept in a bounded least-recently-used cache per
//! chain (a chain revisits few placements). Values are stored as f32: ample for log
//! weights, and half the memory.

use super::categorical::cumulate_log;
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

#[cfg(test)]
mod tests {
    use super::*;

    /// ln Psi(i, o, h) = -(i + 2o + 3h) / 10, P0 uniform.
    struct Lin;
    impl Posterior for Lin {
        fn n_objects(&self) -> usize {
            3
        }
        fn is_given(&self, _: usize) -> bool {
            false
        }
        fn n_placements(&self, _: usize) -> usize {
            5
        }
        fn n_poses(&self) -> usize {
            4
        }
        fn ln_p0(&self, _: usize) -> f64 {
            0.0
        }
        fn ln_psi(&self, i: usize, o: usize, h: usize) -> f64 {
            -((i + 2 * o + 3 * h) as f64) / 10.0
        }
        fn conflicts(&self, _: usize, _: usize, _: usize, _: usize) -> bool {
            false
        }
    }

    #[test]
    fn rows_are_right_through_evictions() {
        let mut cache = RowCache::new(4, 1);
        cache.capacity = 2;
        let keys = [
            (0, 0),
            (1, 2),
            (0, 0),
            (2, 4),
            (1, 2),
            (0, 0),
            (2, 4),
            (1, 1),
        ];
        for &(i, o) in &keys {
            let row = cache.get(&Lin, i, o).unwrap().to_vec();
            for (h, &v) in row.iter().enumerate() {
                assert!((v as f64 - Lin.ln_psi(i, o, h)).abs() < 1e-6);
            }
            let z = cache.ln_evidence(&Lin, i, o, &[0.0; 4]).unwrap();
            let want = (0..4).map(|h| Lin.ln_psi(i, o, h).exp()).sum::<f64>().ln();
            assert!((z - want).abs() < 1e-6, "{z} vs {want}");
            assert!(cache.rows.len() <= 2);
        }
        // (0,0) miss, (1,2) miss, (0,0) hit, (2,4) miss evicts (1,2), (1,2) miss
        // evicts (0,0), (0,0) miss, (2,4) miss, (1,1) miss.
        assert_eq!(cache.misses, 7);
    }
}

/// Bytes of columns each chain may keep (default 24 MiB).
pub(crate) const COLUMN_BYTES: usize = 24 << 20;

/// Linear weights below this share of a column's largest are left out of the
/// placement step's recorded conditional (Rao-Blackwellised estimate).
pub(crate) const RECORD_FLOOR: f64 = 1e-12;

/// What the placement step (Eq. 3) and the recorded conditional need of ln Psi(O_i =
/// o, h) over every placement o of object `i` under pose `h`, computed once per
/// (object, pose) and reused while the pose recurs.
#[derive(Debug)]
pub(crate) struct Column {
    /// Running sums of exp(ln Psi - max) over the placements ([`cumulate_log`]).
    pub cum: Vec<f64>,
    /// Their total; None when Psi is zero at every placement.
    pub total: Option<f64>,
    /// (placement, exp(ln Psi - max)) of the placements above [`RECORD_FLOOR`], in
    /// placement order, ln Psi rounded to f32 (the recorded conditional's weights).
    pub significant: Vec<(u32, f64)>,
}

impl Column {
    fn bytes(&self) -> usize {
        8 * self.cum.len() + 16 * self.significant.len()
    }
}

/// Columns keyed by (object, pose), kept least-recently-used within `COLUMN_BYTES`
/// (a chain's poses concentrate, so columns recur).
#[derive(Debug, Default)]
pub(crate) struct ColumnCache {
    used: usize,
    map: HashMap<(usize, usize), (u64, Column)>,
    tick: u64,
    scratch: Vec<f32>,
    /// Psi evaluations made filling columns.
    pub evals: u64,
}

impl ColumnCache {
    /// The column of object `i` under pose `h`, computed on a miss; an error when
    /// Psi is NaN or `+inf` in it.
    pub fn get<P: Posterior>(&mut self, post: &P, i: usize, h: usize) -> crate::Result<&Column> {
        self.tick += 1;
        let key = (i, h);
        if self.map.contains_key(&key) {
            let e = self.map.get_mut(&key).expect("present");
            e.0 = self.tick;
            return Ok(&e.1);
        }
        let n = post.n_placements(i);
        let col = &mut self.scratch;
        col.clear();
        for o in 0..n {
            let v = post.ln_psi(i, o, h);
            if v.is_nan() || v == f64::INFINITY {
                return Err(bad_psi(i, o, h, v));
            }
            col.push(v as f32);
        }
        self.evals += n as u64;
        let mut cum: Vec<f64> = col.iter().map(|&c| c as f64).collect();
        let total = cumulate_log(&mut cum);
        let max = col.iter().fold(f32::NEG_INFINITY, |a, &b| a.max(b));
        let significant = if max.is_finite() {
            col.iter()
                .enumerate()
                .filter_map(|(o, &v)| {
                    let e = ((v - max) as f64).exp();
                    (e > RECORD_FLOOR).then_some((o as u32, e))
                })
                .collect()
        } else {
            Vec::new()
        };
        let column = Column {
            cum,
            total,
            significant,
        };
        let bytes = column.bytes();
        while self.used + bytes > COLUMN_BYTES && !self.map.is_empty() {
            // Ticks are unique, so the victim does not depend on the map's order.
            let victim = *self
                .map
                .iter()
                .min_by_key(|(_, e)| e.0)
                .map(|(k, _)| k)
                .expect("not empty");
            let gone = self.map.remove(&victim).expect("present");
            self.used -= gone.1.bytes();
        }
        self.used += bytes;
        Ok(&self.map.entry(key).or_insert((self.tick, column)).1)
    }
}
