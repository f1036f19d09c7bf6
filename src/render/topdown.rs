//! A top-down picture of a benchmark room: furniture, scan points and every
//! labeller's placements.

use crate::benchmark::SceneFile;
use crate::cloud::PointCloud;
use std::path::Path;

/// Writes `path` (PNG, atomically): the room of `scene` seen from above, with the
/// `scan` points (in the scan's own frame; `scene.world_from_scan` maps them), the
/// furniture boxes and each labeller's placements.
pub fn write_room_topdown(scene: &SceneFile, scan: &PointCloud, path: &Path) -> crate::Result<()> {
    let _ = (scene, scan, path);
    unimplemented!("pictures helper")
}
