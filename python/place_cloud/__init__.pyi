"""place-cloud in Python: where objects go in a real RGB-D scan, facing which way,
and which imagined person explains it (Jiang, Lim & Saxena, ICML 2012).

Reports are the CLI's JSON (arrangement.json, inspect.json) as dicts. In them every
non-empty array of numbers is a numpy array: float64, or int64 when the field is an
integer (``scan.image``); 3-vectors (``position``, ``root``, ``normal_sensor``)
have shape (3,), ``joints`` (15, 3), ``polygon`` (K, 2), and the row-major 4x4
matrices ``canonical_from_sensor`` and ``pose_sensor`` (4, 4). Other arrays are
lists. Positions are metres; ``position``, ``root``, ``joints`` and ``polygon`` are
in the canonical frame (z up, floor z = 0), ``pose_sensor`` maps an object's box
frame (bottom centre, +y its front) to the scan's coordinates.

Errors: ``ValueError`` for bad input (the CLI's exit 2), ``OSError`` for a file the
OS refused, ``RuntimeError`` otherwise; the message is the CLI's.
"""

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

#: A scan: an (N, 3) float64 or float32 array of points in metres (sensor frame,
#: e.g. ``np.asarray(o3d_cloud.points)``; NaN/inf rows are dropped and counted), or
#: a .ply / .pcd path read exactly as the CLI reads it.
Points = Union[npt.NDArray[np.float64], npt.NDArray[np.float32], str, "os.PathLike[str]"]
#: (N, 3) colours: float64 or float32 in 0-1 (Open3D), or uint8.
Colors = Union[npt.NDArray[np.float64], npt.NDArray[np.float32], npt.NDArray[np.uint8]]
#: ``"laptop,mouse,book:3"``, ``"@FILE"`` or a list such as ``["laptop", "book:3"]``.
Objects = Union[str, Sequence[str]]
#: Up in sensor coordinates: ``"x,y,z"`` or three numbers (normalised).
Up = Union[str, Sequence[float]]

def arrange(
    points: Points,
    colors: Optional[Colors] = None,
    *,
    objects: Objects,
    seed: int = 0,
    method: str = "human",
    organised: Optional[Tuple[int, int]] = None,
    single_view: Optional[Sequence[float]] = None,
    up: Optional[Up] = None,
    model: Optional[Union[str, "os.PathLike[str]"]] = None,
    voxel: float = 0.02,
) -> Dict[str, Any]:
    """Places ``objects`` in the scan: the CLI's main job (``place-cloud SCAN
    --objects LIST --json``), returning arrangement.json as a dict.

    ``method``: ``"human"`` (default, as the CLI's), ``"dp"`` or ``"fmm"`` (the
    others learn from labelled rooms and need the CLI's ``--train``). ``organised=(height, width)``: the
    points are a row-major range image of height*width rows, NaN where there is no
    depth. ``single_view=(x, y, z)``: the sensor origin of a single view (sets the
    cloud's sensor origin). ``model``: a model file from ``place-cloud train``.
    ``voxel``: down-sampling, metres (the CLI's ``--voxel``). The same seed gives
    the same dict, except ``timings_ms``. Runs with the GIL released.
    """

def inspect(
    points: Points,
    colors: Optional[Colors] = None,
    *,
    objects: Optional[Objects] = None,
    seed: int = 0,
    organised: Optional[Tuple[int, int]] = None,
    single_view: Optional[Sequence[float]] = None,
    up: Optional[Up] = None,
    voxel: float = 0.02,
) -> Dict[str, Any]:
    """Perceives the scan (floor, support surfaces, voxels) and counts the
    feasible placements of ``objects``: ``place-cloud inspect --json`` as a dict.
    Arguments as for :func:`arrange`."""

def read(path: Union[str, "os.PathLike[str]"]) -> Dict[str, Any]:
    """Reads a .ply or .pcd file as numpy arrays.

    Keys: ``points`` float32 (N, 3), metres; ``colors`` uint8 (N, 3) or None;
    ``labels`` uint32 (N,) or None; ``organised`` (height, width) or None;
    ``sensor_origin`` float64 (3,) or None; ``format``, ``path``,
    ``invalid_dropped``. An organised scan gives every pixel row-major, NaN points
    (colour 0) where there is no depth, so ``arrange(r["points"], r["colors"],
    organised=r["organised"], single_view=r["sensor_origin"], ...)`` sees what the
    CLI sees.
    """
