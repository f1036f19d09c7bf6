"""Arrays in, the GIL released, read() shapes, inspect (committed clouds only)."""

import threading

import numpy as np
import place_cloud
from conftest import REPO, run_cli
import json

SMALL = REPO / "clouds" / "office_small.ply"


def test_read_and_arrays_give_the_file_arrangement():
    s = place_cloud.read(SMALL)
    assert s["points"].ndim == 2 and s["points"].shape[1] == 3
    assert s["organised"] is None and s["format"] == "ply"
    a = place_cloud.arrange(SMALL, objects="laptop,mouse", seed=2)
    # float32, float64, a strided view; objects as a list.
    variants = (s["points"], s["points"].astype(np.float64), np.hstack([s["points"], s["points"]])[:, :3])
    for k, pts in enumerate(variants):
        objects = ["laptop", "mouse"] if k == 2 else "laptop,mouse"
        b = place_cloud.arrange(pts, s["colors"], objects=objects, seed=2)
        for x, y in zip(a["objects"], b["objects"]):
            assert x["placed"] == y["placed"]
            if x["placed"]:
                np.testing.assert_array_equal(x["position"], y["position"])
                assert x["yaw"] == y["yaw"]


def test_the_gil_is_released():
    pts = place_cloud.read(SMALL)["points"]
    ticks = 0
    done = threading.Event()

    def work():
        place_cloud.arrange(pts, objects="laptop,mouse,book", seed=0)
        done.set()

    t = threading.Thread(target=work)
    t.start()
    while not done.is_set():
        ticks += 1
    t.join()
    # With the GIL held for the whole call the main thread would barely run.
    assert ticks > 100_000, ticks


def test_inspect_matches_the_cli():
    code, out, err = run_cli("inspect", SMALL, "--objects", "laptop,book:2", "--json")
    assert code == 0, err
    cli = json.loads(out)
    r = place_cloud.inspect(str(SMALL), objects="laptop,book:2")
    for k in ("seed", "frame", "warnings"):
        assert r[k] == cli[k] if not isinstance(r[k], dict) else True
    assert [c["total"] for c in r["candidates"]] == [c["total"] for c in cli["candidates"]]
    assert len(r["surfaces"]) == len(cli["surfaces"])
    np.testing.assert_allclose(r["canonical_from_sensor"].ravel(), cli["canonical_from_sensor"])
