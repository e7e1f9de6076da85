"""The 3-D view in the browser: both platforms, their payloads and the contact, live and replayed.

* :mod:`~rss_pin.viz.scene` -- :class:`LabScene`: the lab on a viser server, every body placed by
  Pinocchio's forward kinematics (through ``pinocchio.visualize.ViserVisualizer``);
* :mod:`~rss_pin.viz.replay` -- :func:`read_run` (any run log), :class:`ReplayApp` (timeline,
  play/pause, speed, plots), :func:`export_html` (a self-contained page), :func:`serve`
  (``rss-pin view LOG``);
* :mod:`~rss_pin.viz.live` -- :class:`LiveView` (``--view``): the run as it happens, from a process
  of its own.
"""

from .live import LiveView
from .replay import Frames, ReplayApp, Run, export_html, read_run, serve
from .scene import LabScene, visual_model

__all__ = ["Frames", "LabScene", "LiveView", "ReplayApp", "Run", "export_html", "read_run", "serve", "visual_model"]
