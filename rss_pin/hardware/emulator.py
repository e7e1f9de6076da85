r"""``rss-pin lab emulate``: the emulated lab (:class:`~rss_pin.simulator.emulator.EmulatedLab`)
served on the lab's protocols, so that ``rss-pin lab run`` can be tried and tested without hardware.

One thread serves everything, in time order (the emulated physics is sampled at increasing times).
Between its work it sleeps ``emulator.poll`` s at a time (at most a quarter of the loop's period)
and then reads what came, as a lab's sensors and drives are always listening: a process blocked
in ``select`` instead is woken by the datagram's sender, which on the same machine pays for the
wake-up -- an interrupt to the other CPU, 20-40 us of the runtime's tick in a VM -- that real
hardware would not cost it (``poll: 0`` waits in ``select``).

* **RDT servers**, one per sensor (:mod:`.protocol`): a start request subscribes its sender, a stop
  request unsubscribes it; the lab is sampled at the ticks of the sensors' own clock, every
  ``1 / sensor_rate`` (a tick this thread gets to late is sampled at its time and sent late), and
  each subscriber is sent the sensor's reading in counts, clipped at the sensor's range. The reading
  is the mean over time of the last loop period (the sensor's low-pass filter set to the loop's
  rate, as a lab sets a Net F/T's): the drives move piecewise linearly between the loop's targets,
  so an unfiltered sample sees each change of speed as one spike of acceleration in one sensor
  period, while the mean over a loop period holds exactly one -- the acceleration the loop
  commanded. With the docking's ``sensor_filter`` set the reading is that filter's instead
  (:class:`~rss_pin.simulator.filters.SensorFilter`, on the lab's own sensor ticks), and with its
  ``jitter`` each command datagram's transport time varies by up to that. (Sampled when this
  thread woke instead, a window's samples would span a loop period
  only on average: it would hold two of the drives' changes of speed or none, and the loop's
  reading, in step with the drives, would turn that into a bias of the sensed inertia: 4 % of it
  when the thread wakes up to 0.9 ms late, ``tests/test_hardware_emulator.py``.)
* **Drive endpoints**, one per platform: every valid command is answered with the positions the
  axes hold now; an enabled command's targets are due at its time stamp (the sender's
  ``CLOCK_MONOTONIC``: the emulated drives share the clock, as EtherCAT or PTP-synchronised drives
  share theirs), reached after the lab's transport delay. A command that is stale (its time not
  after the last one's), beyond an axis' range or faster than its speed limit is not followed; the
  last two latch the drive's fault bit until a disabled command clears it.
* **Faults**, for tests (``emulator.faults``): a fraction of the datagrams the lab sends lost,
  duplicated or held back behind the next one; timed events from the first enabled command on --
  a silent sensor, a sensor status fault, wrong-size RDT datagrams, a drive that stops answering,
  drive feedback with a wrong size and a bad CRC.
"""

from __future__ import annotations

import math
import selectors
import socket
import time

import numpy as np

from .._gc import hold_collections
from ..errors import LabFault, ProtocolError
from ..simulator.lab import SIDES
from ..simulator.loop import Docking
from .config import PLATFORMS, lab_config, layout, set_affinity, set_realtime
from .protocol import (
    COMMAND_MAGIC,
    ENABLE,
    ENABLED,
    FAULT,
    FEEDBACK_MAGIC,
    HOLD,
    HOLDING,
    RDT_START,
    RDT_STOP,
    pack_drive,
    pack_rdt,
    unpack_drive,
    unpack_rdt_request,
)

RUN_ON = 5  # loop periods a drive that misses its setpoints goes on along its last segment (at least 4 ms)
CATCH_UP = 64  # sensor periods a stalled serving thread samples afterwards (the ones before are lost)
SENSOR_FAULT_STATUS = 0x00010000  # an RDT status bit: "excessive strain" class faults set bits like it


class _Link:
    """What the lab sends, through the configured loss, duplication and reordering."""

    def __init__(self, faults: dict):
        self.loss, self.dup, self.reorder = faults["loss"], faults["duplicate"], faults["reorder"]
        self.rng = np.random.default_rng(faults["seed"])
        self.held: dict = {}  # socket -> (data, addr) held back behind the next datagram
        self.sent = self.lost = 0

    def send(self, sock: socket.socket, data: bytes, addr) -> None:
        r = self.rng.random(3) if (self.loss or self.dup or self.reorder) else (1.0, 1.0, 1.0)
        if r[0] < self.loss:
            self.lost += 1
            return
        if r[2] < self.reorder and sock not in self.held:
            self.held[sock] = (data, addr)
            return
        self._out(sock, data, addr)
        if r[1] < self.dup:
            self._out(sock, data, addr)
        if sock in self.held:
            self._out(sock, *self.held.pop(sock))

    def _out(self, sock, data, addr):
        try:
            sock.sendto(data, addr)
            self.sent += 1
        except OSError:  # a client gone: UDP has nobody to tell
            pass


class _Drive:
    def __init__(self, name: str, cfg: dict, side):
        self.name, self.side = name, side
        P = side.platform
        self.vmax = np.asarray(cfg["max_velocity"])
        lo, hi = P.joint_limits
        self.lo, self.hi = lo, hi
        self.enabled = self.fault = False
        self.last = None  # (due time, joints) of the last target followed
        self.answered = 0


class LabEmulator:
    """The emulated lab on the network (see the module docstring).

    Args:
        config: A checked lab configuration (:func:`~rss_pin.hardware.config.lab_config`).
    """

    def __init__(self, config: dict):
        self.config = c = config
        self.layout = layout(c)
        self.docking = Docking({**c["docking"], "rate": c["rate"], "duration": 1.0}, lab=self.layout, prepare=False)
        d = self.docking
        e = c["emulator"]
        self.lab = d.emulated_lab(0)
        self.period = 1.0 / e["sensor_rate"]
        self.poll = min(e["poll"], 0.25 / c["rate"])  # s between looks at the sockets (0: in select)
        self.link = _Link(e["faults"])
        self.events = e["faults"]["events"]
        self.t_run0 = None  # time of the first enabled command: the fault events' origin
        self.sel = selectors.DefaultSelector()
        self.rdt, self.subscribers, self.seq, self.ft_seq = {}, {}, {}, 0
        self.drives, self.drive_socks = {}, {}
        self.bad = {"rdt_requests": 0, "commands": 0}
        for s in SIDES:
            side = self.layout.side(s)
            name = side.platform.name
            sc, dc = c["sensors"][name], c["drives"][name]
            self.rdt[name] = self._bind(sc["host"], sc["port"], ("rdt", name))
            self.subscribers[name], self.seq[name] = {}, 0
            self.drives[name] = _Drive(name, dc, side)
            self.drive_socks[name] = self._bind(dc["host"], dc["port"], ("drive", name))
        self.scale = {n: np.repeat([c["sensors"][n]["counts_per_force"], c["sensors"][n]["counts_per_torque"]], 3)
                      for n in PLATFORMS}
        self.range = {n: np.asarray(c["sensors"][n]["range"]) for n in PLATFORMS}
        self.samples = 0
        self.longest_gap = 0.0
        # the filter's memory: each sample's wrench and the interval its acceleration is the change
        # of speed over (between the middles of its interval and the last one: its end and length),
        # as many as a loop period and the one cut at its edge take
        self.window = 1.0 / c["rate"]
        n = math.ceil(e["sensor_rate"] * self.window) + 2
        self._window = {name: np.zeros((n, 6)) for name in PLATFORMS}
        self._ends, self._spans = np.zeros(n), np.zeros(n)
        self._filtered = {name: np.zeros(6) for name in PLATFORMS}  # a sensor_filter's last output
        # a drive that misses its setpoints goes on along its last segment for up to RUN_ON periods
        # (no less than 4 ms) before it holds: a late setpoint is a small correction, not a jump
        for s in SIDES:
            axes = self.lab.units[s].axes
            axes.extrapolate = max(RUN_ON / c["rate"], 0.004)
            # and their own profile accelerates no harder than twice the runtime's limit: a late
            # setpoint's catch-up cannot jump (a jump reads as a spike of inertia at the sensor)
            axes.accel_limit = 2.0 * np.asarray(c["drives"][self.layout.side(s).platform.name]["max_acceleration"])
        self._start_at(time.monotonic())

    def _bind(self, host, port, tag) -> socket.socket:
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            sock.bind((host, port))
        except OSError as exc:
            sock.close()
            self.close()
            raise LabFault(f"cannot serve the emulated {tag[0]} {tag[1]} on {host}:{port}: {exc.strerror}") from None
        sock.setblocking(False)
        self.sel.register(sock, selectors.EVENT_READ, tag)
        return sock

    def _start_at(self, t0: float) -> None:
        """The axes at the neutral pose, aux at ``emulator.start_aux``, at rest before ``t0``."""
        d = self.docking
        dt = self.period
        for s in SIDES:
            side = self.layout.side(s)
            aux = self.config["emulator"]["start_aux"][side.platform.name]
            P = side.platform
            if not P.aux.lower <= aux <= P.aux.upper:
                raise ProtocolError("emulator.start_aux", f"{side.platform.name} {aux} outside the aux range")
            q = d.neutral_joints(side, aux)
            side.joints(side.counts(q))  # (a command's path: its compiled kernels loaded now, not at the first one)
            self.lab.start(s, [t0 - 2 * dt, t0 - dt], [q, q])
            self.drives[side.platform.name].last = (t0, q)
        for j in (2, 1):
            smp = self.lab.sample(t0 - j * dt)
        self._t_last, self._h_last = t0 - dt, dt
        for s in SIDES:  # the filter starts full, of the hardware at rest
            self._window[self.layout.side(s).platform.name][:] = smp.wrench[s]
        n = len(self._spans)  # (slot 0 the latest: the samples' count is 0)
        self._ends[:] = self._t_last - 0.5 * dt - (-np.arange(n) % n) * dt
        self._spans[:] = dt
        self._weights = np.full(n, 1.0 / n)
        self._feedback = {n: self.layout.side(self._side_of(n)).counts(self.drives[n].last[1]) for n in PLATFORMS}

    def _side_of(self, name: str) -> str:
        return "chaser" if self.layout.chaser.platform.name == name else "target"

    # -- faults ------------------------------------------------------------------------------------
    def _event(self, kind: str, target: str, now: float) -> bool:
        if self.t_run0 is None:
            return False
        t = now - self.t_run0
        for ev in self.events:
            if ev["kind"] == kind and ev["target"] == target and ev["at"] <= t and (
                    ev["duration"] == 0.0 or t < ev["at"] + ev["duration"]):
                return True
        return False

    def _once(self, kind: str, target: str, now: float) -> bool:
        """A one-shot event (garbage datagrams): true once, when its time has come."""
        if self.t_run0 is None:
            return False
        for ev in self.events:
            if ev["kind"] == kind and ev["target"] == target and not ev.get("done") and now - self.t_run0 >= ev["at"]:
                ev["done"] = True
                return True
        return False

    # -- serving -----------------------------------------------------------------------------------
    def serve(self, duration: float | None = None, stop=None) -> dict:
        """Serve the sensors and the drives in real time.

        Args:
            duration: How long [s] (``None``: until ``stop()``).
            stop: Called each turn; true ends the serving.

        Returns:
            The counters (:meth:`counters`).
        """
        restore = hold_collections(collect=True)  # as the runtime: no collection pauses the emulated hardware
        t_end = None if duration is None else time.monotonic() + duration
        next_sample = time.monotonic()
        self._sample(next_sample)  # (the grid of the feedback's stamps from the first answer on)
        next_sample += self.period
        last = next_sample
        while True:
            now = time.monotonic()
            if now - last > self.longest_gap:
                self.longest_gap = now - last  # the longest the loop went without looking
            last = now
            if (t_end is not None and now >= t_end) or (stop is not None and stop()):
                break
            # what came is read (and answered) first, each turn: between samples the thread waits
            # for it (select, or polling with short sleeps); once a sample is due, it only looks
            due = now >= next_sample
            wait = min(next_sample - now, 0.05)
            ready = self.sel.select(0.0 if due or self.poll else wait)
            for key, _ in ready:
                self._read(key.fileobj, key.data)
            if due:
                # the sensors sample on their own clock, at its ticks, served when this thread gets
                # to them: behind, it samples every tick that has passed (hardware would have), up
                # to CATCH_UP of them, the ones before those lost, one a turn, each after the
                # commands that came meanwhile were read: hardware would have had them (each is
                # due a period on, its segment beginning after the transport delay), and its
                # drives answer through the catch-up (a stall's samples, milliseconds of work). Sampled before
                # them, the drives would run on along their last segment and then catch up; one
                # sample for the whole stall would hold several of the drives' changes of speed:
                # either puts a jolt in the readings that a stall of this thread, not of the loop,
                # caused
                behind = math.floor((now - next_sample) / self.period)
                next_sample += self.period * max(0, behind - CATCH_UP + 1)
                self._sample(next_sample)
                next_sample += self.period
            elif not ready and self.poll:
                time.sleep(min(wait, self.poll))
        restore()
        return self.counters()

    def counters(self) -> dict:
        """What the emulator did.

        Returns:
            Samples sent, the longest gap of its loop, datagrams sent, lost and bad, commands answered,
            and the drives' faults.
        """
        return {"samples": self.samples, "longest_gap": self.longest_gap, "sent": self.link.sent,
                "lost": self.link.lost, **self.bad,
                "answered": {n: d.answered for n, d in self.drives.items()},
                "faults": {n: d.fault for n, d in self.drives.items()}}

    def _read(self, sock, tag) -> None:
        while True:
            try:
                data, addr = sock.recvfrom(2048)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:  # e.g. ICMP port unreachable of an earlier send
                continue
            if tag[0] == "rdt":
                self._rdt_request(tag[1], data, addr)
            else:
                self._command(tag[1], data, addr, time.monotonic())

    def _rdt_request(self, name, data, addr) -> None:
        try:
            command, count = unpack_rdt_request(data)
        except ProtocolError:
            self.bad["rdt_requests"] += 1
            return
        if command == RDT_START:
            self.subscribers[name][addr] = count if count else math.inf
        elif command == RDT_STOP:
            self.subscribers[name].pop(addr, None)
        else:
            self.bad["rdt_requests"] += 1

    def _command(self, name, data, addr, now) -> None:
        try:
            msg = unpack_drive(data, COMMAND_MAGIC)
        except ProtocolError:
            self.bad["commands"] += 1
            return
        d = self.drives[name]
        side_name = self._side_of(name)
        side = self.layout.side(side_name)
        if msg.flags & ENABLE:
            if self.t_run0 is None:
                self.t_run0 = now
            d.enabled = True
            due = msg.time_ns * 1e-9
            q = side.joints(msg.positions)
            t_last, q_last = d.last
            if not d.fault and due > t_last:
                reach = np.abs(q - q_last) / max(due - t_last, 1e-6)
                if ((q < d.lo - 1e-6) | (q > d.hi + 1e-6)).any() or (reach > d.vmax * 1.05 + 1e-3).any():
                    d.fault = True  # not followed; latched
                else:
                    # (each datagram's transport time its own: the lab's jitter)
                    self.lab.units[side_name].axes.push(due + self.lab.draw_jitter(), q)
                    d.last = (due, q)
        else:
            d.enabled, d.fault = False, False
        if self._event("drive_silent", name, now):
            return
        status = (ENABLED if d.enabled else 0) | (HOLDING if msg.flags & HOLD else 0) | (FAULT if d.fault else 0)
        # the drive's time: when the positions it reports were taken (its last sample)
        fb = pack_drive(FEEDBACK_MAGIC, status, msg.sequence, int(self._t_last * 1e9), self._feedback[name])
        sock = self.drive_socks[name]
        if self._once("drive_garbage", name, now):
            self.link.send(sock, fb[:-5], addr)  # wrong size
            self.link.send(sock, fb[:-1] + bytes([fb[-1] ^ 0xFF]), addr)  # bad CRC
        self.link.send(sock, fb, addr)
        d.answered += 1

    def _sample(self, now: float) -> None:
        if now <= self._t_last:
            return
        smp = self.lab.sample(now)
        # a sample's acceleration (the change of the mean twists, rss_pin._kernels.emulate_unit) is
        # the change of speed over the time between the middles of its interval and the last one
        h = now - self._t_last
        end = now - 0.5 * h
        span = 0.5 * (h + self._h_last)
        self._t_last, self._h_last = now, h
        self.samples += 1
        self.ft_seq += 1
        slot = self.samples % len(self._spans)
        self._ends[slot], self._spans[slot] = end, span
        # the filter: the mean over the last loop period, exactly that long in time -- each sample
        # weighted by the part of its interval inside it (the first one's cut at the window's edge),
        # so that its acceleration sums to the change of speed over the period, also across a lost
        # sample or a sensor rate that is no multiple of the loop's
        w = np.clip(self._ends - np.maximum(self._ends - self._spans, end - self.window), 0.0, None)
        self._weights = w / w.sum()
        for s in SIDES:
            name = self.layout.side(s).platform.name
            self._feedback[name] = smp.feedback[s]
            win = self._window[name]
            win[slot] = smp.wrench[s]
            subs = self.subscribers[name]
            if not subs or self._event("sensor_silent", name, now):
                continue
            scale, rng = self.scale[name], self.range[name]
            self._filtered[name] = smp.wrench[s]
            reading = self.reading(name)
            counts = np.rint(np.clip(reading, -rng, rng) * scale)
            status = SENSOR_FAULT_STATUS if self._event("sensor_status", name, now) else 0
            garbage = self._once("sensor_garbage", name, now)
            for addr in list(subs):
                self.seq[name] += 1
                data = pack_rdt(self.seq[name], self.ft_seq, status, counts)
                if garbage:
                    self.link.send(self.rdt[name], data[:-2], addr)
                    self.link.send(self.rdt[name], data + b"\0\0", addr)
                self.link.send(self.rdt[name], data, addr)
                subs[addr] -= 1
                if subs[addr] <= 0:
                    del subs[addr]

    def reading(self, name: str) -> np.ndarray:
        """A sensor's filtered reading at the last sample, before its range and counts.

        Args:
            name: The platform's name.

        Returns:
            ``[f; tau]`` (6,) [N, N m].
        """
        if self.lab.filters is not None:  # the docking's sensor_filter, the lab's own
            return self._filtered[name]
        return self._weights @ self._window[name]

    def close(self) -> None:
        """Close every socket."""
        for key in list(self.sel.get_map().values()):
            self.sel.unregister(key.fileobj)
            key.fileobj.close()
        self.sel.close()


def emulate(config=None, duration: float | None = None, stop=None, announce=print) -> dict:
    """Serve the emulated lab (``rss-pin lab emulate``).

    Args:
        config: A lab configuration: a mapping or a YAML path (checked here), or one already checked.
        duration: How long [s] (``None``: until ``stop()``).
        stop: Called each turn; true ends the serving.
        announce: Where to say where it listens (``print``-like; ``None``: nowhere).

    Returns:
        The counters (:meth:`LabEmulator.counters`).

    Raises:
        ConfigError: A key of the configuration is wrong.
    """
    em = LabEmulator(config if isinstance(config, dict) and "emulator" in config else lab_config(config))
    c = em.config
    set_realtime(c["realtime"], announce)
    set_affinity(c["emulator"]["cpus"], announce)
    try:
        if announce is not None:
            parts = [f"sensor {n} {c['sensors'][n]['host']}:{c['sensors'][n]['port']}, "
                     f"drive {n} {c['drives'][n]['host']}:{c['drives'][n]['port']}" for n in PLATFORMS]
            announce("emulating the lab: " + "; ".join(parts), flush=True)
        return em.serve(duration, stop)
    finally:
        em.close()
