"""Sweeps on ``dask.distributed``: a grid (and Monte Carlo samples) over a job's configuration --
dockings, allocation runs, identifications -- run as one task a point, resumable, every finished
point kept (:mod:`~rss_pin.sweep.spec`, :mod:`~rss_pin.sweep.jobs`, :mod:`~rss_pin.sweep.runner`,
:mod:`~rss_pin.sweep.maps`)."""

from .jobs import JOBS, run_point, with_point
from .maps import sweep_maps
from .runner import Store, dask_client, run_sweep
from .spec import Axis, Sweep, load_sweep, point_key

__all__ = ["JOBS", "Axis", "Store", "Sweep", "dask_client", "load_sweep", "point_key", "run_point", "run_sweep",
           "sweep_maps", "with_point"]
