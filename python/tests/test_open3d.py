"""An Open3D round trip: office1 read by Open3D, arranged, each placed box checked
against the scan with Open3D's OrientedBoundingBox."""

import numpy as np
import pytest
import place_cloud
from conftest import OBJECTS

o3d = pytest.importorskip("open3d")

# A box stands on its surface: scan points up to this far above its bottom face are
# the surface itself (sensor noise), metres.
SURFACE_MARGIN = 0.02
# Points of the scan allowed inside a placed box (above the margin): "almost none".
MAX_INSIDE = 10


def box(obj):
    """The object's box in the scan's coordinates, lifted SURFACE_MARGIN off its
    surface: pose_sensor maps the box frame (bottom centre, z up) to the scan."""
    m = obj["pose_sensor"]
    w, d, h = obj["size"]
    centre = m @ np.array([0.0, 0.0, (h + SURFACE_MARGIN) / 2, 1.0])
    return o3d.geometry.OrientedBoundingBox(centre[:3], m[:3, :3], [w, d, h - SURFACE_MARGIN])


def test_open3d_cloud_arranges_and_boxes_hold_no_points(office1, office1_cli):
    pcd = o3d.io.read_point_cloud(str(office1), remove_nan_points=False)
    points = np.asarray(pcd.points)  # float64 (N, 3), NaN where no depth
    colors = np.asarray(pcd.colors)  # float64 (N, 3), 0-1
    assert points.shape == (480 * 640, 3) and points.dtype == np.float64
    r = place_cloud.arrange(points, colors, objects=OBJECTS, seed=3, organised=(480, 640),
                            single_view=(0.0, 0.0, 0.0))
    # The same arrangement as the CLI's: Open3D's float64 copy of the float32 file
    # and its 0-1 colours lose nothing.
    for a, b in zip(r["objects"], office1_cli["objects"]):
        assert a["placed"] == b["placed"] and a.get("surface") == b.get("surface")
        if a["placed"]:
            np.testing.assert_allclose(a["position"], b["position"], atol=1e-9)
    placed = [o for o in r["objects"] if o["placed"]]
    assert len(placed) >= 4

    scan = pcd.remove_non_finite_points()
    assert len(scan.points) == r["scan"]["points"]
    for o in placed:
        inside = box(o).get_point_indices_within_bounding_box(scan.points)
        assert len(inside) <= MAX_INSIDE, (o["category"], o["instance"], len(inside))
        # The same box, not lifted, does touch its surface: the check is not vacuous.
        w, d, h = o["size"]
        m = o["pose_sensor"]
        low = o3d.geometry.OrientedBoundingBox(
            (m @ np.array([0.0, 0.0, 0.0, 1.0]))[:3], m[:3, :3], [w, d, 2 * SURFACE_MARGIN])
        assert len(low.get_point_indices_within_bounding_box(scan.points)) > 0, o["category"]


def test_unorganised_open3d_cloud_is_accepted(office1):
    pcd = o3d.io.read_point_cloud(str(office1))  # NaN rows removed, no layout
    pcd = pcd.remove_non_finite_points()
    r = place_cloud.arrange(np.asarray(pcd.points), np.asarray(pcd.colors, dtype=np.float32),
                            objects="mouse,book", seed=1, single_view=(0, 0, 0))
    assert r["scan"]["organised"] is False
    assert r["scan"]["points"] == len(pcd.points) and r["scan"]["invalid_dropped"] == 0
    assert len(r["surfaces"]) >= 3
