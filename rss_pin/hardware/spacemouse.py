"""A 3Dconnexion SpaceMouse as an operator's attitude-control input (``operator.spacemouse``).

The device is read through ``pyspacemouse`` (raw HID through hidapi; ``pip install pyspacemouse``
and, on Debian, ``apt-get install libhidapi-hidraw0``) in a thread of its own, so a slow or blocked
HID read never delays a tick. Each of its six axes (``x, y, z, roll, pitch, yaw``, each in
[-1, 1]) becomes one component of the wrench ``[f; tau]`` at the spacecraft's centre of mass in
the lab frame {L} -- the device's x, y, z along the lab's -- through a dead band (deflections
below ``deadband`` are zero; the rest is rescaled so that full deflection still gives the full
wrench) and a scale: ``max_force`` [N] for the three translations, ``max_torque`` [N m] for the
three rotations. With ``deadman``, the wrench is zero unless a button is held.

It fails safe: a device that cannot be opened stops the run before it starts, with the reason; a
read that fails, or no successful read for ``timeout`` seconds, makes :meth:`SpaceMouseInput.wrench`
report it, and the runtime holds.
"""

from __future__ import annotations

import threading
import time

import numpy as np

from ..errors import ConfigError, LabFault

AXES = ("x", "y", "z", "roll", "pitch", "yaw")
READ_PERIOD = 0.002  # s between the thread's reads (the device reports at most every few ms)


def shape(axes, deadband: float) -> np.ndarray:
    """Deflections through the dead band, rescaled to [-1, 1].

    Args:
        axes: The device's deflections, clipped to [-1, 1].
        deadband: The dead band's half width, in [0, 1).

    Returns:
        The shaped deflections.
    """
    a = np.clip(np.asarray(axes, float), -1.0, 1.0)
    return np.sign(a) * np.maximum(0.0, np.abs(a) - deadband) / (1.0 - deadband)


class SpaceMouseInput:
    """The device's latest state, read in a thread, as a wrench.

    Args:
        config: ``operator.spacemouse`` of a checked lab configuration.
        module: The ``pyspacemouse`` module (default: imported; tests pass a stand-in).
    """

    def __init__(self, config: dict, module=None):
        self.c = config
        if module is None:
            try:
                import pyspacemouse as module
            except ImportError as exc:
                raise ConfigError("<lab config>", "operator.spacemouse", config["side"],
                                  f"needs pyspacemouse (pip install pyspacemouse; and hidapi): {exc}") from None
        # pyspacemouse 2 reads in a right-handed, z-up frame when asked (its default keeps an older,
        # inconsistent one for compatibility); 1.x has only the one
        convention = getattr(getattr(module, "AxisConvention", None), "HID_Z_UP", None)
        try:
            self.device = module.open() if convention is None else module.open(axis_convention=convention)
        except Exception as exc:  # none found (pyspacemouse 2 raises), hidapi missing, no permission
            raise LabFault(f"SpaceMouse: cannot open the device: {exc}") from None
        if not self.device:
            raise LabFault("SpaceMouse: no device found (is one plugged in, and readable: the udev rules?)")
        self._axes = np.zeros(6)
        self._pressed = False
        self._last_ok = time.monotonic()
        self._error: str | None = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._read_loop, name="rss-pin-spacemouse", daemon=True)
        self._thread.start()

    def _read_loop(self) -> None:
        while not self._stop.wait(READ_PERIOD):
            try:
                # pyspacemouse 2: a disconnected device's read() goes on returning its last state
                if getattr(self.device, "connected", True) is False:
                    raise OSError("the device is disconnected")
                state = self.device.read()
                axes = np.array([float(getattr(state, a)) for a in AXES])
                buttons = getattr(state, "buttons", None) or getattr(state, "button", None) or ()
                pressed = any(bool(b) for b in buttons)
            except Exception as exc:  # unplugged, a HID error: the runtime holds
                with self._lock:
                    self._error = f"read failed: {exc}"
                return
            with self._lock:
                self._axes, self._pressed = axes, pressed
                self._last_ok = time.monotonic()

    def wrench(self) -> tuple[np.ndarray, str | None]:
        """The operator's wrench now, and whether to trust it.

        Returns:
            ``(wrench, why)``: ``[f; tau]`` in {L}, and why the input is not to be trusted (``None``
            when it is; the wrench is then zero): a device error, no reading within the timeout, or a
            reading that is not finite.
        """
        c = self.c
        with self._lock:
            axes, pressed, last, error = self._axes, self._pressed, self._last_ok, self._error
        if error is not None:
            return np.zeros(6), f"SpaceMouse: {error}"
        age = time.monotonic() - last
        if age > c["timeout"]:
            return np.zeros(6), f"SpaceMouse: no reading for {age:.3f} s (timeout {c['timeout']:g} s)"
        if not np.isfinite(axes).all():
            return np.zeros(6), f"SpaceMouse: not finite {axes.tolist()}"
        if c["deadman"] and not pressed:
            return np.zeros(6), None
        s = shape(axes, c["deadband"])
        return np.r_[c["max_force"] * s[:3], c["max_torque"] * s[3:]], None

    def close(self) -> None:
        """Stop the reader's thread and close the device."""
        self._stop.set()
        self._thread.join(timeout=1.0)
        try:
            self.device.close()
        except Exception:  # already gone
            pass
