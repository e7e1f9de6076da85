"""A run's log as an MCAP file of ROS 2 messages, for Foxglove and PlotJuggler.

:func:`export_mcap` reads a docking's log (``rss-pin dock --out``: Parquet or CSV) or a lab run's
(``rss-pin lab run --log``: a folder of parts) and writes, a message a tick at the tick's time
(``log_time`` and the header's stamp from the run's ``t``, nanoseconds from zero):

* ``/chaser/pose``, ``/target/pose`` (``geometry_msgs/PoseStamped``, frame ``lab``: {L}) and
  ``/chaser/twist``, ``/target/twist`` (``geometry_msgs/TwistStamped``): the simulated spacecraft;
* ``/chaser/thrust``, ``/target/thrust`` (``geometry_msgs/WrenchStamped``): what each received
  besides the contact (the controller's, through its thrusters);
* ``/contact/applied`` (``geometry_msgs/WrenchStamped``): the contact force each spacecraft
  received along the face's normal, and ``/contact/lab`` the emulated lab's true one where the log
  has it;
* ``/slide/joints``, ``/rotary/joints`` (``sensor_msgs/JointState``, ``aux, l1..l6``): the
  commanded joints; a lab run adds ``/slide/joints/feedback`` and ``/rotary/joints/feedback``, the
  drives' feedback, and ``/slide/wrench``, ``/rotary/wrench``, the sensors' raw readings in {S};
* a lab run's ``/mode`` (``std_msgs/String``, at each change) and ``/events`` (each event as JSON).

No ROS install is needed (``mcap``, ``mcap-ros2-support``: the ``[mcap]`` extra).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .errors import InputFileError
from .io import LazyColumns, log_columns

FRAME = "lab"
_HEADER = """================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
"""
_VECTOR = """================================================================================
MSG: geometry_msgs/Vector3
float64 x
float64 y
float64 z
"""
#: the ROS 2 message definitions written (the public interfaces of std_msgs, geometry_msgs,
#: sensor_msgs: https://github.com/ros2/common_interfaces)
DEFINITIONS = {
    "geometry_msgs/PoseStamped": "std_msgs/Header header\ngeometry_msgs/Pose pose\n" + _HEADER + """\
================================================================================
MSG: geometry_msgs/Pose
geometry_msgs/Point position
geometry_msgs/Quaternion orientation
================================================================================
MSG: geometry_msgs/Point
float64 x
float64 y
float64 z
================================================================================
MSG: geometry_msgs/Quaternion
float64 x
float64 y
float64 z
float64 w
""",
    "geometry_msgs/TwistStamped": "std_msgs/Header header\ngeometry_msgs/Twist twist\n" + _HEADER + """\
================================================================================
MSG: geometry_msgs/Twist
geometry_msgs/Vector3 linear
geometry_msgs/Vector3 angular
""" + _VECTOR,
    "geometry_msgs/WrenchStamped": "std_msgs/Header header\ngeometry_msgs/Wrench wrench\n" + _HEADER + """\
================================================================================
MSG: geometry_msgs/Wrench
geometry_msgs/Vector3 force
geometry_msgs/Vector3 torque
""" + _VECTOR,
    "sensor_msgs/JointState": "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\n"
                              "float64[] effort\n" + _HEADER,
    "std_msgs/String": "string data\n",
}
JOINTS = ["aux", "l1", "l2", "l3", "l4", "l5", "l6"]
_STATE = ("x", "y", "z", "qw", "qx", "qy", "qz", "vx", "vy", "vz", "wx", "wy", "wz")
_TAKEN = {"t", "mode", "applied_contact", "contact_force",
          *(f"{s}_{k}" for s in ("chaser", "target") for k in _STATE),
          *(f"{s}_cmd_{k}" for s in ("chaser", "target") for k in ("fx", "fy", "fz", "tx", "ty", "tz"))}


def _read(path) -> tuple[dict, list, str]:
    """``(columns, events, kind)`` of a docking's log file or a lab run's folder (:func:`~rss_pin.io.log_columns`;
    a lab run's events from :func:`~rss_pin.hardware.runlog.read_run_log`, the first entry its modes)."""
    path = Path(path)
    if path.is_dir():
        from .hardware.runlog import read_run_log

        log = read_run_log(path)
        return log.columns, [{"modes": list(log.meta.get("modes") or ())}, *log.events], "lab"
    if path.suffix.lower() not in (".parquet", ".csv"):
        raise InputFileError(path, None, None, "a run log is a .parquet or .csv file, or a lab run's folder")
    cols, _, _ = log_columns(path)
    if isinstance(cols, LazyColumns):  # (a CSV: the columns the topics take, read in one pass)
        taken = [c for c in cols if c in _TAKEN or c.startswith(("slide_", "rotary_"))]
        cols.load(taken)
        cols = {c: cols[c] for c in taken}
    return cols, [], "dock"


def _stamp(t: float) -> dict:
    ns = max(0, int(round(t * 1e9)))
    return {"stamp": {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}, "frame_id": FRAME}


def _vec(x, y, z) -> dict:
    return {"x": float(x), "y": float(y), "z": float(z)}


def export_mcap(log, out) -> dict:
    """Write a run's log as an MCAP file of ROS 2 messages (the module's topics).

    Args:
        log: A docking's log (``.parquet`` or ``.csv``) or a lab run's folder.
        out: The MCAP file to write (replaced).

    Returns:
        ``{"topics": {topic: messages}, "ticks", "out"}``.

    Raises:
        InputFileError: ``log`` is not a run log, or lacks a column the topics need (named).
        OutputFileError: ``out`` cannot be written.
        ImportError: ``mcap`` or ``mcap-ros2-support`` is not installed (``pip install rss_pin[mcap]``).
    """
    from mcap_ros2.writer import Writer

    from .io import writable

    cols, events, kind = _read(log)
    need = ["t"] + [f"{s}_{k}" for s in ("chaser", "target") for k in _STATE]
    missing = [c for c in need if c not in cols]
    if missing:
        raise InputFileError(log, None, missing[0], f"not a run log of rss_pin: no column {missing[0]!r}")
    out = writable(out)
    rows = np.ones(len(cols["t"]), bool)
    if kind == "lab":  # (a lab run's spacecraft move in its run mode only; the rows before are set-up)
        modes = events[0]["modes"]
        rows = cols["mode"] == modes.index("run") if "run" in modes else rows
    counts: dict[str, int] = {}
    with open(out, "wb") as f:
        writer = Writer(f)
        schemas = {name: writer.register_msgdef(name, text) for name, text in DEFINITIONS.items()}

        def put(topic, schema, message, t):
            ns = max(0, int(round(t * 1e9)))
            writer.write_message(topic, schemas[schema], message, log_time=ns, publish_time=ns)
            counts[topic] = counts.get(topic, 0) + 1

        last_mode = None
        for i in range(len(cols["t"])):
            t = float(cols["t"][i])
            header = _stamp(t)
            if kind == "lab":
                mode = events[0]["modes"][int(cols["mode"][i])]
                if mode != last_mode:
                    put("/mode", "std_msgs/String", {"data": mode}, t)
                    last_mode = mode
            if not rows[i]:
                continue
            for s in ("chaser", "target"):
                c = {k: float(cols[f"{s}_{k}"][i]) for k in _STATE}
                put(f"/{s}/pose", "geometry_msgs/PoseStamped",
                    {"header": header, "pose": {"position": _vec(c["x"], c["y"], c["z"]),
                                                "orientation": {"x": c["qx"], "y": c["qy"], "z": c["qz"],
                                                                "w": c["qw"]}}}, t)
                put(f"/{s}/twist", "geometry_msgs/TwistStamped",
                    {"header": header, "twist": {"linear": _vec(c["vx"], c["vy"], c["vz"]),
                                                 "angular": _vec(c["wx"], c["wy"], c["wz"])}}, t)
                if f"{s}_cmd_fx" in cols:
                    w = [float(cols[f"{s}_cmd_{k}"][i]) for k in ("fx", "fy", "fz", "tx", "ty", "tz")]
                    put(f"/{s}/thrust", "geometry_msgs/WrenchStamped",
                        {"header": header, "wrench": {"force": _vec(*w[:3]), "torque": _vec(*w[3:])}}, t)
            if "applied_contact" in cols:
                put("/contact/applied", "geometry_msgs/WrenchStamped",
                    {"header": header, "wrench": {"force": _vec(cols["applied_contact"][i], 0, 0),
                                                  "torque": _vec(0, 0, 0)}}, t)
            if "contact_force" in cols and math.isfinite(cols["contact_force"][i]):
                put("/contact/lab", "geometry_msgs/WrenchStamped",
                    {"header": header, "wrench": {"force": _vec(cols["contact_force"][i], 0, 0),
                                                  "torque": _vec(0, 0, 0)}}, t)
            for p in ("slide", "rotary"):
                for suffix, prefix in (("", f"{p}_"), ("/feedback", f"{p}_fb_")):
                    names = [prefix + j for j in JOINTS]
                    if all(n in cols for n in names):
                        put(f"/{p}/joints{suffix}", "sensor_msgs/JointState",
                            {"header": {**header, "frame_id": p}, "name": JOINTS,
                             "position": [float(cols[n][i]) for n in names], "velocity": [], "effort": []}, t)
                raw = [f"{p}_raw_{k}" for k in ("fx", "fy", "fz", "tx", "ty", "tz")]
                if all(n in cols for n in raw):
                    w = [float(cols[n][i]) for n in raw]
                    put(f"/{p}/wrench", "geometry_msgs/WrenchStamped",
                        {"header": {**header, "frame_id": f"{p}_sensor"},
                         "wrench": {"force": _vec(*w[:3]), "torque": _vec(*w[3:])}}, t)
        for e in events[1:]:
            put("/events", "std_msgs/String", {"data": json.dumps(e)}, float(e.get("t") or 0.0))
        writer.finish()
    return {"topics": counts, "ticks": int(rows.sum()), "out": str(out)}


__all__ = ["DEFINITIONS", "export_mcap"]
