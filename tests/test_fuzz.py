"""The fuzz suite (issue 12): hostile input at every boundary -- the CLI, the files, the public API.

Each property drives one boundary with generated input (wrong shapes; NaN, infinities, huge and
denormal values; non-unit quaternions and non-rotations; files with a BOM, blank lines, stray bytes,
truncated rows, wrong Parquet types) and asserts the only two outcomes allowed:

* a clean :class:`~rss_pin.errors.RssPinError` (the CLI: exit 2 and one line on stderr), and the
  state it was given intact (a controller's pose, a filter's window), or
* a finite result within the limits (leg lengths within their strokes, commands within the limits).

Never a traceback, never NaN out. The examples are derandomised (the same in CI as here) and few,
so the suite runs in well under a minute; ``RSS_PIN_FUZZ_SCALE=20`` searches twenty times longer.
"""

from __future__ import annotations

import io
import json
import math
import os
import warnings
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from rss_pin import Controller, ForwardKinematics, RssPinError, load_platform
from rss_pin.cli import main
from rss_pin.errors import InputFileError
from rss_pin.io import LOG_COLUMNS, read_sensor_log
from rss_pin.platform.kinematics import check_pose, jacobian, leg_lengths, payload_jacobian
from rss_pin.platform.workspace import aux_interval
from rss_pin.zerog.identification import IdentifiabilityWarning, identify
from rss_pin.zerog.payload import PayloadInertia, StreamingCompensator, load_payload

SCALE = float(os.environ.get("RSS_PIN_FUZZ_SCALE", "1"))


def fuzz(n: int = 40):
    """``n`` examples (times ``RSS_PIN_FUZZ_SCALE``), the same on every run."""
    return settings(max_examples=max(1, int(n * SCALE)), deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


HOSTILE = st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324, 0.0, -0.0, 1e20, -1e20])
# mostly plausible numbers, sometimes hostile ones
NUMBER = st.one_of(st.floats(-2.0, 2.0), st.floats(-2.0, 2.0), HOSTILE)
SHAPES = {3: [(3,), (2,), (4,), (3, 1), (1, 3), ()], 4: [(4,), (3,), (5,), (4, 1)],
          6: [(6,), (5,), (7,), (6, 1), (2, 3)], 7: [(7,), (6,)]}

_platforms = {}


def platform(name):
    if name not in _platforms:
        _platforms[name] = load_platform(name)
    return _platforms[name]


def vectors(n: int):
    """An array meant to be an ``(n,)`` vector: usually that shape, sometimes another; usually small
    numbers, sometimes hostile ones."""
    shape = st.one_of(st.just((n,)), st.just((n,)), st.sampled_from(SHAPES[n]))
    return shape.flatmap(lambda s: hnp.arrays(float, s, elements=NUMBER))


@st.composite
def rotations(draw):
    """A rotation, a nearly-rotation, a scaled one, a reflection, NaN, or a wrong shape."""
    rpy = draw(st.tuples(*(st.floats(-0.5, 0.5),) * 3))
    R = pin.rpy.rpyToMatrix(*rpy)
    kind = draw(st.sampled_from(["rotation", "rotation", "noisy", "scaled", "reflection", "nan", "shape"]))
    if kind == "noisy":
        R = R + draw(st.floats(1e-12, 1e-2)) * np.ones((3, 3))
    elif kind == "scaled":
        R = 2.0 * R
    elif kind == "reflection":
        R = R @ np.diag([1.0, 1.0, -1.0])
    elif kind == "nan":
        R = R.copy()
        R[1, 2] = math.nan
    elif kind == "shape":
        R = R[:2]
    return R


def finite(x) -> bool:
    return bool(np.isfinite(np.asarray(x, float)).all())


def clean(call):
    """Run ``call``: an RssPinError is an answer (returned as ``None``); any other exception fails."""
    try:
        return call()
    except RssPinError as exc:
        assert str(exc)
        return None


# --- kinematics --------------------------------------------------------------------------------------


@fuzz()
@given(name=st.sampled_from(["slide", "rotary"]), dp=vectors(3), R=rotations(), aux=NUMBER)
def test_kinematics_answer_or_refuse(name, dp, R, aux):
    P = platform(name)
    p = P.neutral_position + dp if dp.shape == (3,) else dp
    R = R @ P.neutral_rotation if R.shape == (3, 3) else R
    L = clean(lambda: leg_lengths(P, p, R))
    if L is not None:
        assert finite(L) and (L >= P.length_min - 1e-9).all() and (L <= P.length_max + 1e-9).all()
    ok = clean(lambda: check_pose(P, p, R) or True)
    assert ok is None or L is not None  # reachable implies leg lengths
    for f in (lambda: jacobian(P, p, R), lambda: payload_jacobian(P, aux, p, R),
              lambda: aux_interval(P, p, R)[:2]):
        out = clean(f)
        if out is not None:
            assert finite(out)


@fuzz()
@given(name=st.sampled_from(["slide", "rotary"]), lengths=vectors(6), guess=st.booleans())
def test_forward_kinematics_answer_or_refuse(name, lengths, guess):
    P = platform(name)
    fk = ForwardKinematics(P)
    mid = 0.5 * (P.length_min + P.length_max)
    target = mid + 0.3 * lengths if lengths.shape == (6,) else lengths
    out = clean(lambda: fk.solve(target, (P.neutral_position, P.neutral_rotation) if guess else None))
    if out is not None:
        p, R = out
        assert finite(p) and finite(R)
        np.testing.assert_allclose(leg_lengths(P, p, R, check=False), target, atol=1e-8)


# --- the control loop's boundaries ------------------------------------------------------------------------


@fuzz(25)
@given(name=st.sampled_from(["slide", "rotary"]), twists=st.lists(vectors(6), min_size=1, max_size=6),
       wrench=vectors(6), scale=st.sampled_from([0.01, 0.3, 3.0, 1e6]))
def test_controller_never_commands_nan_or_out_of_limits(name, twists, wrench, scale):
    P = platform(name)
    ctl = Controller(P, "workspace", 4e-3)
    for tw in [*twists, None]:
        before = (ctl.pw.copy(), ctl.Rw.copy(), ctl.aux)
        with np.errstate(over="ignore"):  # (1e6 x 1e308 is the point)
            cmd = None if tw is None else scale * tw
        res = clean(lambda cmd=cmd: ctl.step_twist(cmd) if cmd is not None else ctl.step(wrench))
        if res is None:  # refused: the controller is where it was
            np.testing.assert_array_equal(ctl.pw, before[0])
            np.testing.assert_array_equal(ctl.Rw, before[1])
            assert ctl.aux == before[2]
            continue
        assert finite(res.legs) and math.isfinite(res.aux)
        assert (res.legs >= P.length_min - 1e-9).all() and (res.legs <= P.length_max + 1e-9).all()
        assert P.aux.lower - 1e-9 <= res.aux <= P.aux.upper + 1e-9


BODY = PayloadInertia(79.5, [0.05, -0.08, 0.45], np.diag([8.0, 9.0, 4.0]))
M_PS = pin.SE3(pin.rpy.rpyToMatrix(0.2, -0.1, 0.7), np.array([0.03, -0.02, 0.11]))


@fuzz()
@given(p=vectors(3), q=vectors(4), F=vectors(6), at=st.integers(0, 60))
def test_a_bad_compensator_sample_never_poisons_the_filter(p, q, F, at):
    """One hostile sample among good ones: refused, or finite -- and the samples after it come out
    exactly as from a twin that never saw it."""
    rng = np.random.default_rng(at)
    a, b = StreamingCompensator(BODY, M_PS, 4e-3), StreamingCompensator(BODY, M_PS, 4e-3)
    for k in range(80):
        pk = np.array([0.01 * math.sin(0.1 * k), 0.0, 2.8])
        qk = np.array([math.cos(0.002 * k), 0.0, math.sin(0.002 * k), 0.0])
        Fk = np.r_[0.0, 0.0, -780.0, 0.1, 0.0, 0.0] + rng.normal(0, 0.3, 6)
        if k == at:
            out = clean(lambda: a.update(p, q, F))
            if out is not None:  # a good sample after all: the twin takes it too
                assert finite(out)
                b.update(p, q, F)
            continue
        np.testing.assert_array_equal(a.update(pk, qk, Fk), b.update(pk, qk, Fk))


@fuzz()
@given(mass=NUMBER, com=vectors(3),
       inertia=st.one_of(hnp.arrays(float, (3, 3), elements=NUMBER),
                         hnp.arrays(float, st.sampled_from([(3,), (2, 2)]), elements=NUMBER)))
def test_payloads_answer_or_refuse(mass, com, inertia):
    pl = clean(lambda: PayloadInertia(mass, com, inertia))
    if pl is not None:
        assert pl.mass > 0 and finite(pl.com) and finite(pl.inertia)
        assert np.linalg.eigvalsh(pl.inertia).min() > 0


@fuzz(30)
@given(n=st.integers(0, 12), F=hnp.arrays(float, st.integers(0, 12).map(lambda n: (n, 6)), elements=NUMBER),
       method=st.sampled_from(["joint", "sequential", "consistent", "best"]), motion=st.floats(0, 1))
def test_identify_answers_or_refuses(n, F, method, motion):
    k = len(F)
    rng = np.random.default_rng(n)
    R = np.array([pin.rpy.rpyToMatrix(*rng.uniform(-0.4, 0.4, 3)) for _ in range(k)]).reshape(k, 3, 3)
    v, a = motion * rng.normal(size=(k, 6)), motion * rng.normal(size=(k, 6))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentifiabilityWarning)
        res = clean(lambda: identify(R, v, a, F, M_PS, method))
    if res is not None:
        assert res.payload.mass > 0 and finite(res.pi) and finite(res.force_bias) and finite(res.torque_bias)


# --- files -------------------------------------------------------------------------------------------


def _good_log_rows(n=24):
    rows = []
    for k in range(n):
        t = 0.004 * k
        c, s = math.cos(0.05 * k), math.sin(0.05 * k)
        rows.append([t, 0.01 * s, 0.0, 2.8, c, s, 0.0, 0.0, 1.0, 0.5, -780.0 + k, 0.1, 0.2, 0.0])
    return rows


def _csv_text(header, rows) -> str:
    return "\n".join(",".join(row) for row in [list(header), *rows]) + "\n"


@st.composite
def mangled(draw, header, rows):
    """A CSV (``header``, ``rows`` of numbers) as bytes, with a few realistic corruptions -- or none."""
    rows = [[f"{x:.12g}" for x in r] for r in rows]
    header = list(header)
    for _ in range(draw(st.integers(0, 3))):
        what = draw(st.sampled_from(["cell", "drop-column", "short-row", "swap-rows", "blank", "extra-column"]))
        r = draw(st.integers(0, len(rows) - 1))
        if what == "cell" and rows[r]:
            c = draw(st.integers(0, len(rows[r]) - 1))
            rows[r][c] = draw(st.sampled_from(["nan", "", "abc", "1e400", "-inf", "1,5", "0x10", " 3 ", "\u0663",
                                                "1e308", "-0", "TRUE"]))
        elif what == "drop-column" and header:
            c = draw(st.integers(0, len(header) - 1))
            header.pop(c)
            rows = [row[:c] + row[c + 1:] for row in rows]
        elif what == "short-row" and rows[r]:
            rows[r] = rows[r][: draw(st.integers(0, len(rows[r]) - 1))]
        elif what == "swap-rows" and r + 1 < len(rows):
            rows[r], rows[r + 1] = rows[r + 1], rows[r]
        elif what == "blank":
            rows.insert(r, [])
        elif what == "extra-column":
            header.append("note")
            rows = [row + ["x"] for row in rows]
    text = _csv_text(header, rows)
    data = text.encode()
    if draw(st.booleans()):
        data = b"\xef\xbb\xbf" + data  # Excel's byte-order mark
    enc = draw(st.sampled_from(["utf-8", "utf-8", "utf-8", "crlf", "latin-1-byte", "utf-16", "truncate", "empty"]))
    if enc == "crlf":
        data = data.replace(b"\n", b"\r\n")
    elif enc == "latin-1-byte":
        at = draw(st.integers(0, len(data) - 1))
        data = data[:at] + b"\xe9" + data[at:]
    elif enc == "utf-16":
        data = text.encode("utf-16")
    elif enc == "truncate":
        data = data[: draw(st.integers(0, len(data)))]
    elif enc == "empty":
        data = b""
    return data


def mangled_csv():
    return mangled(LOG_COLUMNS, _good_log_rows())


def _log_is_sane(log):
    assert finite(log.t) and (np.diff(log.t) > 0).all() and len(log.t) >= 2
    assert finite(log.position) and finite(log.wrench)
    np.testing.assert_allclose(np.linalg.norm(log.quaternion, axis=1), 1.0, atol=1e-12)


@fuzz(60)
@given(data=mangled_csv())
def test_csv_logs_read_or_are_refused_naming_the_place(tmp_path_factory, data):
    path = tmp_path_factory.mktemp("csv") / "log.csv"
    path.write_bytes(data)
    try:
        log = read_sensor_log(path)
    except InputFileError as exc:
        assert str(path) in str(exc)
        return
    _log_is_sane(log)


PARQUET_TYPES = ["float64", "float32", "int64", "bool", "string", "timestamp", "duration", "null", "nan"]


@fuzz(30)
@given(types=st.lists(st.sampled_from(PARQUET_TYPES), min_size=14, max_size=14), rows=st.integers(0, 30),
       drop=st.one_of(st.none(), st.sampled_from(LOG_COLUMNS)), suffix=st.sampled_from([".parquet", ".PARQUET"]))
def test_parquet_logs_read_or_are_refused(tmp_path_factory, types, rows, drop, suffix):
    import pyarrow as pa
    import pyarrow.parquet as pq

    good = np.array(_good_log_rows(30))[:rows]
    cols = {}
    for k, (name, typ) in enumerate(zip(LOG_COLUMNS, types, strict=True)):
        if name == drop:
            continue
        v = good[:, k] if len(good) else np.zeros(0)
        if name != "t" and typ in ("timestamp", "duration"):
            typ = "float64"
        cols[name] = {
            "float64": lambda v=v: pa.array(v),
            "float32": lambda v=v: pa.array(v.astype(np.float32)),
            "int64": lambda v=v: pa.array(np.round(v * 1000).astype(np.int64)),
            "bool": lambda v=v: pa.array(v > 0),
            "string": lambda v=v: pa.array([f"{x}" for x in v]),
            "timestamp": lambda v=v: pa.array((v * 1e9).astype("datetime64[ns]")),
            "duration": lambda v=v: pa.array((v * 1e9).astype("timedelta64[ns]")),
            "null": lambda v=v: pa.nulls(len(v), pa.float64()),
            "nan": lambda v=v: pa.array(np.where(np.arange(len(v)) == len(v) // 2, np.nan, v)),
        }[typ]()
    path = tmp_path_factory.mktemp("pq") / f"log{suffix}"
    pq.write_table(pa.table(cols), path)
    try:
        log = read_sensor_log(path)
    except InputFileError as exc:
        assert str(path) in str(exc) and "line" not in str(exc)  # a Parquet file has rows
        return
    _log_is_sane(log)


JSON_VALUES = st.recursive(st.one_of(st.none(), st.booleans(), st.floats(allow_nan=False), st.integers(-5, 5),
                                     st.text(max_size=4)),
                           lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                   st.dictionaries(st.text(max_size=3), inner, max_size=3)),
                           max_leaves=10)


@fuzz(60)
@given(edits=st.dictionaries(st.sampled_from(["mass", "com", "inertia", "force_bias", "torque_bias"]),
                             st.one_of(JSON_VALUES, st.sampled_from([[0, 0, 0], [1, 2], [[1, 0, 0], [0, 1, 0]],
                                                                     [[1, 0.1, 0], [0, 1, 0], [0, 0, 1]], -1.0]))),
       drop=st.lists(st.sampled_from(["mass", "com", "inertia", "force_bias"]), max_size=2))
def test_payload_json_loads_or_is_refused(tmp_path_factory, edits, drop):
    doc = {**BODY.to_dict(), "force_bias": [1, 2, 3], "torque_bias": [0, 0, 0], **edits}
    for key in drop:
        doc.pop(key, None)
    path = tmp_path_factory.mktemp("json") / "p.json"
    path.write_text(json.dumps(doc))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            pl, fb, tb = load_payload(path)
        except InputFileError as exc:
            assert str(path) in str(exc)
            return
    assert pl.mass > 0 and finite(pl.com) and finite(pl.inertia) and finite(fb) and finite(tb)
    assert fb.shape == tb.shape == (3,)


# --- the command line ----------------------------------------------------------------------------------

WORDS = st.sampled_from(["nan", "inf", "-inf", "-1", "0", "1e308", "1e-300", "abc", "", "0.5", "2", "-0"])


def run_cli(argv) -> tuple[int, str]:
    err, out = io.StringIO(), io.StringIO()
    with redirect_stderr(err), redirect_stdout(out), warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentifiabilityWarning)
        code = main(argv)
    return code, err.getvalue()


def _assert_clean_exit(code, err):
    assert code in (0, 2), (code, err)
    if code == 2:
        lines = [x for x in err.splitlines() if not x.startswith("rss-pin: warning:")]
        assert len(lines) == 1 and "error:" in lines[0], err
    assert "Traceback" not in err


_real_log = []


def real_log_rows():
    """A real synthetic sensor log: the first 6 s of the dynamic program."""
    if not _real_log:
        from rss_pin.zerog.synthetic import Program, dynamic_program, make_log, ur20_payload

        P = platform("slide")
        head = Program("head", 6.0, dynamic_program(P).offsets, P)
        log = make_log(P, ur20_payload(P), head, seed=3)
        _real_log.append(np.column_stack([log.t, log.position, log.quaternion, log.wrench]))
    return _real_log[0]


def inputs():
    """Each command's input file: (header, rows) it accepts as it is."""
    P = platform("slide")
    mid = 0.5 * (P.length_min + P.length_max)
    return {
        "poses": (("x", "y", "z", "roll", "pitch", "yaw"), [[0.0] * 6, [0.01, -0.02, 0.03, 0.01, 0.0, 0.02]]),
        "legs": (tuple(f"l{i}" for i in range(1, 7)), [mid, mid + 0.01]),
        "twist": (("t", "vx", "vy", "vz", "wx", "wy", "wz"),
                  [[0, 0.02, 0, 0, 0, 0, 0], [0.02, 0, 0.01, 0, 0, 0, 0.01]]),
        "wrench": (("t", "fx", "fy", "fz", "tx", "ty", "tz"), [[0, 10, 0, 0, 0, 0, 0], [0.02, 0, 5, 0, 0, 1, 0]]),
        "log": (LOG_COLUMNS, real_log_rows()),
    }


COMMAND_INPUT = {"ik": "poses", "fk": "legs", "simulate": "twist", "identify": "log", "compensate": "log"}


@st.composite
def cli_argv(draw, folder):
    """A command line of one of the commands that read input: its input file mangled (or not), and
    hostile values in its flags (or not)."""
    cmd = draw(st.sampled_from(["identify", "compensate", "ik", "fk", "simulate", "describe", "workspace",
                                "synthetic-log"]))
    kind = COMMAND_INPUT.get(cmd)
    if cmd == "simulate":
        kind = draw(st.sampled_from(["twist", "wrench"]))
    if kind:
        header, rows = inputs()[kind]
        data = draw(mangled(header, rows)) if draw(st.booleans()) else _csv_text(
            header, [[f"{x:.12g}" for x in r] for r in rows]).encode()
        (folder / "in.csv").write_bytes(data)
    src = str(folder / "in.csv")
    plat = draw(st.sampled_from(["slide", "slide", "rotary", "slyde", str(folder / "none.urdf"), src]))
    out = draw(st.sampled_from([str(folder / "out.csv"), str(folder / "out.csv"), str(folder),
                                str(folder / "no" / "dir" / "o.csv"), str(folder / "out.PARQUET"),
                                str(folder / "out.txt"), str(folder / "out")]))
    if cmd == "describe":
        argv = [cmd, plat, *draw(st.sampled_from([[], ["--json"]]))]
    elif cmd in ("ik", "fk"):
        # a file, or the numbers on the command line (hostile ones, angles in degrees), printed or written
        numbers = draw(st.lists(st.one_of(WORDS, st.sampled_from(["0", "0.01", "2.6", "30", "-400"])), min_size=1,
                                max_size=7))
        if cmd == "ik":
            given = ["--poses", src] if draw(st.booleans()) else ["--pose", *numbers]
        else:
            given = ["--legs", src] if draw(st.booleans()) else ["--legs", *numbers]
        argv = [cmd, plat, *given, *(["--out", out] if draw(st.booleans()) else [])]
    elif cmd == "workspace":
        argv = [cmd, plat, "--pose", *draw(st.lists(st.one_of(WORDS, st.just("0")), min_size=6, max_size=6))]
    elif cmd == "simulate":
        argv = [cmd, plat, "--duration", draw(st.sampled_from(["0.05", "0.05", "0", "nan", "1e308", "-1"])),
                "--dt", draw(st.sampled_from(["0.004", "0.004", "0", "1e-300", "100", "inf"])), "--out", out,
                f"--{kind}-file", draw(st.sampled_from([src, src, str(folder / "none.csv")]))]
    elif cmd == "identify":
        argv = [cmd, src, "--json", out, "--method", draw(st.sampled_from(["joint", "sequential", "consistent"]))]
    elif cmd == "compensate":
        argv = [cmd, src, "--payload", draw(st.sampled_from([str(folder / "p.json"), str(folder / "p.json"), src])),
                "--out", out]
    else:
        argv = [cmd, "--duration", draw(st.sampled_from(["0.5", "0", "nan", "1e308"])),
                "--rate", draw(st.sampled_from(["250", "0", "-5", "1e308"])), "--out", out]
    if cmd in ("identify", "compensate"):
        flag = draw(st.sampled_from([None, None, "--sensor-xyz", "--sensor-rpy", "--force-limit", "--torque-limit"]))
        if flag in ("--sensor-xyz", "--sensor-rpy"):
            argv += [flag, *draw(st.lists(st.one_of(WORDS, st.just("0")), min_size=3, max_size=3))]
        elif flag:
            argv += [flag, draw(WORDS)]
    return argv


@fuzz(60)
@given(data=st.data(), payload=st.one_of(JSON_VALUES, st.just(BODY.to_dict())))
def test_the_cli_exits_0_or_2_with_one_line(tmp_path_factory, data, payload):
    folder = tmp_path_factory.mktemp("cli")
    (folder / "p.json").write_text(json.dumps(payload))
    argv = data.draw(cli_argv(folder))
    code, err = run_cli(argv)
    event(f"{argv[0]} exit {code}")
    _assert_clean_exit(code, err)


CONFIG_KEYS = ["rate", "duration", "delay", "servo_lag", "seed", "compensation", "noise", "payload", "strategy",
               "orbit", "chaser.mass", "chaser.inertia", "chaser.velocity", "target.mass", "contact.stiffness",
               "contact.damping", "contact.gap", "contact.offset", "contact.law", "contact.friction", "lab", "bogus"]
CONFIG_VALUES = st.one_of(HOSTILE, st.sampled_from([-1, 0, 1e9, "abc", None, [], [1, 2], {"a": 1}, True, 3]),
                          st.lists(HOSTILE, min_size=1, max_size=6))


@fuzz(10)
@given(key=st.sampled_from(CONFIG_KEYS), value=CONFIG_VALUES)
def test_dock_configs_run_or_are_refused(tmp_path_factory, key, value):
    """A docking config with one hostile value: ConfigError naming the key, or a short run whose
    log is finite."""
    import yaml

    folder = tmp_path_factory.mktemp("dock")
    doc = {"duration": 0.3, "contact": {"gap": 0.005}}
    where = doc
    *parents, last = key.split(".")
    for p in parents:
        where = where.setdefault(p, {})
    where[last] = value
    cfg = folder / "c.yaml"
    cfg.write_text(yaml.safe_dump(doc).replace(".nan", ".nan").replace("inf", "inf"))
    code, err = run_cli(["dock", str(cfg), "--out", str(folder / "d.csv"), "--json", str(folder / "d.json")])
    event(f"exit {code}")
    _assert_clean_exit(code, err)
    if code == 2:
        assert last in err or "yaml" in err.lower(), err
    else:
        data = np.loadtxt(folder / "d.csv", delimiter=",", skiprows=1)
        assert finite(data)


def test_the_fuzz_properties_would_catch_a_traceback():
    """The harness itself: an exception that is not an RssPinError fails ``clean``, and a second
    line on stderr fails the CLI check."""
    with pytest.raises(ZeroDivisionError):
        clean(lambda: 1 / 0)
    with pytest.raises(AssertionError):
        _assert_clean_exit(2, "rss-pin: error: one\nTraceback (most recent call last):\n")
    with pytest.raises(AssertionError):
        _assert_clean_exit(1, "")
