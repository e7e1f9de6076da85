"""The ``rss-pin`` command line. Metres and radians unless a flag says degrees.

Pose offsets are ``x, y, z, roll, pitch, yaw`` of {P} from its neutral pose in {C}: position
added to the neutral position, rotation ``Rz(yaw) Ry(pitch) Rx(roll)``.
"""

from __future__ import annotations

import argparse
import json
import sys
import textwrap
import traceback
import warnings
from pathlib import Path

import numpy as np
import yaml

from .errors import InputFileError, RssPinError

POSE_COLUMNS = ("x", "y", "z", "roll", "pitch", "yaw")
TABLE_OUT = ("ik", "fk", "simulate", "compensate", "synthetic-log", "dock")  # their --out is a table
LEG_COLUMNS = tuple(f"l{i}" for i in range(1, 7))


def _describe(args) -> int:
    from .platform.model import load_platform

    P = load_platform(args.platform)
    S = P.sensor_placement
    from .spatial import matrix_to_rpy

    out = {
        "name": P.name,
        "aux": {"type": P.aux.kind, "axis": P.aux.axis.tolist(), "lower": P.aux.lower,
                "upper": P.aux.upper, "velocity": P.aux.velocity},
        "legs": {"base_anchors": P.base_anchors.tolist(), "top_anchors": P.top_anchors.tolist(),
                 "length_min": P.length_min.tolist(), "length_max": P.length_max.tolist(),
                 "velocity": P.leg_velocity.tolist(), "universal_cone": P.universal_cone,
                 "spherical_cone": P.spherical_cone},
        "neutral_pose": P.neutral_position.tolist() + matrix_to_rpy(P.neutral_rotation).tolist(),
        "sensor": {"xyz": S.translation.tolist(), "rpy": matrix_to_rpy(S.rotation).tolist()},
    }
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        print(f"{P.name}: {P.aux.kind} aux axis {P.aux.axis.tolist()} in [{P.aux.lower:g}, {P.aux.upper:g}]")
        print(f"legs {P.length_min[0]:g}..{P.length_max[0]:g} m; neutral pose {out['neutral_pose']}")
    return 0


def _radians(values, where, line=None, columns=POSE_COLUMNS[3:]) -> None:
    """Refuse an angle read in radians whose magnitude passes 2 pi: it was likely typed in degrees."""
    for name, value in zip(columns, values, strict=True):
        if abs(value) > 2 * np.pi:
            raise InputFileError(where, line, name, f"is {value:g} rad, beyond 2 pi: is it in degrees? (radians "
                                                    "are read here)")


def _print_table(columns, data) -> None:
    """A table to the terminal, as the CSV ``--out`` would hold (:func:`rss_pin.io.write_table`'s format)."""
    np.savetxt(sys.stdout, np.atleast_2d(data), delimiter=",", header=",".join(columns), comments="", fmt="%.12g")


def _ik(args) -> int:
    from .io import read_table, write_table
    from .platform.kinematics import check_pose, leg_lengths_batch, reachable_batch
    from .platform.model import load_platform
    from .spatial import rpy_to_matrix_batch

    P = load_platform(args.platform)
    if args.pose is not None:
        where, off, lines = "--pose", np.array([args.pose], float), [None]
    else:
        where = args.poses
        t, lines = read_table(args.poses, POSE_COLUMNS, lines=True)
        off = np.column_stack([t[c] for c in POSE_COLUMNS])
    for k, row in enumerate(off):
        _radians(row[3:], where, None if lines[k] is None else int(lines[k]))
    pos = P.neutral_position + off[:, :3]
    rot = rpy_to_matrix_batch(off[:, 3:]) @ P.neutral_rotation
    ok = reachable_batch(P, pos, rot)
    if not ok.all():
        k = int(np.flatnonzero(~ok)[0])
        try:
            check_pose(P, pos[k], rot[k])
        except RssPinError as exc:
            raise InputFileError(where, None if lines[k] is None else int(lines[k]), None,
                                 f"pose out of reach: {exc}") from None
    L = leg_lengths_batch(P, pos, rot)
    if args.out:
        write_table(args.out, LEG_COLUMNS, L)
    else:
        _print_table(LEG_COLUMNS, L)
    return 0


def _fk(args) -> int:
    from .io import read_table, write_table
    from .platform.kinematics import ForwardKinematics
    from .platform.model import load_platform

    P = load_platform(args.platform)
    if len(args.legs) == 6:
        try:
            L, lines, where = np.array([[float(x) for x in args.legs]]), [None], "--legs"
        except ValueError:
            raise InputFileError("--legs", None, None, f"{args.legs} are not six lengths [m]") from None
    elif len(args.legs) == 1:
        where = args.legs[0]
        t, lines = read_table(where, LEG_COLUMNS, lines=True)
        L = np.column_stack([t[c] for c in LEG_COLUMNS])
    else:
        raise InputFileError("--legs", None, None, f"takes a CSV file or six lengths L1..L6 [m], not {len(args.legs)} "
                                                   "values")
    fk = ForwardKinematics(P)
    out = np.empty((len(L), 6))
    for k, lengths in enumerate(L):
        try:
            p, R = fk.solve(lengths)
        except RssPinError as exc:
            raise InputFileError(where, None if lines[k] is None else int(lines[k]), None, str(exc)) from None
        out[k] = P.offset_from_pose(p, R)
    if args.out:
        write_table(args.out, POSE_COLUMNS, out)
    else:
        _print_table(POSE_COLUMNS, out)
    return 0


def _workspace(args) -> int:
    from .platform.model import load_platform
    from .platform.workspace import aux_interval, spherical_interval

    P = load_platform(args.platform)
    _radians(args.pose[3:], "--pose")
    p, R = P.pose_from_offset(args.pose)
    iv = aux_interval(P, p, R)
    out = {"axis": P.aux.hexapod_coordinate, "exact": [iv.lo, iv.hi],
           "approx": list(spherical_interval(P, args.pose)), "limits": [iv.lo_limit, iv.hi_limit]}
    if args.json:
        print(json.dumps(out))
    else:
        print(f"{out['axis']}: exact [{iv.lo:.6f}, {iv.hi:.6f}] ({iv.lo_limit} / {iv.hi_limit}); "
              f"Eq. 5 [{out['approx'][0]:.6f}, {out['approx'][1]:.6f}]")
    return 0


def _simulate(args) -> int:
    from .allocation.sim import run
    from .platform.model import load_platform

    P = load_platform(args.platform)
    path = args.twist_file or args.wrench_file
    scenario = "file" if path else args.scenario
    if scenario == "file" and not path:
        raise InputFileError("--scenario file", None, None, "needs --twist-file or --wrench-file")
    from .allocation.sim import COLUMNS

    with _live_view(args, "simulate", COLUMNS, platform=P.name) as view:
        log = run(P, scenario, args.strategy, args.dt, duration=args.duration, path=path, impose=args.impose,
                  view=view)
    log.save(args.out)
    from .units import simulate, with_units

    print(json.dumps(with_units({"platform": P.name, "scenario": log.scenario, "strategy": log.strategy,
                                 "ticks": len(log.data), **log.metrics}, simulate(P.aux.kind))))
    return 0


def _compare(args) -> int:
    from .allocation.compare import compare

    compare(args.out, dt=args.dt, workers=args.workers, scheduler=args.scheduler)
    print(f"figures and report.md written to {args.out}/")
    return 0


def _sweep(args) -> int:
    from .sweep import load_sweep, run_sweep, sweep_maps

    sweep = load_sweep(args.sweep)  # every point checked before any task runs
    out = Path(args.out)
    figures = Path(args.figures) if args.figures else out.with_name(out.stem + "_figures")
    try:
        stats = run_sweep(sweep, out, scheduler=args.scheduler, workers=args.workers, progress=not args.quiet)
    except KeyboardInterrupt:
        print(f"rss-pin: interrupted: every finished point is kept in {out}; run the same command to finish",
              file=sys.stderr)
        return 130
    import pyarrow.parquet as pq

    files = sweep_maps(pq.read_table(out).to_pylist(), sweep, figures)
    print(f"{stats['points']} points: {stats['computed']} computed, {stats['found']} found already done; "
          f"results in {out}, figures in {figures}/ ({len(files)} files)")
    if stats["failed"]:
        print(f"rss-pin: error: {stats['failed']} of {stats['points']} points failed (a rerun retries them); "
              f"the first: {stats['first_error']}", file=sys.stderr)
        return 5
    return 0


def _sensor_placement(args):
    """{S} in {P}: the platform model's unless --sensor-xyz / --sensor-rpy (degrees) say otherwise."""
    import math

    import pinocchio as pin

    from .platform.model import load_platform
    from .spatial import rpy_to_matrix

    M = load_platform(args.platform).sensor_placement.copy()
    if args.sensor_xyz is not None:
        M.translation = np.array(args.sensor_xyz, float)
    if args.sensor_rpy is not None:
        M.rotation = rpy_to_matrix(*(math.radians(v) for v in args.sensor_rpy))
    return pin.SE3(M.rotation, M.translation)


def _identify(args) -> int:
    from .io import read_sensor_log
    from .zerog.identification import identify_log

    log = read_sensor_log(args.log)
    res = identify_log(log, _sensor_placement(args), args.method, args.force_limit, args.torque_limit,
                       reject=args.reject)
    from .units import IDENTIFY, with_units

    out = with_units(res.to_dict(), IDENTIFY)
    Path(args.json).write_text(json.dumps(out, indent=2))
    pl = res.payload
    print(f"{args.method}: mass {pl.mass:.4f} kg, com {np.round(pl.com, 5).tolist()} m in {{S}}; "
          f"unidentifiable: {', '.join(res.diagnostics['unidentifiable']) or 'none'}"
          + (f"; {res.diagnostics['rejected']} samples rejected" if args.reject is not None else ""))
    return 0


def _compensate(args) -> int:
    from .io import read_sensor_log, saturated_samples, write_table
    from .zerog.payload import compensate_log, load_payload

    pl, fb, tb = load_payload(args.payload)  # (checked before the log is read)
    log = read_sensor_log(args.log)
    F = compensate_log(log, pl, _sensor_placement(args), fb, tb, offline=args.offline)
    cols, data = ("t", "fx", "fy", "fz", "tx", "ty", "tz"), np.column_stack([log.t, F])
    if args.force_limit is not None or args.torque_limit is not None:
        sat = saturated_samples(log.wrench, np.inf if args.force_limit is None else args.force_limit,
                                np.inf if args.torque_limit is None else args.torque_limit)
        cols, data = cols + ("saturated",), np.column_stack([data, sat])
        if sat.any():
            print(f"rss-pin: warning: {int(sat.sum())} samples at the sensor's range (first at t = "
                  f"{log.t[np.argmax(sat)]:g} s): their F_ext is flagged in the 'saturated' column", file=sys.stderr)
    write_table(args.out, cols, data)
    return 0


def _synthetic_log(args) -> int:
    from .io import write_sensor_log
    from .platform.model import load_platform
    from .zerog.synthetic import dynamic_program, make_log, paper_program, ur20_payload

    P = load_platform(args.platform)
    prog = paper_program(P) if args.program == "paper" else dynamic_program(P, duration=args.duration)
    log = make_log(P, ur20_payload(P), prog, rate=args.rate, pushes=args.pushes, seed=args.seed)
    write_sensor_log(args.out, log)
    print(f"{len(log.t)} samples of the {args.program} program at {args.rate:g} Hz written to {args.out}")
    return 0


def _urdf(args) -> int:
    from .platform.urdf import write_all

    for path in write_all():
        print(path)
    return 0


def _dock(args) -> int:
    from .simulator.config import DEFAULTS, dock_config
    from .simulator.loop import dock

    if args.print_config:
        print(yaml.safe_dump(DEFAULTS, sort_keys=False, default_flow_style=None), end="")
        return 0
    if not args.out:
        raise InputFileError("--out", None, None, "is required (the run log: .csv or .parquet)")
    from .simulator.gnc import ControllerError
    from .simulator.summary import COLUMNS

    config = dock_config(args.config) if args.config else dock_config()
    try:
        with _live_view(args, "dock", COLUMNS, layout=config["lab"]) as view:
            log = dock(config, path=args.out, view=view, source=args.config)
    except ControllerError as exc:  # the user's code failed: its traceback, to its own line, then why
        if exc.__cause__ is not None:
            traceback.print_exception(exc.__cause__, file=sys.stderr)
        print(f"rss-pin: error: {exc}", file=sys.stderr)
        if exc.log is not None:
            print(f"rss-pin: the log up to that tick is in {args.out}", file=sys.stderr)
        return 4
    text = json.dumps(log.summary, indent=2, default=float)
    if args.json:
        Path(args.json).write_text(text + "\n")
    print(text)
    why = {"none": f"the bodies never touched in its {config['duration']:g} s",
           "ongoing": "the bodies were still in contact at its end"}.get(log.summary.get("contact"))
    if why:
        print(f"rss-pin: warning: no restitution: {why}", file=sys.stderr)
    if log.summary.get("leg_overload"):
        print(f"rss-pin: warning: a leg is overloaded: {log.summary['leg_overload']}", file=sys.stderr)
    if not log.summary["valid"]:
        print(f"rss-pin: warning: not physics: {log.summary['invalid_reason']}", file=sys.stderr)
        return 3 if args.strict else 0
    return 0


def _export(args) -> int:
    from .mcap_export import export_mcap

    try:
        out = export_mcap(args.log, args.mcap)
    except ImportError as exc:  # (the [mcap] extra)
        raise InputFileError("--mcap", None, None, f"needs mcap and mcap-ros2-support: pip install "
                                                   f"'rss_pin[mcap]' ({exc})") from None
    topics = ", ".join(f"{k} ({v})" for k, v in out["topics"].items())
    print(f"{out['out']}: {out['ticks']} ticks; {topics}")
    return 0


def _view(args) -> int:
    from .viz.replay import export_html, read_run, serve

    run = read_run(args.log, platform=args.platform, layout=args.layout)
    if args.html:
        out = export_html(run, args.html)
        print(f"{out}: {run.kind} run, {run.t[-1] - run.t[0]:.2f} s, a self-contained page")
        return 0
    serve(run, host=args.host, port=args.port, duration=args.duration,
          ready=lambda url: print(f"rss-pin view: {run.kind} run of {run.t[-1] - run.t[0]:.2f} s at {url} "
                                  "(Ctrl-C stops)", flush=True))
    return 0


def _report(args) -> int:
    from .report import docking_report, workspace_report, zero_g_report

    workspace_report(args.out)
    zero_g_report(args.out)
    docking_report(args.out)
    return 0


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None


def _positive(text: str) -> float:
    """An argparse type: a positive, finite number (argparse names the flag and exits 2)."""
    x = _number(text)
    if not (np.isfinite(x) and x > 0):
        raise argparse.ArgumentTypeError(f"{text!r} must be positive and finite")
    return x


def _finite(text: str) -> float:
    """An argparse type: a finite number."""
    x = _number(text)
    if not np.isfinite(x):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return x


def _count(text: str) -> int:
    """An argparse type: a whole number >= 0."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if n < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must not be negative")
    return n


class _Help(argparse.RawDescriptionHelpFormatter):
    """Help with each option's default appended where its text does not give it already."""

    def _get_help_string(self, action):
        text = action.help or ""
        default = action.default
        if (default in (None, False, argparse.SUPPRESS) or "default" in text or not action.option_strings
                or isinstance(action, argparse._VersionAction | argparse._HelpAction)):
            return text
        shown = " ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in default) if isinstance(
            default, list | tuple) else (f"{default:g}" if isinstance(default, float) else str(default))
        return f"{text} (default: {shown})"


class _Parser(argparse.ArgumentParser):
    """argparse, its errors in one line (the flag, the value, where to read more) and exit 2; each
    option's default in its help."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", _Help)
        super().__init__(*args, **kwargs)

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _lab(args) -> int:
    from .hardware import config as labcfg

    if args.lab_command == "config":
        text = labcfg.dump(labcfg.defaults(args.layout))
        if args.out:
            Path(args.out).write_text(text, encoding="utf-8")
        else:
            print(text, end="")
        return 0
    c = labcfg.lab_config(args.config)
    if args.lab_command == "emulate":
        from .hardware.emulator import emulate

        counters = emulate(c, args.duration, stop=_stop_on_signal())
        print(f"emulator stopped: {json.dumps(counters)}", flush=True)
        return 0
    if args.lab_command == "run":
        from .hardware.runtime import run_lab
        from .io import writable

        if args.json:
            writable(args.json)  # before the run, so that its summary has somewhere to go
        from .hardware.runtime import LAB_COLUMNS

        log, mcap = Path(args.log), None
        if log.suffix == ".mcap":  # the run logs its Parquet parts beside (what a crash leaves), then converts
            from .mcap_export import export_mcap  # (the [mcap] extra: checked before the run)

            mcap, log = writable(log), log.with_suffix(".parquet")
        with _live_view(args, "lab", LAB_COLUMNS, layout=c["layout"]) as view:
            summary = run_lab(c, log, args.duration, view=view)
        if mcap is not None:
            out = export_mcap(log, mcap)
            print(f"{mcap}: {out['ticks']} ticks of the run, from {log}")
        if args.json:
            Path(args.json).write_text(json.dumps(summary, indent=1, default=float), encoding="utf-8")
        return 3 if summary["fault"] else 0
    import socket

    k = c["control"]
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.sendto(args.lab_command.encode(), (k["host"], k["port"]))
    print(f"sent {args.lab_command} to {k['host']}:{k['port']}")
    return 0


def _live_view(args, kind: str, columns, **where):
    """The run's live view when ``--view`` asks for one (a context: it closes with the run)."""
    import contextlib

    port = getattr(args, "view", None)
    if port is None:
        return contextlib.nullcontext()
    from .viz.live import LiveView

    view = LiveView(kind, columns, host=args.view_host, port=port, pace=kind != "lab", **where)
    paced = "; the run is paced to real time" if kind != "lab" else ""
    print(f"rss-pin: live view at {view.url} (it closes with the run{paced}; rss-pin view LOG replays it)",
          file=sys.stderr, flush=True)
    return view


def _view_flags(s) -> None:
    s.add_argument("--view", type=_count, nargs="?", const=8080, metavar="PORT",
                   help="show the run live in the browser on this port (default 8080; 0: any free port); a "
                        "simulated run is then paced to real time")
    s.add_argument("--view-host", default="127.0.0.1", help="address of the live view (default 127.0.0.1)")


def _stop_on_signal():
    """A ``stop()`` that turns true on SIGINT or SIGTERM (the emulator's clean exit)."""
    import signal

    flag = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, frame: flag.append(signum))
    return lambda: bool(flag)


def build_parser() -> argparse.ArgumentParser:
    """The ``rss-pin`` command's parser, every subcommand and flag with its default and unit.

    Returns:
        The ``argparse.ArgumentParser``.
    """
    from . import __version__

    ap = _Parser(prog="rss-pin", description=__doc__.splitlines()[0])
    ap.add_argument("--version", action="version", version=f"rss-pin {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)
    plat = dict(help="slide, rotary, or a path to a .urdf or .yaml geometry")

    s = sub.add_parser("describe", help="geometry, limits and frames of a platform")
    s.add_argument("platform", **plat)
    s.add_argument("--json", action="store_true", help="print JSON")
    s.set_defaults(func=_describe)

    s = sub.add_parser("ik", help="leg lengths l1..l6 from pose offsets x,y,z,roll,pitch,yaw (m, rad)")
    s.add_argument("platform", **plat)
    g = s.add_mutually_exclusive_group(required=True)
    g.add_argument("--poses", help="CSV with columns x,y,z,roll,pitch,yaw [m, rad]")
    g.add_argument("--pose", nargs=6, type=_finite, metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
                   help="one pose offset [m, rad]")
    s.add_argument("--out", help="table written with columns l1..l6 [m], .csv or .parquet (default: printed)")
    s.set_defaults(func=_ik)

    s = sub.add_parser("fk", help="pose offsets from leg lengths (Newton, warm-started row to row)")
    s.add_argument("platform", **plat)
    s.add_argument("--legs", required=True, nargs="+", metavar="LEGS",
                   help="a CSV with columns l1..l6, or six lengths L1..L6 [m]")
    s.add_argument("--out", help="table written with columns x,y,z,roll,pitch,yaw [m, rad], .csv or .parquet "
                                 "(default: printed)")
    s.set_defaults(func=_fk)

    s = sub.add_parser("workspace", help="exact and Eq. 5 interval of the aux-aligned coordinate")
    s.add_argument("platform", **plat)
    s.add_argument("--pose", nargs=6, type=_finite, default=[0.0] * 6,
                   metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"), help="pose offset [m, rad]")
    s.add_argument("--json", action="store_true", help="print JSON")
    s.set_defaults(func=_workspace)

    from .allocation.scenarios import SCENARIO_LINES, SCENARIOS
    from .solvers import STRATEGIES

    def engine_flags(s):
        s.add_argument("--scheduler", help="a Dask scheduler's address (tcp://host:8786); default: a local cluster")
        s.add_argument("--workers", type=_count, help="worker processes of the local cluster (default: one per "
                                                      "core; 0: serial, in this process)")

    s = sub.add_parser("simulate", help="closed-loop run of a scenario with a strategy; writes the run log",
                       description="A closed-loop run of one platform under a scenario of the paper, the aux axis "
                                   "allocated by a strategy.\n\nscenarios:\n" + "\n".join(
                                       f"  {k:<19} {v}" for k, v in SCENARIO_LINES.items()))
    s.add_argument("platform", **plat)
    s.add_argument("--scenario", choices=SCENARIOS + ("file",), default="impulse", help="what is commanded (above)")
    s.add_argument("--strategy", choices=tuple(STRATEGIES), default="workspace",
                   help="how the twist is split between the aux axis and the hexapod")
    s.add_argument("--duration", type=_positive, help="of the run [s] (default: the scenario's)")
    s.add_argument("--dt", type=_positive, default=1e-3, help="tick [s] (default 0.001)")
    s.add_argument("--twist-file", help="CSV t,vx,vy,vz,wx,wy,wz (m/s, rad/s, world frame)")
    s.add_argument("--wrench-file", help="CSV t,fx,fy,fz,tx,ty,tz (N, N m, world frame, at the spacecraft CoM)")
    s.add_argument("--impose", action="store_true", help="impose the strategy's aux rate, as in the paper")
    s.add_argument("--out", required=True, help="run log: .csv, or .parquet")
    _view_flags(s)
    s.set_defaults(func=_simulate)

    s = sub.add_parser("compare", help="every scenario x strategy x platform: figures and a report table")
    s.add_argument("--out", default="report/compare", help="output folder")
    s.add_argument("--dt", type=_positive, default=4e-3, help="tick [s] (default 0.004, the paper's 250 Hz)")
    engine_flags(s)
    s.set_defaults(func=_compare)

    s = sub.add_parser("sweep", help="a grid of dockings, allocation runs or identifications on Dask, resumable",
                       description="Runs every point of SWEEP (YAML) as one Dask task and streams the rows to "
                                   "--out;\na rerun computes only the points not yet there. SWEEP::\n\n"
                                   "  job: dock                  # dock | compare | identify\n"
                                   "  base: {duration: 4.0}      # the job's configuration\n"
                                   "  grid:                      # every combination; dotted keys reach into base\n"
                                   "    delay: [0.0, 0.004, 0.008]\n"
                                   "    contact.stiffness: {logspace: [4, 6, 3]}  # or {linspace|range: [a, b, n]}\n"
                                   "  random: {samples: 0, seed: 1, axes: {}}    # Monte Carlo in every grid point\n")
    s.add_argument("sweep", help="the sweep file (YAML)")
    s.add_argument("--out", required=True, help="results (Parquet); its journal is kept beside it")
    s.add_argument("--figures", help="folder for the heat maps and best.md (default: OUT's name + _figures)")
    engine_flags(s)
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=_sweep)

    def sensor_flags(s):
        s.add_argument("--platform", default="slide", help="platform whose sensor frame is the default")
        s.add_argument("--sensor-xyz", nargs=3, type=_finite, metavar=("X", "Y", "Z"), help="{S} in {P} [m]")
        s.add_argument("--sensor-rpy", nargs=3, type=_finite, metavar=("R", "P", "Y"), help="{S} in {P} [deg]")

    def range_flags(s, what):
        s.add_argument("--force-limit", type=_positive, help=f"sensor force range [N]: samples at it are {what}")
        s.add_argument("--torque-limit", type=_positive, help="sensor torque range [N m]")

    s = sub.add_parser("identify", help="payload mass, centre of mass, inertia and sensor biases from a log")
    s.add_argument("log", help="CSV/Parquet with t,x,y,z,qw,qx,qy,qz,fx,fy,fz,tx,ty,tz")
    sensor_flags(s)
    s.add_argument("--method", choices=("joint", "sequential", "consistent"), default="joint")
    range_flags(s, "left out")
    s.add_argument("--reject", type=_positive, metavar="K",
                   help="leave out the samples no one rigid body explains, beyond K [robust standard deviations] "
                        "(6: a jolt, a knock; at least 2)")
    s.add_argument("--json", required=True, help="result JSON")
    s.set_defaults(func=_identify)

    s = sub.add_parser("compensate", help="external wrench F_ext in {S} from a log and an identified payload")
    s.add_argument("log", help="CSV/Parquet sensor log")
    s.add_argument("--payload", required=True, help="JSON from `rss-pin identify`")
    sensor_flags(s)
    s.add_argument("--offline", action="store_true", help="zero-lag motion estimate instead of the causal one")
    range_flags(s, "flagged in a 'saturated' column")
    s.add_argument("--out", required=True, help="CSV with t,fx,fy,fz,tx,ty,tz")
    s.set_defaults(func=_compensate)

    s = sub.add_parser("synthetic-log", help="a synthetic sensor log: UR20-like payload on the platform")
    s.add_argument("--platform", default="slide")
    s.add_argument("--program", choices=("paper", "dynamic"), default="dynamic")
    s.add_argument("--duration", type=_positive, default=60.0, help="dynamic program length [s]")
    s.add_argument("--rate", type=_positive, default=250.0, help="sample rate [Hz]")
    s.add_argument("--pushes", type=_count, default=0, help="external pushes to add")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--out", required=True, help="CSV or .parquet")
    s.set_defaults(func=_synthetic_log)

    s = sub.add_parser("urdf", help="regenerate the URDF files in urdf/ from the xacro and YAML geometry")
    s.set_defaults(func=_urdf)

    from .simulator.config import DEFAULTS, METHODS

    s = sub.add_parser(
        "dock", help="a docking run: two spacecraft, both platforms, contact, in the emulated lab",
        description="Runs the simulator loop against the emulated lab and writes its log.\n\n"
        "CONFIG (YAML, SI units) overrides these defaults (--print-config prints them)::\n\n"
        + textwrap.indent(yaml.safe_dump(DEFAULTS, sort_keys=False, default_flow_style=None), "  ")
        + "\ncompensation methods: " + ", ".join(METHODS) + f" (default {METHODS[0]}; none turns it off)")
    s.add_argument("config", nargs="?", help="YAML configuration (default: the defaults)")
    s.add_argument("--out", help="run log: .csv, or .parquet")
    s.add_argument("--json", help="summary JSON (restitution, its ideal, momentum, energy, ...)")
    s.add_argument("--print-config", action="store_true", help="print the default configuration and exit")
    s.add_argument("--strict", action="store_true",
                   help="exit with status 3 when the run is not physics (a platform could not follow; default: a "
                        "warning)")
    _view_flags(s)
    s.set_defaults(func=_dock)

    s = sub.add_parser("lab", help="the real lab: run the loop over the network, or emulate the lab's hardware",
                       description="The lab runtime and its emulated lab (rss_pin.hardware).\n\n"
                       "  rss-pin lab config > LAB.yaml      a complete configuration for the emulated lab\n"
                       "  rss-pin lab emulate LAB.yaml       serve the emulated sensors and drives on its ports\n"
                       "  rss-pin lab run LAB.yaml --log RUN.parquet [--duration S]\n"
                       "  rss-pin lab resume LAB.yaml        leave a hold (the control socket)\n"
                       "  rss-pin lab stop LAB.yaml          a controlled stop, then the run ends")
    lab = s.add_subparsers(dest="lab_command", required=True, parser_class=_Parser)
    t = lab.add_parser("config", help="print a complete lab configuration, every key at its default")
    t.add_argument("--layout", help="a lab layout YAML (default: the shipped one)")
    t.add_argument("--out", help="write it here instead of printing it")
    t = lab.add_parser("emulate", help="serve the emulated lab (RDT sensors, drive endpoints) on 127.0.0.1")
    t.add_argument("config", help="lab configuration YAML (rss-pin lab config)")
    t.add_argument("--duration", type=_positive, help="stop after this long [s] (default: on SIGINT/SIGTERM)")
    t = lab.add_parser("run", help="the simulator loop against the lab over the network, failing safe")
    t.add_argument("config", help="lab configuration YAML (rss-pin lab config)")
    t.add_argument("--log", required=True, help="the run log: a Parquet dataset folder, written as it runs; "
                   "NAME.mcap: that folder as NAME.parquet, then MCAP of ROS 2 messages at the end")
    t.add_argument("--duration", type=_positive, help="of the run, after the move and the tare [s]")
    t.add_argument("--json", help="write the summary here too")
    _view_flags(t)
    for word, what in (("resume", "leave a hold (when no watchdog fires)"), ("stop", "stop the run, controlled")):
        t = lab.add_parser(word, help=what)
        t.add_argument("config", help="lab configuration YAML (its control socket)")
    s.set_defaults(func=_lab)

    s = sub.add_parser("view", help="a run log in 3-D in the browser (simulate, dock, lab run), or as one HTML page",
                       description="Serves the run on http://HOST:PORT (viser): both platforms, the payloads, the "
                       "contact force as an arrow, a timeline with play/pause and speed, and plots of the log's key "
                       "columns. With --html it writes a self-contained replay page instead.")
    s.add_argument("log", help="a run log: simulate's or dock's CSV/Parquet, or a lab run's folder")
    s.add_argument("--html", help="write a self-contained replay page here (no server)")
    s.add_argument("--host", default="127.0.0.1", help="address to serve on (default 127.0.0.1: this machine only)")
    s.add_argument("--port", type=_count, default=8080, help="port (default 8080; 0: any free port)")
    s.add_argument("--platform", choices=("slide", "rotary"), help="the platform of a simulate log in CSV")
    s.add_argument("--layout", help="a lab layout YAML (default: the log's own, else the shipped one)")
    s.add_argument("--duration", type=_positive, help="stop serving after this long [s] (default: on Ctrl-C)")
    s.set_defaults(func=_view)

    s = sub.add_parser("export", help="a run log as an MCAP file of ROS 2 messages (Foxglove, PlotJuggler)",
                       description="Writes the spacecraft's poses and twists, the wrenches they received, the "
                       "joints, and a lab run's sensor readings, modes and events, a message a tick, with ROS 2 "
                       "message types (no ROS install needed: pip install rss_pin[mcap]).")
    s.add_argument("log", help="a run log: dock's CSV/Parquet, or a lab run's folder")
    s.add_argument("--mcap", required=True, help="the MCAP file to write")
    s.set_defaults(func=_export)

    s = sub.add_parser("report", help="workspace, zero-g and docking reports: figures and figures of merit")
    s.add_argument("--out", default="report", help="output folder")
    s.set_defaults(func=_report)
    return ap


def _warning_line(message, category, filename, lineno, line=None) -> str:
    """Warnings as one line for the user, without the library's source line."""
    return f"rss-pin: warning: {message}\n"


def main(argv=None) -> int:
    """The command line.

    Args:
        argv: The arguments (default: ``sys.argv[1:]``).

    Returns:
        The exit status: 0; 2 for bad input, with one line on stderr; 3 for a ``--strict`` docking
        that was not physics, or a lab run that ended in a fault; 4 for a docking whose controller
        failed (its traceback on stderr, the log up to its tick kept); 5 for a sweep with failed points
        (the first one's error on stderr); 130 for a sweep interrupted.
    """
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as done:  # --help, --version, or a flag argparse refused
        return done.code if isinstance(done.code, int) else 2
    warnings.formatwarning = _warning_line
    try:
        from .io import table_path, writable

        # the files a command writes are checked before its work, so that no result is lost
        if args.command in TABLE_OUT and isinstance(getattr(args, "out", None), str):
            table_path(args.out)
        if args.command not in ("compare", "report", "lab"):  # (their --out is a folder; lab checks its own)
            for flag in ("out", "json"):
                value = getattr(args, flag, None)
                if isinstance(value, str):
                    writable(value)
        return args.func(args)
    except BrokenPipeError:  # the reader went away (| head): what it wanted it has; end quietly
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # (nothing left to flush at exit)
        return 0
    except RssPinError as exc:
        print(f"rss-pin: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # the file system's refusals are the user's input too: one line, no traceback
        print(f"rss-pin: error: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
