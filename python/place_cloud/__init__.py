"""place-cloud in Python: where objects go in a real RGB-D scan, facing which way,
and which imagined person explains it (Jiang, Lim & Saxena, ICML 2012).

``arrange`` is the CLI's main job, ``inspect`` its inspect report, ``read`` its scan
reader, on numpy arrays; see the type stubs (``__init__.pyi``) for the details.
"""

from ._place_cloud import __version__, arrange, inspect, read

__all__ = ["__version__", "arrange", "inspect", "read"]
