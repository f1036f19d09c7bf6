"""Bad input raises ValueError with the CLI's message."""

import numpy as np
import pytest
import place_cloud
from conftest import REPO, cli_message, run_cli

SMALL = REPO / "clouds" / "office_small.ply"


def nan_ply(path, n):
    path.write_text(
        "ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\n"
        "property float z\nend_header\n" % n + "nan nan nan\n" * n)


def test_nan_only_points_match_the_cli(tmp_path):
    ply = tmp_path / "nan.ply"
    nan_ply(ply, 10)
    code, _, err = run_cli(ply, "--objects", "mouse")
    assert code == 2
    with pytest.raises(ValueError) as e:
        place_cloud.arrange(np.full((10, 3), np.nan), objects="mouse")
    # The same message, naming the argument instead of the file.
    assert str(e.value) == cli_message(err).replace(str(ply), "points")
    assert str(e.value) == "points: no valid points: all 10 declared points have NaN/inf coordinates"
    with pytest.raises(ValueError, match="no valid points"):
        place_cloud.arrange(str(ply), objects="mouse")
    with pytest.raises(ValueError, match="no valid points"):
        place_cloud.inspect(np.full((4, 3), np.inf, dtype=np.float32))


@pytest.mark.parametrize("shape", [(10, 2), (10,), (2, 5, 3)])
def test_wrong_shape(shape):
    with pytest.raises(ValueError, match=r"^points: expected"):
        place_cloud.arrange(np.zeros(shape), objects="mouse")


def test_wrong_dtype_and_colours():
    pts = np.random.default_rng(0).random((20, 3))
    with pytest.raises(ValueError, match="points: expected a 2-D numpy array of float64 or float32"):
        place_cloud.arrange(pts.astype(np.int32), objects="mouse")
    with pytest.raises(ValueError, match="colors: 19 rows for 20 points"):
        place_cloud.arrange(pts, np.zeros((19, 3)), objects="mouse")
    with pytest.raises(ValueError, match=r"organised=\(4, 4\)"):
        place_cloud.arrange(pts, objects="mouse", organised=(4, 4))


def test_unknown_category_matches_the_cli():
    code, _, err = run_cli(SMALL, "--objects", "laptop,spaceship")
    assert code == 2
    with pytest.raises(ValueError) as e:
        place_cloud.arrange(str(SMALL), objects="laptop,spaceship")
    assert str(e.value) == cli_message(err)
    assert "spaceship" in str(e.value)


def test_unknown_method_and_missing_file():
    with pytest.raises(ValueError, match="unknown method 'nope'; known methods: "):
        place_cloud.arrange(str(SMALL), objects="mouse", method="nope")
    with pytest.raises(ValueError, match="learns from labelled rooms"):
        place_cloud.arrange(str(SMALL), objects="mouse", method="obj")
    with pytest.raises(OSError, match="no_such.ply"):
        place_cloud.read(REPO / "no_such.ply")
