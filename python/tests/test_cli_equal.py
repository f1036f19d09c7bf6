"""place_cloud.arrange gives the CLI's arrangement.json for the same seed."""

import numpy as np
import place_cloud
from conftest import OBJECTS


def plain(v):
    """A report with numpy arrays as nested lists, as json.loads gives it."""
    if isinstance(v, dict):
        return {k: plain(x) for k, x in v.items()}
    if isinstance(v, list):
        return [plain(x) for x in v]
    if isinstance(v, np.ndarray):  # 4x4 matrices are 16 numbers in the JSON
        return v.ravel().tolist() if v.shape == (4, 4) else v.tolist()
    return v


def without(report, *paths):
    out = plain(report)
    for path in paths:
        d = out
        *head, last = path.split(".")
        for k in head:
            d = d[k]
        del d[last]
    return out


def test_a_path_gives_the_cli_arrangement_exactly(office1, office1_cli):
    r = place_cloud.arrange(str(office1), objects=OBJECTS, seed=3)
    assert without(r, "timings_ms") == without(office1_cli, "timings_ms")
    # Dicts keep the JSON's key order (timings_ms is in stage order).
    assert list(r["timings_ms"]) == list(office1_cli["timings_ms"])
    assert list(r) == list(office1_cli)
    placed = [o for o in office1_cli["objects"] if o["placed"]]
    assert len(placed) >= 4, office1_cli["objects"]


def test_read_arrays_give_the_cli_arrangement(office1, office1_cli):
    s = place_cloud.read(office1)
    assert s["organised"] == (480, 640)
    assert s["points"].shape == (480 * 640, 3) and s["points"].dtype == np.float32
    assert s["colors"].dtype == np.uint8
    r = place_cloud.arrange(
        s["points"], s["colors"], objects=OBJECTS, seed=3,
        organised=s["organised"], single_view=s["sensor_origin"],
    )
    # Arrays are a cloud in memory: only its name and format differ from the file.
    assert r["scan"]["format"] == "memory" and r["scan"]["path"] == ""
    ignore = ("timings_ms", "scan.path", "scan.format")
    assert without(r, *ignore) == without(office1_cli, *ignore)


def test_report_arrays_have_documented_shapes(office1_cli, office1):
    r = place_cloud.arrange(str(office1), objects="mouse", seed=3)
    assert r["canonical_from_sensor"].shape == (4, 4)
    assert r["scan"]["image"].dtype == np.int64
    o = r["objects"][0]
    assert o["placed"], o
    assert o["position"].shape == (3,) and o["pose_sensor"].shape == (4, 4)
    assert r["poses"][0]["joints"].shape == (15, 3)
    assert r["surfaces"][0]["polygon"].shape[1] == 2
    # pose_sensor = inverse(canonical_from_sensor) * T(position) * Rz(yaw); position
    # and yaw are rounded to 1e-4 in the report, so 5e-4 m.
    c, yaw = r["canonical_from_sensor"], o["yaw"]
    local = np.eye(4)
    local[:3, 3] = o["position"]
    local[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
    np.testing.assert_allclose(np.linalg.inv(c) @ local, o["pose_sensor"], atol=5e-4)
