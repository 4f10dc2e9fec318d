"""Scale-out fixtures (the processes are in ``cluster.py``)."""

from cluster import cluster  # noqa: F401  (the module-wide fixture)
