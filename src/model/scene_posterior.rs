//! One scene's posterior for the samplers (an [`crate::inference::Posterior`]):
//! objects with their candidate placements, the scene's candidate poses crossed with
//! the activities, and the model's Psi (Eq. 1) and P0 between them.

use super::HumanModel;
use crate::humans::{Activity, PoseSet, PoseType};
use crate::math::{Point3, Vector3};
use crate::objects::Category;
use crate::scene::{boxes_overlap_prepared, OrientedBox, PreparedBox, STACK_GAP};
use std::f64::consts::TAU;

/// A candidate placement of one object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlotPlacement {
    /// Bottom centre, canonical frame, metres.
    pub position: Point3,
    /// Yaw, radians.
    pub yaw: f32,
    /// Supporting surface index.
    pub surface: usize,
}

/// One object of the scene: given (one placement) or free (its candidates).
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectSlot {
    /// The category.
    pub category: Category,
    /// Box size (w, d, h), metres.
    pub size: Vector3,
    /// Given objects keep their single placement.
    pub given: bool,
    /// The candidates (exactly one when given).
    pub placements: Vec<SlotPlacement>,
}

/// A scene's posterior. Pose index `h` is candidate `h / 5` of the pose set doing
/// activity `Activity::ALL[h % 5]`; P0(h) = `type_prior[type]` / (candidates of that
/// type) / 5.
///
/// Everything the samplers ask for is precomputed by [`ScenePosterior::new`]: per
/// category of the objects and per pose a compact record (the designated joint, the
/// root, kappa times cos/sin of yaw_H + mu for both angle terms, and the type's row
/// of constants: normalising constants and both tables), per placement its
/// position, yaw's cos/sin and box. So `ln_psi` is one `ln`, one `sqrt`, one
/// division and a few multiplications, with no trigonometry (memory: about 100 bytes
/// per pose per distinct category). Do not edit `objects` after `new` (the precomputed copy would go
/// stale).
pub struct ScenePosterior<'a> {
    /// The model.
    pub model: &'a HumanModel,
    /// The scene's candidate poses.
    pub poses: &'a PoseSet,
    /// The objects.
    pub objects: Vec<ObjectSlot>,
    fast: Fast,
}

/// Per category: the terms of ln Psi that do not depend on the object or pose.
#[derive(Debug, Clone, Copy)]
struct CategoryConst {
    joint: usize,
    mu_d: f64,
    /// 1 / (2 sigma_d^2).
    w_d: f64,
    mu_h: f64,
    w_h: f64,
    kappa_r: f64,
    mu_r: f64,
    kappa_o: f64,
    mu_o: f64,
    /// Every normalising constant plus ln P(a | c) + ln P(a | type), by [type][a].
    table: [[f64; 5]; 6],
}

impl CategoryConst {
    fn new(model: &HumanModel, c: Category) -> Self {
        let t = model.theta(c);
        let half_ln_tau = 0.5 * TAU.ln();
        let (sd, sh) = (t.dist.sigma(), t.height.sigma());
        let norm = -sd.ln() - half_ln_tau + t.rel.ln_pdf(t.rel.mu()) - t.rel.kappa()
            + t.ori.ln_pdf(t.ori.mu())
            - t.ori.kappa()
            - sh.ln()
            - half_ln_tau;
        let mut table = [[0.0; 5]; 6];
        for kind in PoseType::ALL {
            for a in Activity::ALL {
                table[kind.index()][a.index()] =
                    norm + t.ln_activity(a) + model.ln_pose_activity(kind, a);
            }
        }
        CategoryConst {
            joint: t.joint.index(),
            mu_d: t.dist.mu(),
            w_d: 0.5 / (sd * sd),
            mu_h: t.height.mu(),
            w_h: 0.5 / (sh * sh),
            kappa_r: t.rel.kappa(),
            mu_r: t.rel.mu(),
            kappa_o: t.ori.kappa(),
            mu_o: t.ori.mu(),
            table,
        }
    }
}

/// One pose as one category sees it, compact so a sweep over the poses streams
/// through memory: the designated joint, the root, kappa (cos, sin) of yaw_H + mu
/// for both angle terms, and the constant row of its type.
#[derive(Debug, Clone, Copy)]
struct PoseCat {
    joint: [f64; 3],
    root: [f64; 2],
    rel: [f64; 2],
    ori: [f64; 2],
    table: [f64; 5],
}

/// Per candidate placement.
#[derive(Debug, Clone, Copy)]
struct PlacementConst {
    p: [f64; 3],
    cos_yaw: f64,
    sin_yaw: f64,
    bx: OrientedBox,
    /// `bx` ready for the conflict tests.
    prepared: PreparedBox,
    lo: [f32; 3],
    hi: [f32; 3],
}

/// Per category of the scene's objects.
#[derive(Debug, Clone)]
struct CategorySlot {
    mu_d: f64,
    w_d: f64,
    mu_h: f64,
    w_h: f64,
    poses: Vec<PoseCat>,
}

#[derive(Debug, Clone)]
struct Fast {
    /// ln P0 per geometric candidate.
    ln_p0: Vec<f64>,
    /// One per distinct category among the objects.
    slots: Vec<CategorySlot>,
    /// Per object: its category's slot and its placements.
    objects: Vec<(usize, Vec<PlacementConst>)>,
}

impl Fast {
    fn new(model: &HumanModel, poses: &PoseSet, objects: &[ObjectSlot]) -> Fast {
        let counts = poses.type_counts();
        let f64v = |p: &Point3| [p.x as f64, p.y as f64, p.z as f64];
        let ln_p0 = poses
            .candidates
            .iter()
            .map(|c| {
                let k = c.kind.index();
                (model.type_prior[k] / counts[k] as f64 / 5.0).ln()
            })
            .collect();
        let mut slot_of = [usize::MAX; 19];
        let mut slots = Vec::new();
        for o in objects {
            let c = o.category.index();
            if slot_of[c] != usize::MAX {
                continue;
            }
            slot_of[c] = slots.len();
            let cc = CategoryConst::new(model, o.category);
            let pose_cats = poses
                .candidates
                .iter()
                .map(|p| {
                    let yaw = p.yaw as f64;
                    let (sr, cr) = (yaw + cc.mu_r).sin_cos();
                    let (so, co) = (yaw + cc.mu_o).sin_cos();
                    PoseCat {
                        joint: f64v(&p.skeleton.joints[cc.joint]),
                        root: [p.root.x as f64, p.root.y as f64],
                        rel: [cc.kappa_r * cr, cc.kappa_r * sr],
                        ori: [cc.kappa_o * co, cc.kappa_o * so],
                        table: cc.table[p.kind.index()],
                    }
                })
                .collect();
            slots.push(CategorySlot {
                mu_d: cc.mu_d,
                w_d: cc.w_d,
                mu_h: cc.mu_h,
                w_h: cc.w_h,
                poses: pose_cats,
            });
        }
        let objects = objects
            .iter()
            .map(|o| {
                let pl = o
                    .placements
                    .iter()
                    .map(|s| {
                        let bx = OrientedBox::new(s.position, s.yaw, o.size);
                        let (lo, hi) = bx.aabb();
                        let yaw = s.yaw as f64;
                        PlacementConst {
                            p: f64v(&s.position),
                            cos_yaw: yaw.cos(),
                            sin_yaw: yaw.sin(),
                            bx,
                            prepared: PreparedBox::new(&bx),
                            lo: [lo.x, lo.y, lo.z],
                            hi: [hi.x, hi.y, hi.z],
                        }
                    })
                    .collect();
                (slot_of[o.category.index()], pl)
            })
            .collect();
        Fast {
            ln_p0,
            slots,
            objects,
        }
    }
}

impl<'a> ScenePosterior<'a> {
    /// Builds it (precomputes what it needs).
    pub fn new(model: &'a HumanModel, poses: &'a PoseSet, objects: Vec<ObjectSlot>) -> Self {
        let fast = Fast::new(model, poses, &objects);
        ScenePosterior {
            model,
            poses,
            objects,
            fast,
        }
    }

    /// The box of object `i` at placement `a`.
    pub fn placement_box(&self, i: usize, a: usize) -> OrientedBox {
        self.fast.objects[i].1[a].bx
    }

    /// The geometric candidate and the activity of pose index `h`.
    pub fn pose_of(&self, h: usize) -> (usize, Activity) {
        (h / 5, Activity::ALL[h % 5])
    }
}

/// The four density terms of Eq. 1 without their constants (those are in the
/// pose's `table`): -ln d - (ln d - mu_d)^2 / (2 sigma_d^2) - (dz - mu_h)^2 /
/// (2 sigma_h^2) + kappa_r cos(rel - mu_r) + kappa_o cos(ori - mu_o).
#[inline(always)]
fn geometric(cs: &CategorySlot, ps: &PoseCat, pl: &PlacementConst) -> f64 {
    let j = &ps.joint;
    let (dx, dy, dz) = (pl.p[0] - j[0], pl.p[1] - j[1], pl.p[2] - j[2]);
    let d2 = dx * dx + dy * dy + dz * dz;
    if d2.is_nan() || d2 <= 0.0 {
        return f64::NEG_INFINITY;
    }
    let ld = 0.5 * d2.ln();
    let zd = ld - cs.mu_d;
    let zh = dz - cs.mu_h;
    let (rx, ry) = (pl.p[0] - ps.root[0], pl.p[1] - ps.root[1]);
    let r2 = rx * rx + ry * ry;
    let k_rel = if r2 > 0.0 {
        (ry * ps.rel[0] - rx * ps.rel[1]) / r2.sqrt()
    } else {
        ps.rel[0]
    };
    let k_ori = pl.cos_yaw * ps.ori[0] + pl.sin_yaw * ps.ori[1];
    -ld - zd * zd * cs.w_d - zh * zh * cs.w_h + k_rel + k_ori
}

impl crate::inference::Posterior for ScenePosterior<'_> {
    fn n_objects(&self) -> usize {
        self.objects.len()
    }
    fn is_given(&self, i: usize) -> bool {
        self.objects[i].given
    }
    fn n_placements(&self, i: usize) -> usize {
        self.objects[i].placements.len()
    }
    fn n_poses(&self) -> usize {
        self.poses.candidates.len() * 5
    }
    /// P0 of the plan: sums to 1 over every pose index when every type has a
    /// candidate (a type without candidates takes its prior mass with it).
    #[inline]
    fn ln_p0(&self, pose: usize) -> f64 {
        self.fast.ln_p0[pose / 5]
    }

    /// Equals [`HumanModel::ln_psi`] (to rounding), without trigonometry: the von
    /// Mises terms use cos(rel - mu_r) = u_y cos(yaw_H + mu_r) - u_x sin(yaw_H + mu_r)
    /// with u the unit horizontal direction from the root to the object, the
    /// cos/sin (times kappa) precomputed per category and pose.
    #[inline]
    fn ln_psi(&self, i: usize, placement: usize, pose: usize) -> f64 {
        let g = pose / 5;
        let (slot, pls) = &self.fast.objects[i];
        let cs = &self.fast.slots[*slot];
        let ps = &cs.poses[g];
        geometric(cs, ps, &pls[placement]) + ps.table[pose - 5 * g]
    }

    /// The whole row at once: the geometry once per skeleton, shared by its five
    /// activities.
    fn ln_psi_row(&self, i: usize, placement: usize, out: &mut [f64]) {
        let (slot, pls) = &self.fast.objects[i];
        let cs = &self.fast.slots[*slot];
        let pl = &pls[placement];
        for (ps, row) in cs.poses.iter().zip(out.chunks_exact_mut(5)) {
            let geo = geometric(cs, ps, pl);
            for (v, t) in row.iter_mut().zip(&ps.table) {
                *v = geo + t;
            }
        }
    }

    /// Overlap of the two boxes with positive volume, after an AABB pre-test; an
    /// object never conflicts with itself.
    #[inline]
    fn conflicts(&self, i: usize, a: usize, j: usize, b: usize) -> bool {
        if i == j {
            return false;
        }
        let p = &self.fast.objects[i].1[a];
        let q = &self.fast.objects[j].1[b];
        for k in 0..2 {
            if p.hi[k] <= q.lo[k] || q.hi[k] <= p.lo[k] {
                return false;
            }
        }
        if p.hi[2] + STACK_GAP <= q.lo[2] || q.hi[2] + STACK_GAP <= p.lo[2] {
            return false;
        }
        boxes_overlap_prepared(&p.prepared, &q.prepared)
    }

    /// The box's axis-aligned bounds in x and y (two boxes that overlap overlap
    /// there), metres.
    #[inline]
    fn footprint(&self, i: usize, a: usize) -> Option<[f32; 4]> {
        let p = &self.fast.objects[i].1[a];
        Some([p.lo[0], p.lo[1], p.hi[0], p.hi[1]])
    }
}
