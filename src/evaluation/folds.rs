//! Cross-validation folds by room (paper section 6: 5 folds of the 20 rooms, training
//! on 16 and testing on 4), deterministic for a seed and balanced by room type.

use crate::synth::RoomType;
use crate::{Error, Result};
use rand::seq::SliceRandom;

/// An error unless `2 <= k <= rooms`: cross-validation needs two folds, and each
/// fold a test room.
pub fn check_folds(k: usize, rooms: usize) -> Result<()> {
    if k < 2 {
        return Err(Error::invalid(
            "folds",
            format!("cross-validation needs at least 2 folds, got {k}"),
        ));
    }
    if k > rooms {
        return Err(Error::invalid(
            "folds",
            format!(
                "{k} folds, but the benchmark has only {rooms} rooms (at most one fold per room)"
            ),
        ));
    }
    Ok(())
}

/// The fold (0..k) of each room. Rooms are grouped by type (in [`RoomType::ALL`]
/// order), each group shuffled with `crate::rng::stream(seed, "eval-folds", 0)`, then
/// dealt round-robin to the folds, continuing from group to group: every fold gets
/// `n / k` or `n / k + 1` rooms, and each type is spread as evenly as it can be.
/// Errors unless `2 <= k <= n` ([`check_folds`]).
pub fn assign_folds(room_types: &[RoomType], k: usize, seed: u64) -> Result<Vec<usize>> {
    let n = room_types.len();
    check_folds(k, n)?;
    let mut rng = crate::rng::stream(seed, "eval-folds", 0);
    let mut fold = vec![0; n];
    let mut next = 0;
    for t in RoomType::ALL {
        let mut group: Vec<usize> = (0..n).filter(|&i| room_types[i] == t).collect();
        group.shuffle(&mut rng);
        for i in group {
            fold[i] = next % k;
            next += 1;
        }
    }
    Ok(fold)
}
