//! Objects used together stay together (`human` only; an addition to the paper, issue
//! 12): once the arrangement is chosen, the keyboard is moved in front of the monitor
//! and the mouse beside the keyboard, on the same surface, where a free candidate
//! does that.
//!
//! Exact rule. Pairs (dependent, anchor), anchors first: (keyboard, monitor), then
//! (mouse, keyboard). Both must be placed. The user is the pose that explains the
//! anchor where it stands within 60 degrees of the anchor's facing (local +y), else
//! straight in front. Toward the user, a
//! keyboard's centre lies [`KEYBOARD_AHEAD`] m from the monitor's, within
//! [`KEYBOARD_ASIDE`] m of that line; a mouse's, on the user's right of the keyboard (on its left
//! only where the right has no free place),
//! edge to edge 0-[`MOUSE_GAP`] m apart (the boxes must not overlap) and within [`MOUSE_ASIDE`] m of the
//! keyboard's line across. These are the benchmark labellers' rules (SPEC Appendix B:
//! keyboard "before_monitor", mouse "beside_keyboard", gap 0.05-0.15 m) with room for
//! the candidate grid. Of the dependent's candidates on the anchor's surface that
//! meet this, overlap no other placed object and face within 45 degrees of the
//! anchor's yaw, the one nearest the rule's ideal point is taken (ties: more samples,
//! then lower index); its explaining pose is the anchor's. Where none meets it and the
//! anchor is the monitor, the monitor may move, on its surface with the same facing
//! and by at most [`ANCHOR_MOVE`], to the place that makes the least sum of its move
//! and the keyboard's miss. Where nothing works, both keep their places.

use super::arrangement_choice::{Choice, Distribution};
use crate::inference::ConflictIndex;
use crate::inference::Posterior;
use crate::math::wrap_angle;
use crate::model::{ScenePosterior, SlotPlacement};
use crate::objects::Category;

/// Keyboard centre's distance from the monitor's, toward the user, metres.
pub const KEYBOARD_AHEAD: (f32, f32) = (0.15, 0.50);
/// Keyboard centre's largest offset across that line, metres.
pub const KEYBOARD_ASIDE: f32 = 0.15;
/// Largest edge-to-edge gap between mouse and keyboard, metres.
pub const MOUSE_GAP: f32 = 0.20;
/// Mouse centre's largest offset from the keyboard's line across, metres.
pub const MOUSE_ASIDE: f32 = 0.12;
/// Added to a mouse candidate's miss on the keyboard's left, metres: more than any
/// miss on its right, so the left is taken only where the right has no free place.
const LEFT_SIDE: f32 = 1.0;
/// Largest angle between an anchor's facing and the direction to the pose that
/// explains it for that pose to count as its user, radians (60 degrees); beyond it
/// (a pose behind a monitor) the user is taken straight in front.
const USER_CONE: f32 = std::f32::consts::FRAC_PI_3;

/// Moves dependents next to their anchors in `chosen` (see the module doc).
/// `dists[d]` and `chosen[d]` belong to object `n_given + d` of `post`.
pub fn keep_together(
    post: &ScenePosterior<'_>,
    n_given: usize,
    dists: &[Distribution],
    chosen: &mut [Choice],
) {
    // (dependent, anchor, whether the anchor may move to make room).
    for (dependent, anchor, movable) in [
        (Category::Keyboard, Category::Monitor, true),
        (Category::Mouse, Category::Keyboard, false),
    ] {
        let find = |c: Category, chosen: &[Choice]| {
            (0..chosen.len()).find(|&d| {
                post.objects[n_given + d].category == c
                    && matches!(chosen[d], Choice::Placed { .. })
            })
        };
        let (Some(a), Some(d)) = (find(anchor, chosen), find(dependent, chosen)) else {
            continue;
        };
        let Choice::Placed {
            placement: ap,
            pose: apose,
            ..
        } = chosen[a]
        else {
            continue;
        };
        let (ia, id) = (n_given + a, n_given + d);
        let mut taken = ConflictIndex::new(post);
        for (e, c) in chosen.iter().enumerate() {
            if let (Choice::Placed { placement, .. }, true) = (c, e != d && e != a) {
                taken.set(post, n_given + e, *placement);
            }
        }
        let user = apose.map(|(h, _)| post.poses.candidates[post.pose_of(h).0].root);
        let pair = Pair {
            post,
            ia,
            id,
            user,
            weights: &dists[d].weights,
            taken: &taken,
        };
        let here = &post.objects[ia].placements[ap];
        let mut best = pair.dependent_at(ap).map(|(o, miss, w)| (ap, o, miss, w));
        if best.is_none() && movable {
            // Move the anchor (same surface and facing, within REACH_MOVE) where the
            // dependent then fits: the least total of the move and the miss.
            best = post.objects[ia]
                .placements
                .iter()
                .enumerate()
                .filter(|&(b, p)| {
                    p.surface == here.surface
                        && b != ap
                        && same_facing(p.yaw, here.yaw)
                        && dist2(p, here) <= ANCHOR_MOVE * ANCHOR_MOVE
                        && !taken.conflicts(post, ia, b)
                })
                .filter_map(|(b, p)| {
                    let (o, miss, w) = pair.dependent_at(b)?;
                    Some((b, o, miss + dist2(p, here).sqrt(), w))
                })
                .min_by(|x, y| x.2.total_cmp(&y.2).then(x.0.cmp(&y.0)).then(x.1.cmp(&y.1)));
        }
        let Some((b, o, _, w)) = best else {
            continue;
        };
        if b != ap {
            if let Choice::Placed {
                placement,
                confidence,
                ..
            } = &mut chosen[a]
            {
                *placement = b;
                *confidence = dists[a].weights.get(b).map_or(0.0, |&v| v as f32);
            }
        }
        if let Choice::Placed {
            placement,
            confidence,
            pose,
        } = &mut chosen[d]
        {
            if *placement != o {
                *placement = o;
                *confidence = (w as f32).clamp(0.0, 1.0);
                *pose = apose;
            }
        }
    }
}

/// Farthest an anchor is moved to make room for its dependent, metres.
pub const ANCHOR_MOVE: f32 = 0.5;

fn dist2(p: &SlotPlacement, q: &SlotPlacement) -> f32 {
    (p.position.x - q.position.x).powi(2) + (p.position.y - q.position.y).powi(2)
}

/// Yaws within 45 degrees.
fn same_facing(a: f32, b: f32) -> bool {
    wrap_angle(f64::from(a - b)).abs() <= 45f64.to_radians()
}

/// One (dependent, anchor) pair of a posterior, the other objects in `taken`.
struct Pair<'p, 'a> {
    post: &'p ScenePosterior<'a>,
    ia: usize,
    id: usize,
    /// Where the anchor's user stands (the explaining pose's root).
    user: Option<crate::math::Point3>,
    weights: &'p [f64],
    taken: &'p ConflictIndex,
}

impl Pair<'_, '_> {
    /// The dependent's best candidate with the anchor at placement `b`: (candidate,
    /// distance from the rule's ideal point in metres, its sample share).
    fn dependent_at(&self, b: usize) -> Option<(usize, f32, f64)> {
        let post = self.post;
        let at = &post.objects[self.ia].placements[b];
        let (ax, ay) = (at.position.x, at.position.y);
        // Unit vector from the anchor toward its user: the explaining pose where it
        // lies within USER_CONE of the anchor's facing (its local +y), else the facing.
        let (fx, fy) = (-at.yaw.sin(), at.yaw.cos());
        let (tx, ty) = self
            .user
            .map(|u| (u.x - ax, u.y - ay))
            .and_then(|(x, y)| {
                let n = (x * x + y * y).sqrt();
                (n > 1e-3 && (x * fx + y * fy) / n >= USER_CONE.cos()).then(|| (x / n, y / n))
            })
            .unwrap_or((fx, fy));
        // The user faces g = (-tx, -ty); their right is (g.y, -g.x).
        let (rx, ry) = (-ty, tx);
        let mouse = post.objects[self.id].category == Category::Mouse;
        let (along_ok, across_ok, ideal) = if mouse {
            let half = 0.5 * (post.objects[self.ia].size.x + post.objects[self.id].size.x);
            (
                (-MOUSE_ASIDE, MOUSE_ASIDE),
                (half, half + MOUSE_GAP),
                (0.0, half + 0.08),
            )
        } else {
            (
                KEYBOARD_AHEAD,
                (-KEYBOARD_ASIDE, KEYBOARD_ASIDE),
                (0.5 * (KEYBOARD_AHEAD.0 + KEYBOARD_AHEAD.1), 0.0),
            )
        };
        let inside = |v: f32, r: (f32, f32)| (r.0..=r.1).contains(&v);
        post.objects[self.id]
            .placements
            .iter()
            .enumerate()
            .filter(|(_, p)| p.surface == at.surface && same_facing(p.yaw, at.yaw))
            .filter_map(|(o, p)| {
                let (dx, dy) = (p.position.x - ax, p.position.y - ay);
                let (along, mut across) = (dx * tx + dy * ty, dx * rx + dy * ry);
                // A mouse on the keyboard's left (a left-handed user's) only where no
                // place on its right is free: LEFT_SIDE added to the miss.
                let mut side = 0.0;
                if mouse && across < 0.0 {
                    (across, side) = (-across, LEFT_SIDE);
                }
                (inside(along, along_ok) && inside(across, across_ok)).then(|| {
                    let miss = (along - ideal.0).hypot(across - ideal.1) + side;
                    (o, miss, self.weights.get(o).copied().unwrap_or(0.0))
                })
            })
            .filter(|&(o, _, _)| {
                !self.taken.conflicts(post, self.id, o) && !post.conflicts(self.id, o, self.ia, b)
            })
            .min_by(|a, b| {
                a.1.total_cmp(&b.1)
                    .then(b.2.total_cmp(&a.2))
                    .then(a.0.cmp(&b.0))
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::humans::PoseSet;
    use crate::math::{Point3, Vector3};
    use crate::model::{HumanModel, ObjectSlot, SlotPlacement};

    /// A slot with candidates at these (x, y), yaw 0 (front +y), surface 1.
    fn slot(category: Category, size: [f32; 3], at: &[(f32, f32)]) -> ObjectSlot {
        ObjectSlot {
            category,
            size: Vector3::new(size[0], size[1], size[2]),
            given: false,
            placements: at
                .iter()
                .map(|&(x, y)| SlotPlacement {
                    position: Point3::new(x, y, 0.75),
                    yaw: 0.0,
                    surface: 1,
                })
                .collect(),
        }
    }

    fn placed(o: usize) -> Choice {
        Choice::Placed {
            placement: o,
            confidence: 0.5,
            pose: None,
        }
    }

    fn at(c: &Choice) -> usize {
        match c {
            Choice::Placed { placement, .. } => *placement,
            Choice::Unplaced(r) => panic!("unplaced: {r}"),
        }
    }

    #[test]
    fn the_keyboard_goes_in_front_of_the_monitor_and_the_mouse_to_its_right() {
        let (model, poses) = (HumanModel::prior(), PoseSet::default());
        // Monitor at the origin facing +y (its user at y = 0.6). Keyboard candidates:
        // far along the desk (chosen), behind the monitor, and 0.3 m in front.
        // Mouse candidates: far (chosen), on the user's left (+x: the user faces -y),
        // and on the right (x = -0.29: edge gap 0.29 - 0.225 - 0.03 = 0.035 m).
        let objects = vec![
            slot(Category::Monitor, [0.55, 0.20, 0.45], &[(0.0, 0.0)]),
            slot(
                Category::Keyboard,
                [0.45, 0.15, 0.03],
                &[(1.2, 0.3), (0.0, -0.3), (0.0, 0.3)],
            ),
            slot(
                Category::Mouse,
                [0.06, 0.11, 0.04],
                &[(1.5, 0.5), (0.29, 0.3), (-0.29, 0.3)],
            ),
        ];
        let post = ScenePosterior::new(&model, &poses, objects);
        let dists = vec![Distribution::default(); 3];
        let mut chosen = vec![placed(0), placed(0), placed(0)];
        keep_together(&post, 0, &dists, &mut chosen);
        assert_eq!((at(&chosen[1]), at(&chosen[2])), (2, 2), "{chosen:?}");
    }

    #[test]
    fn a_dependent_keeps_its_place_when_nothing_next_to_the_anchor_is_free() {
        let (model, poses) = (HumanModel::prior(), PoseSet::default());
        // The only keyboard place in front of the monitor overlaps the book there.
        let objects = vec![
            slot(Category::Monitor, [0.55, 0.20, 0.45], &[(0.0, 0.0)]),
            slot(
                Category::Keyboard,
                [0.45, 0.15, 0.03],
                &[(1.2, 0.3), (0.0, 0.3)],
            ),
            slot(Category::Book, [0.16, 0.24, 0.04], &[(0.0, 0.35)]),
        ];
        let post = ScenePosterior::new(&model, &poses, objects);
        let dists = vec![Distribution::default(); 3];
        let mut chosen = vec![placed(0), placed(0), placed(0)];
        keep_together(&post, 0, &dists, &mut chosen);
        assert_eq!(at(&chosen[1]), 0, "{chosen:?}");
        // Without the book it moves.
        let mut chosen = vec![placed(0), placed(0), Choice::Unplaced("none".into())];
        keep_together(&post, 0, &dists, &mut chosen);
        assert_eq!(at(&chosen[1]), 1, "{chosen:?}");
    }

    #[test]
    fn the_monitor_moves_back_to_make_room_for_the_keyboard() {
        let (model, poses) = (HumanModel::prior(), PoseSet::default());
        // Monitor chosen at y = 0; its only keyboard place in front (y = 0.3) is
        // taken by a book. Monitor candidates 0.2 m back (y = -0.2) and 0.8 m away;
        // from y = -0.2 the keyboard fits at y = 0.1 (0.3 m ahead).
        let objects = vec![
            slot(
                Category::Monitor,
                [0.55, 0.20, 0.45],
                &[(0.0, 0.0), (0.0, -0.2), (0.0, -0.8)],
            ),
            slot(
                Category::Keyboard,
                [0.45, 0.15, 0.03],
                &[(1.2, 0.3), (0.0, 0.1)],
            ),
            slot(Category::Book, [0.16, 0.24, 0.04], &[(0.0, 0.35)]),
        ];
        let post = ScenePosterior::new(&model, &poses, objects);
        let dists = vec![Distribution::default(); 3];
        let mut chosen = vec![placed(0), placed(0), placed(0)];
        keep_together(&post, 0, &dists, &mut chosen);
        assert_eq!((at(&chosen[0]), at(&chosen[1])), (1, 1), "{chosen:?}");
    }
}
