"""The lab runtime against the emulated lab, each its own process on 127.0.0.1 (free ports): a
contact run, packet loss with duplicates and reordering, a sequence of faults with their holds and
resumes, SIGTERM and kill -9. In each: no command beyond a position, speed or acceleration limit,
the right hold at the right tick, and a log readable to its last part."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from rss_pin.hardware.config import PLATFORMS, defaults, lab_config, set_realtime
from rss_pin.hardware.protocol import pack_operator
from rss_pin.hardware.runlog import read_run_log
from rss_pin.simulator.lab import load_lab
from rss_pin.simulator.loop import Docking

#: keeps real time: run alone, after the tests that share the cores (make test)
pytestmark = pytest.mark.serial

PY = [sys.executable, "-m", "rss_pin.cli"]
TIMEOUT = 90  # s: no process of a test lives longer
WATCHDOG = 25


def free_ports(n: int) -> list[int]:
    socks = []
    for _ in range(n):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind(("127.0.0.1", 0))
        socks.append(s)
    ports = [s.getsockname()[1] for s in socks]
    for s in socks:
        s.close()
    return ports


def write_config(tmp_path: Path, **over) -> Path:
    """A lab configuration on free ports whose emulated chaser already stands at the docking
    start (no long move), with a short tare."""
    c = defaults()
    ports = iter(free_ports(7))
    for p in PLATFORMS:
        c["sensors"][p]["port"] = next(ports)
        c["drives"][p]["port"] = next(ports)
    c["operator"]["chaser"], c["operator"]["target"] = next(ports), next(ports)
    c["control"]["port"] = next(ports)
    d = Docking({**c["docking"], "rate": c["rate"]}, lab=load_lab(), prepare=False)
    c["emulator"]["start_aux"]["slide"] = float(d.prepare_aux["chaser"])
    c["tare_samples"] = 25
    # the tests of the loop's machinery take the compensation that needs no probe and no calibration
    # touch (the default, model, measures the lab first: test_a_default_run_measures_the_lab_then_docks)
    c["docking"]["compensation"] = "passivity"
    # this shared 2-core machine stalls a process for tens of ms now and then (seen in both the
    # runtime and the emulator; CI's loaded machine stalled the emulator past 40 ms in both runs of
    # the faults test, 517 missed deadlines in one): the watchdogs wait 25 ticks (100 ms) here, 3 by
    # default
    c["watchdog_ticks"] = WATCHDOG
    c["lateness_ticks"] = None  # (and such a stall's late ticks run back to back: a test of it says so)
    c["realtime"] = 10  # SCHED_FIFO where the system allows it (CI runs as root), else a line and on
    # and such a stall, late setpoints and their catch-up, must not pass for a lost drive or a
    # sensor at its range where a test is about something else: wider than the defaults
    for p in PLATFORMS:
        c["drives"][p]["max_following_error"] = [0.05] * 7
        c["sensors"][p]["counts_per_force"] = c["sensors"][p]["counts_per_torque"] = 1e5
        c["sensors"][p]["range"] = [2e4] * 3 + [5e3] * 3
    for key, value in over.items():
        node = c
        *path, last = key.split(".")
        for k in path:
            node = node[k]
        node[last] = value
    path = tmp_path / "lab.yaml"
    path.write_text(yaml.safe_dump(c, sort_keys=False))
    lab_config(path)  # a bad test configuration fails here, not in a subprocess
    return path


class Proc:
    """A subprocess whose output lines are collected by a thread; killed at exit whatever happens."""

    def __init__(self, args, cwd):
        self.p = subprocess.Popen(args, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                  env={**os.environ, "PYTHONUNBUFFERED": "1"})
        self.lines: list[str] = []
        self.t = threading.Thread(target=self._read, daemon=True)
        self.t.start()

    def _read(self):
        for line in self.p.stdout:
            self.lines.append(line.rstrip("\n"))

    def wait_line(self, text: str, timeout: float = 30.0, start: int = 0) -> int:
        """Index of the first line from ``start`` on holding ``text``; fails after ``timeout`` s."""
        t_end = time.monotonic() + timeout
        while time.monotonic() < t_end:
            for i in range(start, len(self.lines)):
                if text in self.lines[i]:
                    return i
            if self.p.poll() is not None and not self.t.is_alive():
                break
            time.sleep(0.01)
        pytest.fail(f"no line with {text!r} within {timeout} s; output:\n" + "\n".join(self.lines))

    def wait(self, timeout: float = TIMEOUT) -> int:
        rc = self.p.wait(timeout)
        self.t.join(5)
        return rc

    def signal(self, sig):
        self.p.send_signal(sig)

    def close(self):
        if self.p.poll() is None:
            self.p.kill()
            self.p.wait(10)


@pytest.fixture
def lab(tmp_path):
    """``start(config)`` -> the emulator serving it; every process is gone at the test's end."""
    procs = []

    def start(cfg: Path, *args) -> Proc:
        em = Proc([*PY, "lab", "emulate", str(cfg), "--duration", str(TIMEOUT), *args], tmp_path)
        procs.append(em)
        em.wait_line("emulating the lab")
        return em

    def runtime(cfg: Path, log: Path, duration: float, *args) -> Proc:
        rt = Proc([*PY, "lab", "run", str(cfg), "--log", str(log), "--duration", str(duration),
                   "--json", str(log.with_suffix(".json")), *args], tmp_path)
        procs.append(rt)
        return rt

    yield start, runtime
    for p in procs:
        p.close()


def launch(lab, tmp_path: Path, duration: float, *args, **over) -> tuple[Path, Path, Proc]:
    """A configuration (``write_config`` with ``over``), the emulator serving it and a lab run of
    ``duration`` s logging to ``run.parquet``: ``(config, log, runtime)``."""
    start, runtime = lab
    cfg = write_config(tmp_path, **over)
    start(cfg)
    log = tmp_path / "run.parquet"
    return cfg, log, runtime(cfg, log, duration, *args)


def assert_within_limits(cols: dict, config: dict) -> None:
    """Every command of the log within its axis' range, speed and acceleration (the stream's
    differences at the loop's period, as the drives interpolate it)."""
    dt = 1.0 / config["rate"]
    lab = load_lab(config["layout"])
    for side in (lab.chaser, lab.target):
        P, d = side.platform, config["drives"][side.platform.name]
        q = np.column_stack([cols[f"{P.name}_aux"]] + [cols[f"{P.name}_l{i}"] for i in range(1, 7)])
        lo, hi = np.r_[P.aux.lower, P.length_min], np.r_[P.aux.upper, P.length_max]
        assert (q >= lo - 1e-9).all() and (q <= hi + 1e-9).all(), P.name
        v = np.diff(q, axis=0) / dt
        a = np.diff(v, axis=0) / dt
        assert (np.abs(v) <= np.asarray(d["max_velocity"]) * (1 + 1e-6) + 1e-9).all(), (P.name, np.abs(v).max(0))
        assert (np.abs(a) <= np.asarray(d["max_acceleration"]) * (1 + 1e-6) + 1e-9).all(), (P.name, np.abs(a).max(0))


def control(cfg: Path, word: str) -> None:
    c = lab_config(cfg)["control"]
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.sendto(word.encode(), (c["host"], c["port"]))


def resume_until(cfg: Path, stopped: threading.Event, every: float = 0.01) -> None:
    """Send ``resume`` every ``every`` s until ``stopped`` is set; at a SCHED_FIFO priority above
    the runtime's where the system allows it, so that this test's own stalls do not decide when
    they arrive."""
    set_realtime(20)  # this thread only (Linux); at normal priority where refused
    while not stopped.wait(every):
        control(cfg, "resume")


@pytest.mark.realtime
def test_the_run_receives_no_bias_of_the_tared_sensors(lab, tmp_path):
    """Biased, noisy sensors (4-6 N of bias): the tare finds the biases and the run's compensators
    take them off (the run's loop is built at the tare's start, the biases given at the run's), so
    that between the launch and any contact each spacecraft receives no force but the noise's: the
    median of its sensed force is within 0.3 N of zero (a bias left in moves every tick; a stall of
    this shared machine moves a few, as the drives catch up after it, and CI's moved the mean 0.8 N)."""
    from rss_pin.hardware.runtime import LAUNCH

    cfg, log, rt = launch(lab, tmp_path, 2.0, **{"docking.noise": True, "tare_samples": 100})
    assert rt.wait() in (0, 3), "\n".join(rt.lines)
    cols, meta, events, summary = read_run_log(log)
    assert summary["fault"] is None, summary["holds"]
    run = cols["mode"] == 2
    t = cols["t"][run] - cols["t"][run][0]
    coast = t > LAUNCH + 0.1  # (the chaser 2.5-7.5 cm from the face: no contact yet)
    assert coast.sum() > 100
    for s in ("chaser", "target"):
        assert abs(np.median(cols[f"{s}_fx"][run][coast])) < 0.3, s  # without the biases: 3.8 and 5.1 N


@pytest.mark.realtime
@pytest.mark.alone  # (pinned to a core, its passivity's e <= 1 to 1e-4: a neighbour's load moved it to 1.0005)
def test_contact_run_then_sigterm(lab, tmp_path):
    """A docking over the network: the spacecraft launch, touch and part; SIGTERM while they move
    stops both platforms within their limits and closes the log. The loop runs on the CPU it was
    given, and the log says so."""
    cpu = max(os.sched_getaffinity(0))
    cfg, log, rt = launch(lab, tmp_path, 30.0, cpus=[cpu])
    i = rt.wait_line("tared")
    time.sleep(4.0)  # (the launch, 2 s of approach, the contact: parted 3.2 s after the tare)
    rt.signal(signal.SIGTERM)
    assert rt.wait() == 0, "\n".join(rt.lines)
    cols, meta, events, summary = read_run_log(log)
    assert summary["ended"] == "SIGTERM" and summary["fault"] is None
    if os.geteuid() == 0:  # the priority asked for was granted, and the log says so
        assert meta["realtime"] == meta["config"]["realtime"] == 10
    assert meta["cpus"] == meta["config"]["cpus"] == [cpu]
    assert [e["event"] for e in events][-3:] == ["stop", "held", "end"]  # (told to stop: no hold)
    # the loop's timing in the summary is the log's: its latest wake-up, and the commands sent
    # after the drives' transport delay had passed (compute + lateness: sent since the deadline)
    assert summary["lateness_max_us"] == pytest.approx(cols["lateness"].max() * 1e6, abs=1e-3)
    sent = cols["compute"] + cols["lateness"]
    assert summary["commands_late_at_drives"] == int((sent > meta["config"]["docking"]["delay"] + 1e-12).sum())
    assert_within_limits(cols, meta["config"])
    run = cols["mode"] == 2
    # a row has the spacecraft's state at its time, before the tick's step: at rest in the run's
    # first (the tare's last tick) and in its first step's, moving from the next on (the launch)
    first = np.flatnonzero(run)[0]
    for k in (first, first + 1):
        assert cols["chaser_vx"][k] == cols["target_vx"][k] == cols["energy"][k] == 0.0, k
    assert cols["chaser_vx"][first + 2] > 0.0 and cols["energy"][first + 2] > 0.0
    # the contact: the target was pushed along +x, the chaser slowed, momentum kept to a few percent
    m_c, m_t = meta["config"]["docking"]["chaser"]["mass"], meta["config"]["docking"]["target"]["mass"]
    vc, vt = cols["chaser_vx"][run], cols["target_vx"][run]
    assert vt[-1] > 0.02 and vc[-1] < 0.03, (vc[-1], vt[-1])
    p = m_c * vc + m_t * vt
    assert abs(p[-1] - m_c * 0.05) < 0.05 * m_c * 0.05, p[-1]
    # the docking's figures in the summary, from the run's rows (passivity, these tests' compensation,
    # keeps the contact's energy from growing: e <= 1 to the network's rounding)
    dock = summary["docking"]
    assert summary["units"]["compute_p99_us"] == "us" and dock["units"]["momentum_after"] == "kg m/s"
    assert 0.5 < dock["restitution"] <= 1.0 + 1e-4 and dock["restitution_ideal"] == pytest.approx(0.8485, abs=1e-3)
    assert dock["momentum_after"] == pytest.approx(dock["momentum_before"], rel=0.05)
    assert dock["lever_chaser"][0] > 1.0 and dock["normal"] == pytest.approx([1.0, 0.0, 0.0], abs=1e-3)
    held = cols["mode"] == 4
    assert held.any() and np.ptp(cols["chaser_x"][held]) == 0.0  # the spacecraft frozen in the hold
    assert i >= 0


@pytest.mark.realtime
def test_a_stalled_loop_counts_its_late_commands_and_keeps_every_limit(lab, tmp_path):
    """The runtime stopped (SIGSTOP) for 60 ms mid-run, then let go: the ticks it owes run back to
    back, their commands reach the drives after the transport delay -- counted in the summary as
    the log gives them, the stall its latest wake-up -- and every command stays within its axis'
    limits through the drives' catch-up; the run ends at SIGTERM, not in a fault's hold."""
    cfg, log, rt = launch(lab, tmp_path, 30.0)
    rt.wait_line("tared")
    time.sleep(0.5)
    rt.signal(signal.SIGSTOP)
    time.sleep(0.06)
    rt.signal(signal.SIGCONT)
    time.sleep(1.0)
    rt.signal(signal.SIGTERM)
    assert rt.wait() == 0, "\n".join(rt.lines)
    cols, meta, events, summary = read_run_log(log)
    assert summary["ended"] == "SIGTERM" and summary["fault"] is None, summary["holds"]
    assert_within_limits(cols, meta["config"])
    assert summary["lateness_max_us"] == pytest.approx(cols["lateness"].max() * 1e6, abs=1e-3)
    assert summary["lateness_max_us"] > 40e3  # (the 60 ms stop, less the tick it began in)
    late = int((cols["compute"] + cols["lateness"] > meta["config"]["docking"]["delay"] + 1e-12).sum())
    assert summary["commands_late_at_drives"] == late >= 5  # (a tick owed every 4 ms of it)
    assert any("commands past the drives' 4 ms delay" in line for line in rt.lines), rt.lines[-3:]


@pytest.mark.realtime
def test_a_loop_late_beyond_lateness_ticks_holds(lab, tmp_path):
    """The same 60 ms stop with ``lateness_ticks: 5``: the first tick after it holds, naming how
    late it woke -- the drives had run on for 5 periods and stopped on their own, and the sensors
    read that stop -- and the ramp brings the platforms to rest within every limit."""
    cfg, log, rt = launch(lab, tmp_path, 30.0, lateness_ticks=5)
    rt.wait_line("tared")
    time.sleep(0.5)
    rt.signal(signal.SIGSTOP)
    time.sleep(0.06)
    rt.signal(signal.SIGCONT)
    i = rt.wait_line("hold: the loop: a tick woke ")
    assert "ms late, beyond lateness_ticks 5 (20 ms)" in rt.lines[i], rt.lines[i]
    rt.wait_line("held, the platforms at rest", start=i)
    rt.signal(signal.SIGTERM)
    assert rt.wait() == 3, "\n".join(rt.lines)
    cols, meta, events, summary = read_run_log(log)
    assert summary["fault"].startswith("the loop: a tick woke "), summary["holds"]
    hold = [e for e in events if e["event"] == "hold"][0]
    k = int(np.flatnonzero(cols["t"] >= hold["t"] - 1e-9)[0])
    limit = 5 / meta["config"]["rate"]
    assert cols["lateness"][k] > limit and (cols["lateness"][:k] <= limit).all()
    assert_within_limits(cols, meta["config"])


@pytest.mark.realtime
def test_a_resume_takes_the_loop_built_at_rest_out_of_the_schedule(lab, tmp_path, monkeypatch):
    """A held run builds the loop its resume takes where the platforms have come to rest, after a
    tick, at normal priority, and the schedule takes up again from the build's end: a build slowed
    to 400 ms here makes no tick after it late, where one made in the resume's tick woke the ticks
    after it that late -- past ``lateness_ticks`` 50 (200 ms, beyond this machine's stalls), a
    hold. The resume builds nothing more, and the run goes on to its end."""
    from rss_pin.hardware import runtime as R

    start, _ = lab
    cfg = write_config(tmp_path, lateness_ticks=50)
    start(cfg)
    builds, in_tick, lines = [], [], []
    _tick, _prepare_run = R.LabRuntime._tick, R.LabRuntime._prepare_run

    def tick(self, *a):
        in_tick.append(True)
        try:
            return _tick(self, *a)
        finally:
            in_tick.pop()

    def prepare(self, q):
        _prepare_run(self, q)
        time.sleep(0.4)  # (a slow build)
        builds.append({"mode": R.MODES[self.mode], "in_tick": bool(in_tick), "policy": os.sched_getscheduler(0),
                       "q": {s: np.array(v) for s, v in q.items()}})

    monkeypatch.setattr(R.LabRuntime, "_tick", tick)
    monkeypatch.setattr(R.LabRuntime, "_prepare_run", prepare)
    log = tmp_path / "run.parquet"
    th = threading.Thread(target=R.run_lab, args=(str(cfg), log, 3.0), kwargs={"out": lambda x, **k: lines.append(x)})
    th.start()

    def wait_line(text, start=0, timeout=30.0):
        t_end = time.monotonic() + timeout
        while time.monotonic() < t_end:
            for i in range(start, len(lines)):
                if text in lines[i]:
                    return i
            time.sleep(0.01)
        pytest.fail(f"no line with {text!r}: " + "\n".join(lines))

    i = wait_line("tared")
    time.sleep(0.3)
    c = lab_config(cfg)["operator"]
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.sendto(pack_operator([float("nan"), 0, 0, 0, 0, 0]), (c["host"], c["chaser"]))
    i = wait_line("held, the platforms at rest", i)
    control(cfg, "resume")
    wait_line("] resume (after", i)
    th.join(TIMEOUT)
    assert not th.is_alive()
    cols, meta, events, summary = read_run_log(log)
    reasons = [e["reason"] for e in events if e["event"] == "hold"]
    assert reasons[0].startswith("operator input chaser: not finite") and len(reasons) == 1, reasons
    assert [e["reason"] for e in events if e["event"] == "stop"] == ["stop: end of run"]  # (a clean end)
    assert summary["holds"] == [{"t": h["t"], "reason": h["reason"]} for h in events if h["event"] == "hold"]
    # two builds, both at normal priority: the move's, before the schedule, and the held run's, where
    # it stood, after a tick
    assert [(b["mode"], b["in_tick"], b["policy"]) for b in builds] == [("move", False, os.SCHED_OTHER),
                                                                       ("held", False, os.SCHED_OTHER)], builds
    held = next(e for e in events if e["event"] == "held")
    k = int(np.flatnonzero(cols["t"] >= held["t"] - 1e-9)[0])
    lab_ = load_lab(meta["config"]["layout"])
    for s in ("chaser", "target"):
        name = getattr(lab_, s).platform.name
        np.testing.assert_array_equal(builds[1]["q"][s], [cols[f"{name}_aux"][k]]
                                      + [cols[f"{name}_l{j}"][k] for j in range(1, 7)])
    # the tick after the build woke on the schedule it took up again, not 400 ms late
    assert cols["lateness"][k + 1] < 0.02, cols["lateness"][k - 1:k + 4]
    assert summary["ended"] == "end of run"
    assert_within_limits(cols, meta["config"])


@pytest.mark.realtime
def test_live_view_beside_a_lab_run(lab, tmp_path):
    """``lab run --view``: the view answers while the loop runs, and the run ends as it would
    without it (no hold: the view's process takes nothing from the loop's)."""
    import re
    import urllib.request

    cfg, log, rt = launch(lab, tmp_path, 3.0, "--view", "0")
    url = re.search(r"live view at (http://127\.0\.0\.1:\d+)", rt.lines[rt.wait_line("live view at", 60)]).group(1)
    with urllib.request.urlopen(url, timeout=10) as r:
        assert r.status == 200 and "<title>Viser</title>" in r.read().decode()
    assert rt.wait() == 0, "\n".join(rt.lines)
    _, _, _, summary = read_run_log(log)
    assert summary["ended"] == "end of run" and summary["fault"] is None
    assert summary["holds"] == []  # a clean end is no hold


@pytest.mark.realtime
def test_packet_loss_duplicates_reordering(lab, tmp_path):
    """10 % of the lab's datagrams lost, 5 % duplicated, 5 % held back, the sensors noisy and biased:
    the tare finds each bias, every loss, duplicate and reordering is counted, and a hold comes
    exactly on the first tick a stream has been silent for the watchdog's ticks -- never before."""
    cfg, log, rt = launch(lab, tmp_path, 2.0, **{"emulator.faults.loss": 0.1, "emulator.faults.duplicate": 0.05,
                                                 "emulator.faults.reorder": 0.05, "emulator.faults.seed": 3,
                                                 "docking.noise": True, "tare_samples": 100})
    assert rt.wait() in (0, 3), "\n".join(rt.lines)
    cols, meta, events, summary = read_run_log(log)
    assert_within_limits(cols, meta["config"])
    # the tare through lost datagrams and sensor noise: each sensor's bias, the hardware's weight
    # not counted in it (the reading minus the hardware's expected wrench at the pose)
    from rss_pin.simulator.emulator import BIASES

    for s in ("chaser", "target"):
        np.testing.assert_allclose(summary["bias"][s][:3], BIASES[s][:3], atol=0.15)
        np.testing.assert_allclose(summary["bias"][s][3:], BIASES[s][3:], atol=0.05)
    for name, st in summary["streams"].items():
        assert st["rdt_lost"] > 0.05 * st["rdt_received"], (name, st)
        assert st["rdt_stale"] > 0 and st["feedback_stale"] > 0, (name, st)
    age = np.max([cols[f"{p}_{k}"] for p in PLATFORMS for k in ("rdt_age", "fb_age")], axis=0)
    silent = np.flatnonzero(age >= WATCHDOG)
    holds = [e for e in events if e["event"] == "hold" and not e["reason"].startswith("stop")]
    if silent.size == 0:
        assert not holds
    else:
        assert holds and ("no sample for" in holds[0]["reason"] or "no feedback for" in holds[0]["reason"])
        assert cols["t"][silent[0]] == pytest.approx(holds[0]["t"], abs=1e-9)
        assert summary["fault"] == holds[0]["reason"]


@pytest.mark.realtime
def test_faults_holds_and_resumes(lab, tmp_path):
    """One run through every fault: a sensor silent for 150 ms, an RDT status fault, wrong-size and
    bad-CRC datagrams, a NaN operator input, a drive that stops answering. Each is held for its own
    reason; a resume while the fault lasts is refused; one after it continues the run; the garbage
    datagrams, which come while it runs, hold nothing."""
    start, runtime = lab
    garbage = 7.0  # s (after the status's resume: 4.2-4.6 s, 5.7 s with this machine loaded)
    events = [{"kind": "sensor_silent", "target": "slide", "at": 0.5, "duration": 0.15},
              # (its 1.3 s outlast the platforms' stop -- ~0.5 s, 0.8 s when this machine stalls -- so
              # that a resume after the stop still meets the status; its 2.5 s leave the first hold's
              # resume a second, for when this test's process lags the run, as on CI's loaded machine)
              {"kind": "sensor_status", "target": "rotary", "at": 2.5, "duration": 1.3},
              {"kind": "sensor_garbage", "target": "slide", "at": garbage},
              {"kind": "drive_garbage", "target": "rotary", "at": garbage},
              # (late enough for the NaN's hold to come first when this test's process lags the
              # run by a second or more, as on CI's loaded machine)
              {"kind": "drive_silent", "target": "slide", "at": 14.0}]
    # (the faults outlast the watchdogs' 100 ms: at 40 ms, CI's loaded machine stalled the emulator
    # past them in both runs of this test, and the hold that made swallowed the NaN's)
    cfg = write_config(tmp_path, **{"emulator.faults.events": events})
    start(cfg)
    log = tmp_path / "run.parquet"
    rt = runtime(cfg, log, 30.0)
    i = rt.wait_line("hold: sensor slide: no sample for ")
    i = rt.wait_line("held, the platforms at rest", start=i + 1)
    control(cfg, "resume")
    i = rt.wait_line("] resume (after", start=i + 1)
    # resumes while the platforms stop, from a thread that sends one every 10 ms from before the
    # status fault (a resume while running is no command) until they are at rest: a single one
    # sent on the hold's line came too late when this test's process was itself held up for the
    # stop's 0.36 s, on CI's loaded machine beside the two SCHED_FIFO processes
    stopped = threading.Event()
    sender = threading.Thread(target=resume_until, args=(cfg, stopped), daemon=True)
    sender.start()
    i = rt.wait_line("hold: sensor rotary: RDT status 0x00010000", start=i + 1)
    j = rt.wait_line("resume refused: the platforms are still stopping", start=i + 1)
    k = rt.wait_line("held, the platforms at rest", start=i + 1)
    stopped.set()
    sender.join(5)
    assert i < j < k
    i = k
    control(cfg, "resume")  # while the status lasts
    i = rt.wait_line("resume refused: sensor rotary: RDT status", start=i + 1)
    time.sleep(1.3)  # the status is over
    control(cfg, "resume")
    i = rt.wait_line("] resume (after", start=i + 1)
    resumed_at = float(rt.lines[i].split("]")[0].strip("[ s"))
    assert resumed_at < garbage, "\n".join(rt.lines)  # (the garbage comes while the run runs)
    time.sleep(garbage - resumed_at + 0.3)  # past the garbage datagrams: no hold
    c = lab_config(cfg)["operator"]
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.sendto(pack_operator([float("nan"), 0, 0, 0, 0, 0]), (c["host"], c["chaser"]))
    i = rt.wait_line("hold: operator input chaser: not finite", start=i + 1)
    i = rt.wait_line("held, the platforms at rest", start=i + 1)
    control(cfg, "resume")
    i = rt.wait_line("] resume (after", start=i + 1)
    i = rt.wait_line("hold: drive slide: no feedback for ", start=i + 1, timeout=15)
    time.sleep(0.2)
    rt.signal(signal.SIGTERM)
    assert rt.wait() == 3, "\n".join(rt.lines)  # it ended in a fault's hold
    cols, meta, evs, summary = read_run_log(log)
    reasons = [e["reason"] for e in evs if e["event"] == "hold"]
    assert len(reasons) == 4, reasons  # (the garbage datagrams make none)
    at = np.searchsorted(cols["t"], garbage)
    assert (cols["mode"][at - 25:at + 50] == 2).all()  # they came while it ran (from 100 ms before to 200 after)
    assert summary["streams"]["slide"]["rdt_bad_size"] >= 2  # one short, one long
    assert summary["streams"]["rotary"]["feedback_bad"] >= 2  # one short, one with a bad CRC
    assert summary["fault"].startswith("drive slide: no feedback")
    assert_within_limits(cols, meta["config"])
    # a hold is never left by itself: every change from held to running follows a resume
    mode = cols["mode"]
    resumed = np.flatnonzero((mode[1:] == 2) & (mode[:-1] == 4)) + 1
    assert len(resumed) == 3 == sum(e["event"] == "resume" for e in evs)


@pytest.mark.realtime
def test_a_following_error_beyond_its_limit_holds_at_the_tick_after_its_feedback(lab, tmp_path):
    """The emulated drives follow the commanded stream after the transport delay, through a servo
    lag of 10 ms: with a following-error limit of 20 um on the slide's axes, the launch's motion
    passes it. The run holds for that reason at the first tick whose logged following error (the
    newest feedback's, against the stream at its time less the delay) is beyond it -- not before,
    not later -- and the platforms stop within their limits."""
    # (the launch passes the limit within its first ticks; the run then stays held to its end)
    cfg, log, rt = launch(lab, tmp_path, 2.0, **{"drives.slide.max_following_error": [2e-5] * 7,
                                                   "docking.servo_lag": 0.01})
    assert rt.wait() == 3, "\n".join(rt.lines)  # ended in a fault's hold
    cols, meta, events, summary = read_run_log(log)
    assert summary["fault"].startswith("drive slide: following error "), summary["holds"]
    assert " beyond 2e-05" in summary["fault"]
    first = int(np.argmax(cols["slide_following_error"] > 2e-5))
    assert cols["slide_following_error"][first] > 2e-5
    assert summary["holds"][0]["t"] == pytest.approx(cols["t"][first], abs=1e-9)
    assert (cols["mode"][:first] != 3).all() and cols["mode"][first + 1] == 3  # stopping from the next tick
    assert_within_limits(cols, meta["config"])


def test_operator_and_control_datagrams_are_read_in_the_wait_or_at_a_tick_after_none(tmp_path):
    """Between ticks (``_receive(now, True)``) the runtime reads the operators' and the control
    socket's datagrams as they arrive and keeps them for the next tick, which acts on them once;
    the read at a deadline (``False``) leaves them, unless no wait came before it (the loop behind
    its schedule passes ``True`` then: a late loop still hears ``stop`` and the operators)."""
    from rss_pin.hardware.runtime import LabRuntime

    cfg = lab_config(write_config(tmp_path))
    rt = LabRuntime(cfg, tmp_path / "run.parquet", out=None)
    rt._open()
    try:
        rt._operator_rx, rt._control_rx = {"chaser": [], "target": []}, []
        wrench = [1.0, 2.0, 3.0, 0.1, 0.2, 0.3]
        for waiting in (True, False):
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
                s.sendto(pack_operator(wrench), (cfg["operator"]["host"], cfg["operator"]["target"]))
                s.sendto(b"stop", (cfg["control"]["host"], cfg["control"]["port"]))
            time.sleep(0.05)
            rt._stop = None
            rt._receive(time.monotonic_ns(), waiting)  # in the wait, or (False) where a wait read them
            assert rt._control_rx == ([b"stop"] if waiting else [])
            if not waiting:  # a tick after no wait: rt._receive(wake, True)
                rt._receive(time.monotonic_ns(), True)
            rt._control()
            assert rt._stop == "a stop datagram" and rt._control_rx == []
            assert rt._operator() is None and rt.op_wrench["target"].tolist() == wrench
            assert rt._operator_rx == {"chaser": [], "target": []}
    finally:
        rt._close()


def test_only_the_sockets_with_datagrams_waiting_are_read(tmp_path):
    """One poll finds which of the runtime's seven sockets have datagrams waiting, and only those
    are read (a read of an empty socket costs a system call and an exception): none when nothing
    came, the one stream that sent -- a sensor's sample then arrives (its time kept) -- and an
    operator's datagram only between ticks (``waiting``), kept for the next tick."""
    from rss_pin.hardware.protocol import RDT_RESPONSE
    from rss_pin.hardware.runtime import LabRuntime

    cfg = lab_config(write_config(tmp_path))
    rt = LabRuntime(cfg, tmp_path / "run.parquet", out=None)
    rt._open()
    srv = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        srv.bind((cfg["sensors"]["rotary"]["host"], cfg["sensors"]["rotary"]["port"]))
        rt.sensors["target"].start()  # (the sensor's client is connected to it: the server learns its address)
        _, client = srv.recvfrom(64)
        rt._operator_rx, rt._control_rx = {"chaser": [], "target": []}, []
        rt.new_rdt = {"chaser": -1, "target": -1}
        reads = []
        for group in (rt.sensors, rt.drives, rt.operator):
            for s, x in group.items():
                x.poll = (lambda f, name: lambda: (reads.append(name), f())[1])(x.poll, f"{s} {type(x).__name__}")
        rt._receive(5, True)
        assert reads == [] and rt.new_rdt == {"chaser": -1, "target": -1}
        srv.sendto(RDT_RESPONSE.pack(1, 1, 0, 1, 2, 3, 4, 5, 6), client)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as op:
            op.sendto(pack_operator([1.0] * 6), (cfg["operator"]["host"], cfg["operator"]["chaser"]))
        time.sleep(0.05)
        rt._receive(7, False)  # (at a deadline after a wait: the operator's waits for the next)
        assert reads == ["target RDTClient"] and rt.new_rdt == {"chaser": -1, "target": 7}
        rt._receive(9, True)
        assert reads == ["target RDTClient", "chaser DatagramInput"] and len(rt._operator_rx["chaser"]) == 1
    finally:
        srv.close()
        rt._close()


def test_the_launch_then_the_operators_wrench():
    """Beside the sensed wrench each spacecraft receives, during the launch, what gives it its
    configured twist over LAUNCH s (m v0 / LAUNCH; R I R^T w0 / LAUNCH), plus the operator's;
    after it, the operator's alone."""
    from types import SimpleNamespace

    import pinocchio as pin

    from rss_pin.hardware.runtime import LAUNCH, LabRuntime

    R = pin.exp3(np.array([0.1, -0.2, 0.3]))
    body = SimpleNamespace(mass=400.0, R=R, inertia=np.diag([100.0, 120.0, 90.0]))
    v0 = np.array([0.05, 0.01, 0.0, 0.0, 0.0, 0.02])
    op = {"chaser": np.array([1.0, 2.0, 3.0, 0.1, 0.2, 0.3]), "target": np.zeros(6)}
    rt = SimpleNamespace(t_run0=2.0, v0={"chaser": v0, "target": np.zeros(6)}, op_wrench=op,
                         loop=SimpleNamespace(bodies={"chaser": body, "target": body}))
    w = LabRuntime._launch(rt, 2.0 + 0.5 * LAUNCH)
    want = np.r_[400.0 * v0[:3], R @ body.inertia @ R.T @ v0[3:]] / LAUNCH + op["chaser"]
    np.testing.assert_allclose(w["chaser"], want, rtol=1e-15, atol=1e-15)
    np.testing.assert_array_equal(w["target"], np.zeros(6))
    after = LabRuntime._launch(rt, 2.0 + LAUNCH)
    for s in ("chaser", "target"):
        np.testing.assert_array_equal(after[s], op[s])


@pytest.mark.realtime
def test_kill_9_loses_at_most_the_last_second(lab, tmp_path):
    cfg, log, rt = launch(lab, tmp_path, 30.0)
    rt.wait_line("lab run: ")
    t0 = time.monotonic()
    time.sleep(3.0)
    rt.p.kill()
    alive = time.monotonic() - t0
    rt.wait()
    cols, meta, events, summary = read_run_log(log)
    assert summary is None  # no clean end
    rate = meta["config"]["rate"]
    assert len(cols["t"]) >= (alive - 1.0 - 0.3) * rate, (len(cols["t"]), alive)
    assert np.all(np.diff(cols["t"]) > 0)
    assert_within_limits(cols, meta["config"])


@pytest.mark.realtime
def test_the_set_up_runs_at_normal_priority_the_loop_at_the_granted_one(lab, tmp_path, monkeypatch):
    """Seconds of work -- the set-up (connect, warm-up), the identification's fit -- run at normal
    priority and the loop under the SCHED_FIFO priority the system grants (root: CI): the set-up's
    work under FIFO used up the kernel's real-time share (``sched_rt_runtime_us``) and the kernel
    throttled the loop's first ticks (they woke tens of ms late). The fit here is a spy that
    says how it was called, then refuses the data: the run holds for that reason."""
    from rss_pin.hardware import runtime as R
    from rss_pin.zerog import identification

    start, _ = lab
    cfg = write_config(tmp_path, **{"docking.payload": "identified", "identify_duration": 8.0,
                                    "emulator.start_aux.slide": 0.0})
    start(cfg)
    seen = {}

    def spy(name, f):
        def g(*a, **k):
            seen[name] = os.sched_getscheduler(0)
            return f(*a, **k)
        return g

    def fit(*a, **k):
        seen["fit"] = os.sched_getscheduler(0)
        raise identification.IdentificationError("the test's spy")

    monkeypatch.setattr(R.LabRuntime, "_warm", spy("warm", R.LabRuntime._warm))
    monkeypatch.setattr(R.LabRuntime, "_loop", spy("loop", R.LabRuntime._loop))
    monkeypatch.setattr(R.LabRuntime, "_identify_step", spy("identify", R.LabRuntime._identify_step))
    monkeypatch.setattr(identification, "identify_log", fit)
    log = tmp_path / "run.parquet"
    # (in a thread of its own: the priority is the calling thread's, and pytest's stays as it was)
    th = threading.Thread(target=R.run_lab, args=(str(cfg), log, 0.2), kwargs={"out": None})
    th.start()
    th.join(TIMEOUT)
    assert not th.is_alive()
    cols, meta, events, summary = read_run_log(log)
    assert summary["fault"] == "identification: the test's spy"
    assert meta["realtime"] == (10 if os.geteuid() == 0 else 0)
    loop = os.SCHED_FIFO if meta["realtime"] else os.SCHED_OTHER
    assert seen == {"warm": os.SCHED_OTHER, "loop": loop, "identify": loop, "fit": os.SCHED_OTHER}


def test_a_run_whose_lab_does_not_answer_leaves_no_log(tmp_path):
    """With no lab on its ports the run fails in its set-up, in one line that names the drives that
    did not answer and the wait; the log's writer, started first, is taken back with its folder, so
    the same name can be used at once. A log that exists is refused before anything is sent."""
    cfg = write_config(tmp_path)
    log = tmp_path / "run.parquet"
    r = subprocess.run([*PY, "lab", "run", str(cfg), "--log", str(log)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and r.stderr.strip().splitlines() == [r.stderr.strip()], r.stderr
    assert "slide drives at 127.0.0.1:" in r.stderr and "did not answer within 2 s" in r.stderr
    assert not log.exists()
    log.mkdir()
    (log / "part-000000.parquet").write_bytes(b"")
    r = subprocess.run([*PY, "lab", "run", str(cfg), "--log", str(log)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "never overwritten" in r.stderr and "did not answer" not in r.stderr, r.stderr
    assert sorted(p.name for p in log.iterdir()) == ["part-000000.parquet"]


def test_netft_client_reads_the_emulated_sensor(lab, tmp_path):
    """The PyPI netft client (a client nobody here wrote) reads the emulated RDT server: one
    sample on request, in counts, of the hardware's weight."""
    import NetFT
    start, _ = lab
    cfg = write_config(tmp_path)
    start(cfg)
    c = lab_config(cfg)["sensors"]["slide"]
    sensor = NetFT.Sensor(c["host"])
    sensor.sock.connect((c["host"], c["port"]))  # the client hard-codes 49152
    sensor.sock.settimeout(5.0)
    reading = np.asarray(sensor.getMeasurement(), float) / c["counts_per_force"]
    sensor.sock.close()
    weight = load_lab().chaser.hardware.mass * 9.81
    assert reading[2] == pytest.approx(-weight, rel=1e-3)


@pytest.mark.realtime
def test_identification_over_the_network(lab, tmp_path):
    """``docking.payload: identified``: the excitation program runs where the platforms stand (the
    chaser 1.8 m from the target), each side's hardware and sensor biases are fitted from the
    readings and the feedback, and the run uses them -- mass to 2 %, centre of mass to 1 cm of the
    layout's (the target's lies 1.4 m out on its boom), from 16 s through a sensor with noise and
    biases."""
    # (16 s of program: a stall of the whole machine, both processes at once, outlasted 40 ms of
    # watchdog once on CI -- 44 ms; write_config's 100 ms leave this test to the fit)
    cfg, log, rt = launch(lab, tmp_path, 1.0, **{"docking.payload": "identified", "docking.noise": True,
                                                 "identify_duration": 16.0, "emulator.start_aux.slide": 0.0})
    assert rt.wait() == 0, "\n".join(rt.lines)
    cols, meta, events, summary = read_run_log(log)
    ident = summary["identification"]
    layout = load_lab()
    for s in ("chaser", "target"):
        true = layout.side(s).hardware
        assert ident[s]["mass"] == pytest.approx(true.mass, rel=0.02), (s, ident[s])
        assert np.linalg.norm(np.subtract(ident[s]["com"], true.com)) < 0.01, (s, ident[s])
        # every period of the program a sample, less those of a stall's gap or a jolt, counted
        assert ident[s]["samples"] == pytest.approx(16.0 * meta["config"]["rate"], rel=0.02), ident[s]
        assert 0 <= ident[s]["bridged"] + ident[s]["rejected"] < 0.8 * ident[s]["samples"], ident[s]
    assert [e["event"] for e in events][:1] == ["identified"]
    assert_within_limits(cols, meta["config"])
    assert (cols["mode"] == 5).sum() >= 16.0 * meta["config"]["rate"]


def test_the_identifications_rows_go_on_the_schedule():
    """Rows stamped with the drives' time -- late, repeated, irregular -- onto a uniform grid: a
    known motion interpolated back, each repeated reading kept once, the quaternions of one sign;
    the grid's times inside a gap of over 2.5 periods (a stall's) marked as not measured."""
    import pinocchio as pin

    from rss_pin.hardware.runtime import _on_the_schedule

    rng = np.random.default_rng(1)
    dt = 0.004
    t = np.cumsum(rng.choice([0.0, 0.002, 0.004, 0.006, 0.012], size=300, p=[0.1, 0.2, 0.4, 0.2, 0.1]))
    rows = []
    for tk in t:
        R = pin.exp3(np.array([0.0, 0.0, 3.0 + 0.5 * tk]))  # near pi: quaternions of both signs
        rows.append((tk, np.array([tk, 2.0 * tk, 0.0]), R, np.array([10.0 * tk, 0, 0, 0, 0, 0])))
    grid, pos, quat, F, measured = _on_the_schedule(rows, dt)
    assert np.allclose(np.diff(grid), dt) and grid[0] == t[0] and grid[-1] <= t[-1]
    u = np.unique(t)
    gaps = [(a, b) for a, b in zip(u[:-1], u[1:], strict=True) if b - a > 2.5 * dt]
    assert gaps  # (the 12 ms steps)
    inside = np.array([any(a < g < b for a, b in gaps) for g in grid])
    np.testing.assert_array_equal(measured, ~inside)
    np.testing.assert_allclose(pos[:, 0], grid, atol=1e-12)
    np.testing.assert_allclose(F[:, 0], 10.0 * grid, atol=1e-10)
    assert ((quat[1:] * quat[:-1]).sum(axis=1) > 0.99).all()  # one hemisphere, smooth
    for g, q in zip(grid, quat, strict=True):
        R = pin.Quaternion(q[0], q[1], q[2], q[3]).toRotationMatrix()
        np.testing.assert_allclose(pin.log3(R)[2], 3.0 + 0.5 * g if 3.0 + 0.5 * g <= np.pi else 3.0 + 0.5 * g
                                   - 2 * np.pi, atol=2e-6)


@pytest.mark.realtime
def test_a_default_run_measures_the_lab_then_docks(lab, tmp_path):
    """With the default compensation (model) a lab run first measures the drives' response (the
    emulated lab's 8 ms delay and 4 ms servo lag, which nobody tells it) and makes the calibration
    touch over the network, then docks: the restitution meets the configured law's ideal."""
    cfg, log, rt = launch(lab, tmp_path, 60.0, **{"docking.compensation": "model", "docking.delay": 0.008,
                                                   "docking.servo_lag": 0.004})
    rt.wait_line("calibrated", timeout=60.0)
    time.sleep(9.0)  # back to the start, the launch, 2 s of approach, the contact
    rt.signal(signal.SIGTERM)
    assert rt.wait() == 0, "\n".join(rt.lines)
    cols, meta, events, summary = read_run_log(log)
    kinds = [e["event"] for e in events]
    assert kinds.index("response") < kinds.index("calibrated")
    response = next(e for e in events if e["event"] == "response")["chaser"]
    # over the network the drives' stamps are the emulator's clock: the delay to a millisecond
    assert response["delay"] == pytest.approx(0.008, abs=1e-3)
    assert response["lag"] == pytest.approx([0.004] * 7, abs=1e-3)  # (each axis its own)
    calibrated = next(e for e in events if e["event"] == "calibrated")
    # each force is paired with the penetration of its own time (the drives' stamps, the sensors'
    # filter): timed by the ticks, the feedback a period older than the force reads as less damping
    assert calibrated["stiffness"] == pytest.approx(1e5, rel=0.05)
    assert calibrated["damping"] == pytest.approx(600.0, rel=0.15)
    assert_within_limits(cols, meta["config"])
    dock = summary["docking"]
    # passivity, the default before, gives e = 1.0 (+0.15) here, and none more
    assert dock["restitution"] == pytest.approx(dock["restitution_ideal"], abs=0.02), dock


def test_a_leg_beyond_its_effort_or_not_finite_is_a_hold_s_reason():
    """The runtime holds when a tick's leg force (the loop's, from the sensed wrench) passes the
    leg's effort or is not finite, and names the platform, the leg, the force and the effort."""
    from types import SimpleNamespace

    from rss_pin.hardware.runtime import LabRuntime
    from rss_pin.simulator.loop import RunLoop

    d = Docking({"duration": 1.0}, lab=load_lab(), prepare=False)
    loop = RunLoop(d, d.new_bodies(False))
    rt = SimpleNamespace(loop=loop)
    for r in loop.runs.values():
        r.legs[:] = 0.5 * r.side.platform.leg_effort
    assert LabRuntime._overloaded(rt) is None
    r = loop.runs["target"]
    r.legs[3] = -1.01 * r.side.platform.leg_effort[3]
    assert LabRuntime._overloaded(rt) == "leg load: rotary leg 4 carries -30300 N, beyond its effort of 30000 N"
    r.legs[3] = np.nan
    assert "rotary leg 4 carries nan N" in LabRuntime._overloaded(rt)


def test_a_controller_that_fails_or_is_slow_is_a_hold_s_reason():
    """The runtime's controller hook: the wrenches are added to the launch's, bounded and logged;
    one that raises, or takes longer than a quarter of the tick, gives the reason to hold."""
    from types import SimpleNamespace

    from rss_pin.hardware.runtime import CONTROLLER_SHARE, LAB_COLUMNS, LabRuntime
    from rss_pin.simulator.loop import COL, RunLoop

    calls = []

    def control(t, chaser, target):
        calls.append(t)
        if len(calls) == 2:
            time.sleep(2 * CONTROLLER_SHARE * 0.004)
        if len(calls) == 3:
            raise ZeroDivisionError("division by zero")
        return [500.0, 0, 0, 0, 0, 0], [0, 0, 1.0, 0, 0, 0]

    d = Docking({"duration": 1.0}, lab=load_lab(), prepare=False, controller=control)
    loop = RunLoop(d, d.new_bodies(False))
    rt = SimpleNamespace(docking=d, loop=loop, dt=0.004, _thrust=None)
    W = {s: np.zeros(6) for s in ("chaser", "target")}
    launch = {s: np.full(6, 2.0) for s in ("chaser", "target")}
    row = np.zeros(len(LAB_COLUMNS))
    extra, why = LabRuntime._controlled(rt, 1.0, W, launch, row)
    assert why is None
    # the chaser's 500 N bounded to its max_force (100 N), on top of the launch's wrench
    np.testing.assert_allclose(extra["chaser"], [102.0, 2, 2, 2, 2, 2])
    np.testing.assert_allclose(extra["target"], [2.0, 2, 3, 2, 2, 2])
    np.testing.assert_allclose(row[COL["chaser_cmd_fx"]:COL["chaser_cmd_fx"] + 6], [100.0, 0, 0, 0, 0, 0])
    _, why = LabRuntime._controlled(rt, 1.004, W, launch, row)
    assert why.startswith("controller: took ") and "beyond 0.25 of the 4 ms tick" in why
    _, why = LabRuntime._controlled(rt, 1.008, W, launch, row)
    assert why == "controller: raised ZeroDivisionError: division by zero"


def test_a_lab_run_flies_the_configured_controller(lab, tmp_path):
    """``docking.controller: approach`` in a lab run: the chaser brakes from its launch's 5 cm/s to
    the 2 cm/s closing rate asked for, and the log has the thrust it used. Logged to ``run.mcap``:
    the Parquet parts beside it, and at the end the MCAP of them (read back with the ROS 2 decoder)."""
    from test_mcap_export import _messages

    start, runtime = lab
    cfg = write_config(tmp_path, **{"docking.controller": "approach", "docking.controller_args": {"speed": 0.02}})
    start(cfg)
    rt = runtime(cfg, tmp_path / "run.mcap", 4.0)
    assert rt.wait() == 0, "\n".join(rt.lines)
    log = tmp_path / "run.parquet"
    cols, meta, events, summary = read_run_log(log)
    thrust = [m.wrench.force.x for _, _, m in _messages(tmp_path / "run.mcap")["/chaser/thrust"]]
    np.testing.assert_allclose(thrust, cols["chaser_cmd_fx"][cols["mode"] == 2], atol=1e-12)
    assert summary["fault"] is None, summary["holds"]
    run = np.flatnonzero(cols["mode"] == 2)
    t = cols["t"][run] - cols["t"][run[0]]
    late = run[(t > 3.0) & (np.abs(cols["applied_contact"][run]) < 1.0)]  # (no contact: the sensors' noise)
    assert late.size > 10
    vrel = cols["chaser_vx"][late] - cols["target_vx"][late]
    np.testing.assert_allclose(vrel, 0.02, atol=2e-3)
    fx = cols["chaser_cmd_fx"][run]
    assert fx.min() < -1.0 and np.abs(fx).max() <= meta["config"]["docking"]["chaser"]["max_force"] + 1e-9


def test_a_deadline_missed_in_contact_voids_the_docking_s_figures():
    from rss_pin.hardware.runtime import deadlines_in_contact

    applied = np.r_[np.zeros(10), np.full(5, 50.0), np.zeros(10)]
    missed, ended = np.zeros(25), np.full(25, 1e-3)
    missed[3], ended[3] = 1.0, 0.02  # (out of contact: the figures stand)
    assert deadlines_in_contact(applied, missed, ended) is None
    missed[12], ended[12] = 1.0, 0.0061
    why = deadlines_in_contact(applied, missed, ended)
    assert why == ("the loop missed 1 deadlines in contact (of 5 ticks, the latest ended 6.10 ms after its "
                   "deadline): its figures are void")
