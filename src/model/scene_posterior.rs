//! One scene's posterior for the samplers (an [`crate::inference::Posterior`]):
//! objects with their candidate placements, the scene's candidate poses crossed with
//! the activities, and the model's Psi (Eq. 1) and P0 between them.

use super::HumanModel;
use crate::humans::{Activity, PoseSet, PoseType};
use crate::math::{Point3, Vector3};
use crate::objects::Category;
use crate::scene::{boxes_overlap, OrientedBox};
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
/// activity `Activity::ALL[h % 5]`; P0(h) = type_prior[type] / (candidates of that
/// type) / 5.
///
/// Everything the samplers ask for is precomputed by [`ScenePosterior::new`]: per
/// category the constant parts of ln Psi (normalising constants, both tables), per
/// pose its joints, root and yaw's cos/sin, per placement its position, yaw's cos/sin
/// and box. So `ln_psi` is one `ln`, one `sqrt` and a few multiplications, with no
/// trigonometry. Do not edit `objects` after `new` (the precomputed copy would go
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
    cos_r: f64,
    sin_r: f64,
    kappa_o: f64,
    cos_o: f64,
    sin_o: f64,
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
            cos_r: t.rel.mu().cos(),
            sin_r: t.rel.mu().sin(),
            kappa_o: t.ori.kappa(),
            cos_o: t.ori.mu().cos(),
            sin_o: t.ori.mu().sin(),
            table,
        }
    }
}

/// Per pose candidate.
#[derive(Debug, Clone, Copy)]
struct PoseConst {
    joints: [[f64; 3]; 15],
    root: [f64; 2],
    cos_yaw: f64,
    sin_yaw: f64,
    kind: usize,
    ln_p0: f64,
}

/// Per candidate placement.
#[derive(Debug, Clone, Copy)]
struct PlacementConst {
    p: [f64; 3],
    cos_yaw: f64,
    sin_yaw: f64,
    bx: OrientedBox,
    lo: [f32; 3],
    hi: [f32; 3],
}

#[derive(Debug, Clone)]
struct Fast {
    categories: Vec<CategoryConst>,
    poses: Vec<PoseConst>,
    /// Per object: its category's index in `categories` and its placements.
    objects: Vec<(usize, Vec<PlacementConst>)>,
}

impl Fast {
    fn new(model: &HumanModel, poses: &PoseSet, objects: &[ObjectSlot]) -> Fast {
        let counts = poses.type_counts();
        let f64v = |p: &Point3| [p.x as f64, p.y as f64, p.z as f64];
        let pose_consts = poses
            .candidates
            .iter()
            .map(|c| {
                let k = c.kind.index();
                let yaw = c.yaw as f64;
                PoseConst {
                    joints: c.skeleton.joints.map(|j| f64v(&j)),
                    root: [c.root.x as f64, c.root.y as f64],
                    cos_yaw: yaw.cos(),
                    sin_yaw: yaw.sin(),
                    kind: k,
                    ln_p0: (model.type_prior[k] / counts[k] as f64 / 5.0).ln(),
                }
            })
            .collect();
        let categories = Category::ALL
            .iter()
            .map(|&c| CategoryConst::new(model, c))
            .collect();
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
                            lo: [lo.x, lo.y, lo.z],
                            hi: [hi.x, hi.y, hi.z],
                        }
                    })
                    .collect();
                (o.category.index(), pl)
            })
            .collect();
        Fast {
            categories,
            poses: pose_consts,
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
        self.fast.poses[pose / 5].ln_p0
    }

    /// Equals [`HumanModel::ln_psi`] (to rounding), without trigonometry: the von
    /// Mises terms use cos(rel - mu_r) = u_y cos(yaw_H + mu_r) - u_x sin(yaw_H + mu_r)
    /// with u the unit horizontal direction from the root to the object.
    #[inline]
    fn ln_psi(&self, i: usize, placement: usize, pose: usize) -> f64 {
        let g = pose / 5;
        let a = pose - 5 * g;
        let (c, pls) = &self.fast.objects[i];
        let cc = &self.fast.categories[*c];
        let pl = &pls[placement];
        let ps = &self.fast.poses[g];
        let j = &ps.joints[cc.joint];
        let (dx, dy, dz) = (pl.p[0] - j[0], pl.p[1] - j[1], pl.p[2] - j[2]);
        let d2 = dx * dx + dy * dy + dz * dz;
        if d2.is_nan() || d2 <= 0.0 {
            return f64::NEG_INFINITY;
        }
        let ld = 0.5 * d2.ln();
        let zd = ld - cc.mu_d;
        let zh = dz - cc.mu_h;
        let (rx, ry) = (pl.p[0] - ps.root[0], pl.p[1] - ps.root[1]);
        let r2 = rx * rx + ry * ry;
        let (ux, uy) = if r2 > 0.0 {
            let inv = 1.0 / r2.sqrt();
            (rx * inv, ry * inv)
        } else {
            (0.0, 1.0)
        };
        // Angles of yaw_H + mu by the addition formulas.
        let (ch, sh) = (ps.cos_yaw, ps.sin_yaw);
        let (c_r, s_r) = (ch * cc.cos_r - sh * cc.sin_r, sh * cc.cos_r + ch * cc.sin_r);
        let (c_o, s_o) = (ch * cc.cos_o - sh * cc.sin_o, sh * cc.cos_o + ch * cc.sin_o);
        let cos_rel = uy * c_r - ux * s_r;
        let cos_ori = pl.cos_yaw * c_o + pl.sin_yaw * s_o;
        -ld - zd * zd * cc.w_d - zh * zh * cc.w_h
            + cc.kappa_r * cos_rel
            + cc.kappa_o * cos_ori
            + cc.table[ps.kind][a]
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
        for k in 0..3 {
            if p.hi[k] <= q.lo[k] || q.hi[k] <= p.lo[k] {
                return false;
            }
        }
        boxes_overlap(&p.bx, &q.bx)
    }
}
