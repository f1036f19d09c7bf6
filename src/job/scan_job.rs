//! One scan through the main job: prepared once ([`super::prepare_scan`]), then its
//! objects placed and explained with a fitted method ([`PreparedScan::arrange`]).

use super::{FittedMethod, PreparedScan};
use crate::placement::{Arrangement, Explanation};
use crate::placement::{Outcome, PlacementTask};
use crate::report::{
    p3, pose_sensor, r4, ArrangementReport, HumanJson, ObjectJson, PoseJson, ScanJson, SceneFields,
    Timings, ARRANGEMENT_FORMAT,
};
use crate::Result;

/// One method's result on a prepared scan.
#[derive(Debug, Clone)]
pub struct JobResult {
    /// The placements, their explanations and distributions.
    pub arrangement: Arrangement,
    /// arrangement.json's content (SPEC 6).
    pub report: ArrangementReport,
}

impl PreparedScan {
    /// The placement task: the room, the given objects, the request.
    pub fn task(&self) -> PlacementTask<'_> {
        PlacementTask {
            room: &self.room,
            given: &self.given,
            request: &self.request,
        }
    }

    /// Places and explains the objects with `method` on the run `Stream::root(seed)
    /// .child("arrange", 0)`; `model_name` is recorded in the report.
    pub fn arrange(&self, method: &FittedMethod, seed: u64, model_name: &str) -> Result<JobResult> {
        let run = crate::rng::Stream::root(seed).child("arrange", 0);
        let arrangement = method.arrange(&self.task(), run)?;
        let mut timings = self.timings.clone();
        for (name, t) in &arrangement.timings_ms {
            timings.push(name, *t);
        }
        let report = self.report(
            method.method().name(),
            seed,
            model_name,
            &arrangement,
            timings,
        );
        Ok(JobResult {
            arrangement,
            report,
        })
    }

    fn report(
        &self,
        method: &str,
        seed: u64,
        model_name: &str,
        arr: &Arrangement,
        timings: Timings,
    ) -> ArrangementReport {
        let scene = &self.room.scene;
        let c_from_s = &scene.frame.canonical_from_sensor;
        let names: Vec<Option<String>> = self
            .request
            .iter()
            .flat_map(|r| std::iter::repeat_n(r.name.clone(), r.count))
            .collect();
        let objects = arr
            .placements
            .iter()
            .zip(&arr.explanations)
            .zip(&self.sizes)
            .enumerate()
            .map(|(k, ((p, e), size))| {
                let size = [size.x, size.y, size.z].map(|v| r4(v as f64));
                let mut o = ObjectJson {
                    category: p.category.name().into(),
                    name: names.get(k).cloned().flatten(),
                    instance: p.instance,
                    placed: false,
                    position: None,
                    yaw: None,
                    size,
                    pose_sensor: None,
                    surface: None,
                    confidence: None,
                    sample_share: None,
                    plausibility: None,
                    human: None,
                    reason: None,
                };
                match &p.outcome {
                    Outcome::Placed {
                        position,
                        yaw,
                        surface,
                        confidence,
                    } => {
                        o.placed = true;
                        o.position = Some(p3(position));
                        o.yaw = Some(r4(*yaw as f64));
                        o.pose_sensor = Some(pose_sensor(c_from_s, position, *yaw));
                        o.surface = Some(*surface);
                        o.confidence = Some(r4(*confidence as f64));
                        o.sample_share = o.confidence;
                        o.plausibility = arr
                            .plausibility
                            .get(k)
                            .copied()
                            .flatten()
                            .map(|v| r4(v as f64));
                        o.human = e.as_ref().map(human_json);
                    }
                    Outcome::Unplaced { reason } => o.reason = Some(reason.clone()),
                }
                o
            })
            .collect();
        let total: u64 = arr.poses.iter().map(|p| p.count).sum::<u64>().max(1);
        let poses = arr
            .poses
            .iter()
            .map(|u| PoseJson {
                human: HumanJson {
                    kind: u.pose.kind.name().into(),
                    activity: u.activity.name().into(),
                    root: p3(&u.pose.root),
                    yaw: r4(u.pose.yaw as f64),
                    share: None,
                },
                usage: r4(u.count as f64 / total as f64),
                joints: u.pose.skeleton.joints.iter().map(p3).collect(),
            })
            .collect();
        ArrangementReport {
            format: ARRANGEMENT_FORMAT.into(),
            conventions: Default::default(),
            scan: ScanJson::of(&self.raw, scene, self.units_scale),
            method: method.into(),
            seed,
            model: model_name.into(),
            scene: SceneFields::of(scene),
            objects,
            poses,
            pose_candidates: arr.pose_candidates,
            warnings: scene
                .frame
                .warnings
                .iter()
                .chain(&arr.warnings)
                .cloned()
                .collect(),
            timings_ms: timings,
        }
    }
}

fn human_json(e: &Explanation) -> HumanJson {
    HumanJson {
        kind: e.kind.name().into(),
        activity: e.activity.name().into(),
        root: p3(&e.root),
        yaw: r4(e.yaw as f64),
        share: Some(r4(e.share as f64)),
    }
}
