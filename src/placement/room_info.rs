//! Per-room facts the baselines derive from a [`RoomContext`] (room frame, open-space
//! fields), computed once per room and shared through a small process-wide cache, so
//! the thousands of placement tasks of an evaluation do not recompute them.

use super::open_space::OpenField;
use super::room_frame::RoomFrame;
use super::RoomContext;
use crate::humans::{find_pose_candidates, PoseSet, PoseSettings};
use std::sync::{Arc, Mutex};

/// Derived facts of one room.
#[derive(Debug)]
pub struct RoomInfo {
    /// Axes and extent.
    pub frame: RoomFrame,
    /// One open-space field per surface, in the scene's surface order.
    pub open: Vec<OpenField>,
    /// Candidate human poses with the default settings, computed on first use.
    poses: std::sync::OnceLock<PoseSet>,
}

impl RoomInfo {
    /// Computes the facts of `room` (no cache).
    pub fn compute(room: &RoomContext) -> RoomInfo {
        let scene = &room.scene;
        RoomInfo {
            frame: RoomFrame::of(scene),
            open: scene
                .surfaces
                .iter()
                .map(|s| OpenField::new(s, &scene.voxels))
                .collect(),
            poses: std::sync::OnceLock::new(),
        }
    }

    /// The room's candidate human poses (SPEC 3.7) with the default
    /// [`PoseSettings`], computed once; `room` must be the room these facts are of.
    pub fn poses(&self, room: &RoomContext) -> &PoseSet {
        self.poses
            .get_or_init(|| find_pose_candidates(&room.scene, &PoseSettings::default()))
    }

    /// The facts of `room`, from the cache when this room was seen before. Rooms are
    /// told apart by name and a fingerprint of their scene; the content is the same
    /// either way (deterministic), only the time differs.
    pub fn of(room: &RoomContext) -> Arc<RoomInfo> {
        let key = RoomKey::of(room);
        if let Some(hit) = cache()
            .lock()
            .ok()
            .and_then(|c| c.iter().find(|(k, _)| *k == key).map(|(_, v)| v.clone()))
        {
            return hit;
        }
        let info = Arc::new(RoomInfo::compute(room));
        if let Ok(mut c) = cache().lock() {
            if !c.iter().any(|(k, _)| *k == key) {
                if c.len() >= CACHE_ROOMS {
                    c.remove(0);
                }
                c.push((key, info.clone()));
            }
        }
        info
    }

    /// The open field of surface `id`.
    pub fn field(&self, id: usize) -> Option<&OpenField> {
        self.open
            .get(id)
            .filter(|f| f.surface == id)
            .or_else(|| self.open.iter().find(|f| f.surface == id))
    }
}

/// Rooms kept in the cache (oldest dropped first).
const CACHE_ROOMS: usize = 64;

type Cache = Mutex<Vec<(RoomKey, Arc<RoomInfo>)>>;

fn cache() -> &'static Cache {
    static CACHE: std::sync::OnceLock<Cache> = std::sync::OnceLock::new();
    CACHE.get_or_init(|| Mutex::new(Vec::new()))
}

/// A room's identity: name plus a fingerprint of its scene.
#[derive(Debug, Clone, PartialEq, Eq)]
struct RoomKey {
    name: String,
    points: usize,
    surfaces: usize,
    voxels: [usize; 3],
    bits: Vec<u32>,
}

impl RoomKey {
    fn of(room: &RoomContext) -> RoomKey {
        let s = &room.scene;
        let pts = &s.cloud.points;
        let mut bits = Vec::new();
        for k in 0..8 {
            if let Some(p) = pts.get(k * pts.len() / 8) {
                bits.extend([p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]);
            }
        }
        for surf in &s.surfaces {
            bits.extend([surf.height.to_bits(), surf.area.to_bits()]);
        }
        bits.push(s.voxels.origin.x.to_bits());
        bits.push(s.voxels.origin.y.to_bits());
        RoomKey {
            name: room.name.clone(),
            points: pts.len(),
            surfaces: s.surfaces.len(),
            voxels: s.voxels.dims,
            bits,
        }
    }
}
