"""A controller in an FMI 2.0 co-simulation unit (FMU): a Simulink or Modelica controller in the loop.

``controller: fmu:gnc.fmu`` in a docking YAML (the path from the YAML's folder), or
``Docking(config, controller=FmuController("gnc.fmu"))``, steps the unit with fmpy at the
controller's period. Its variables are matched to the controller interface by name:

* inputs, each spacecraft's (``chaser_`` or ``target_`` then): ``x y z`` (the centre of mass),
  ``qw qx qy qz`` (the attitude), ``vx vy vz wx wy wz`` (the twist), ``sensed_fx .. sensed_tz`` (the
  sensed wrench), ``mass``; and the ports': ``range``, ``closing_rate``, ``port_x port_y port_z``
  (the tip from the face, in the target's axes). All in {L}, SI units;
* outputs: ``chaser_fx chaser_fy chaser_fz chaser_tx chaser_ty chaser_tz`` and the target's, the
  wrench at each centre of mass in {L} (an output the unit lacks is zero);
* parameters: ``controller_args``, set by name before the unit's initialisation.

A unit with an input or an output outside these names, or with none of the outputs, is refused
before the run, naming what it has and what it lacks. Each call sets the inputs, steps the unit
over the period from its own clock, and reads the outputs: an output that the step computes from
its inputs acts over the period that follows, as a Python controller's does.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

from ..errors import ConfigError

_STATE = ["x", "y", "z", "qw", "qx", "qy", "qz", "vx", "vy", "vz", "wx", "wy", "wz",
          "sensed_fx", "sensed_fy", "sensed_fz", "sensed_tx", "sensed_ty", "sensed_tz", "mass"]
#: the inputs a unit may have
INPUTS = [f"{s}_{k}" for s in ("chaser", "target") for k in _STATE] + [
    "range", "closing_rate", "port_x", "port_y", "port_z"]
#: the outputs a unit may have (at least one)
OUTPUTS = [f"{s}_{k}" for s in ("chaser", "target") for k in ("fx", "fy", "fz", "tx", "ty", "tz")]


class FmuController:
    """An FMI 2.0 co-simulation unit as a controller ``(t, chaser, target) -> (wrench, wrench)``.

    Args:
        path: The ``.fmu`` file.
        parameters: Values of the unit's parameters by name (``controller_args``).
        period: The controller's period [s]: each call steps the unit over it.
        source: The configuration that names the unit (for errors).

    Raises:
        ConfigError: The file is no FMI 2.0 co-simulation unit, a parameter is not the unit's,
            or its variables do not match the interface (the names it has and lacks named).
    """

    def __init__(self, path, parameters: dict | None = None, period: float = 0.004, source="<config>"):
        from fmpy import extract, read_model_description

        self.path = Path(path)
        where = f"fmu:{path}"
        if not self.path.is_file():
            raise ConfigError(source, "controller", where, "no such file")
        if not zipfile.is_zipfile(self.path):
            raise ConfigError(source, "controller", where, "not an FMU (an FMU is a zip archive)")
        try:
            md = read_model_description(str(self.path), validate=True)
        except Exception as exc:  # (fmpy's parse and schema errors: the file's own fault)
            raise ConfigError(source, "controller", where, f"its modelDescription.xml is not FMI 2.0: {exc}") from None
        if md.fmiVersion != "2.0" or md.coSimulation is None:
            raise ConfigError(source, "controller", where,
                              f"FMI {md.fmiVersion} {'co-simulation' if md.coSimulation else 'model exchange'}: "
                              "rss_pin steps FMI 2.0 co-simulation units")
        variables = {v.name: v for v in md.modelVariables}
        inputs = [v.name for v in md.modelVariables if v.causality == "input"]
        outputs = [v.name for v in md.modelVariables if v.causality == "output"]
        unknown = [n for n in inputs if n not in INPUTS] + [n for n in outputs if n not in OUTPUTS]
        if unknown or not outputs:
            raise ConfigError(source, "controller", where,
                              f"its variables do not match the controller interface: it has inputs "
                              f"{inputs or 'none'} and outputs {outputs or 'none'}; "
                              + (f"{unknown} are not among the interface's inputs {INPUTS} or outputs "
                                 f"{OUTPUTS}" if unknown else f"it lacks every output of {OUTPUTS}"))
        for name, value in (parameters or {}).items():
            v = variables.get(name)
            if v is None or v.causality != "parameter":
                names = [x.name for x in md.modelVariables if x.causality == "parameter"]
                raise ConfigError(source, f"controller_args.{name}", value,
                                  f"not a parameter of {self.path.name}; its parameters are {names or 'none'}")
        self._md, self._dir = md, extract(str(self.path))
        self._vr = {n: variables[n].valueReference for n in inputs + outputs}
        self._in, self._out = inputs, outputs
        self._in_vr = [self._vr[n] for n in inputs]
        self._out_vr = [self._vr[n] for n in outputs]
        self._slot = [OUTPUTS.index(n) for n in outputs]
        self._params = {variables[n].valueReference: float(v) for n, v in (parameters or {}).items()}
        self.period = float(period)
        self._fmu = None
        self.reset()

    def reset(self, period: float | None = None) -> None:
        """A fresh instance of the unit, its clock at zero (a run's start: the loop calls it).

        Args:
            period: The controller's period from now on [s] (``None``: as it was).
        """
        from fmpy.fmi2 import FMU2Slave

        if period is not None:
            self.period = float(period)
        self.close()
        fmu = FMU2Slave(guid=self._md.guid, unzipDirectory=self._dir,
                        modelIdentifier=self._md.coSimulation.modelIdentifier, instanceName="rss_pin")
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        if self._params:
            fmu.setReal(list(self._params), list(self._params.values()))
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        self._fmu, self._time = fmu, 0.0

    def close(self) -> None:
        """Terminate and free the unit's instance (a new call makes a new one)."""
        if self._fmu is not None:
            fmu, self._fmu = self._fmu, None
            fmu.terminate()
            fmu.freeInstance()

    def __del__(self):  # (the unit's memory is the library's, not Python's)
        try:
            self.close()
        except Exception:  # noqa: BLE001 - at interpreter exit fmpy may be gone already
            pass

    def _inputs(self, chaser, target) -> list[float]:
        values = {}
        for s, st in (("chaser", chaser), ("target", target)):
            for k, x in zip(("x", "y", "z"), st.position, strict=True):
                values[f"{s}_{k}"] = x
            for k, x in zip(("qw", "qx", "qy", "qz"), st.quaternion, strict=True):
                values[f"{s}_{k}"] = x
            for k, x in zip(("vx", "vy", "vz", "wx", "wy", "wz"), st.twist, strict=True):
                values[f"{s}_{k}"] = x
            for k, x in zip(("fx", "fy", "fz", "tx", "ty", "tz"), st.wrench, strict=True):
                values[f"{s}_sensed_{k}"] = x
            values[f"{s}_mass"] = st.mass
        p = chaser.ports
        if p is not None:
            values.update(range=p.range, closing_rate=p.closing_rate, port_x=p.position[0], port_y=p.position[1],
                          port_z=p.position[2])
        return [float(values.get(n, 0.0)) for n in self._in]

    def __call__(self, t, chaser, target):
        """The wrenches for this call: the inputs set, the unit stepped over its period, the outputs read.

        Args:
            t: The run's time [s] (the unit keeps its own clock, from zero a period a call).
            chaser: The chaser's :class:`~rss_pin.simulator.gnc.SpacecraftState`.
            target: The target's.

        Returns:
            ``(wrench_chaser, wrench_target)``, each ``[f; tau]`` (6,).
        """
        if self._fmu is None:
            self.reset()
        fmu = self._fmu
        if self._in_vr:
            fmu.setReal(self._in_vr, self._inputs(chaser, target))
        fmu.doStep(currentCommunicationPoint=self._time, communicationStepSize=self.period)
        self._time += self.period
        w = np.zeros(12)
        w[self._slot] = fmu.getReal(self._out_vr)
        return w[:6], w[6:]


__all__ = ["INPUTS", "OUTPUTS", "FmuController"]
