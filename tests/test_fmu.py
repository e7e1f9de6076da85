"""A controller in an FMI 2.0 co-simulation unit, built here with pythonfmu and stepped with fmpy,
docks as the same law written in Python does; a unit that does not match is refused, named."""

import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import numpy as np
import pytest

from rss_pin.errors import ConfigError
from rss_pin.simulator.fmu import FmuController
from rss_pin.simulator.loop import Docking

SLAVE = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class {name}(Fmi2Slave):
    description = "a velocity loop on the chaser's closing rate"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.chaser_vx = self.target_vx = 0.0
        self.chaser_mass = 1.0
        self.speed, self.gain = 0.01, 1.0
        self.chaser_fx = 0.0
        for v in {inputs}:
            setattr(self, v, getattr(self, v, 0.0))
            self.register_variable(Real(v, causality=Fmi2Causality.input))
        for v in ("speed", "gain"):
            self.register_variable(Real(v, causality=Fmi2Causality.parameter, variability="tunable"))
        self.register_variable(Real("chaser_fx", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        self.chaser_fx = self.chaser_mass * self.gain * (self.speed - (self.chaser_vx - self.target_vx))
        return True
'''
CONFIG = {"duration": 3.0, "contact": {"gap": 0.03}}


def build(folder: Path, name: str, inputs=("chaser_vx", "target_vx", "chaser_mass")) -> Path:
    script = folder / f"{name}.py"
    script.write_text(textwrap.dedent(SLAVE.format(name=name, inputs=tuple(inputs))))
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(script), "-d", str(folder)], check=True,
                   capture_output=True, timeout=120)
    return folder / f"{name}.fmu"


@pytest.fixture(scope="module")
def units(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fmu")
    return folder, build(folder, "Brake"), build(folder, "Odd", ("chaser_vx", "velocity"))


def python_brake(speed, gain):
    def control(t, chaser, target):
        f = chaser.mass * gain * (speed - (chaser.twist[0] - target.twist[0]))
        return np.array([f, 0, 0, 0, 0, 0]), np.zeros(6)
    return control


def test_an_fmu_docks_as_the_same_law_in_python(units):
    folder, brake, _ = units
    fmu = Docking(CONFIG, controller=FmuController(brake, {"speed": 0.02, "gain": 2.0})).run()
    py = Docking(CONFIG, controller=python_brake(0.02, 2.0)).run()
    np.testing.assert_allclose(fmu.column("chaser_cmd_fx"), py.column("chaser_cmd_fx"), rtol=0, atol=1e-12)
    assert abs(fmu.summary["restitution"] - py.summary["restitution"]) <= 1e-9
    assert fmu.summary["contact"] == "parted" and np.abs(fmu.column("chaser_cmd_fx")).max() > 1.0


def test_the_loop_tells_a_unit_its_period_at_each_run_s_start(units):
    _, brake, _ = units
    unit = FmuController(brake, {"speed": 0.02, "gain": 2.0})
    assert unit.period == 0.004
    log = Docking({**CONFIG, "duration": 0.2, "controller_rate": 50.0}, controller=unit, calibrate=False).run()
    assert unit.period == 0.02  # (its clock steps 20 ms a call, as the loop calls it)
    f = log.column("chaser_cmd_fx")[:-1]
    assert (f[:5] == f[0]).all() and f[5] != f[0]  # (held 5 ticks of 4 ms)


def test_an_fmu_named_in_the_yaml_is_found_beside_it_its_args_its_parameters(units, tmp_path):
    folder, brake, _ = units
    cfg = folder / "dock.yaml"
    cfg.write_text("duration: 1.0\ncontact: {gap: 0.03}\ncontroller: fmu:Brake.fmu\n"
                   "controller_args: {speed: 0.03, gain: 1.0}\n")
    log = Docking(str(cfg)).run()
    v = log.column("chaser_vx") - log.column("target_vx")
    np.testing.assert_allclose(log.column("chaser_cmd_fx")[:50], 500.0 * (0.03 - v[:50]), atol=1e-9)
    with pytest.raises(ConfigError, match=r"controller_args.spead.*not a parameter of Brake.fmu; its parameters "
                                          r"are \['speed', 'gain'\]"):
        FmuController(brake, {"spead": 0.03})


def test_a_unit_that_does_not_match_is_refused_naming_what_it_has(units, tmp_path):
    _, _, odd = units
    with pytest.raises(ConfigError, match=r"it has inputs \['chaser_vx', 'velocity'\] and outputs \['chaser_fx'\]; "
                                          r"\['velocity'\] are not among the interface's inputs"):
        FmuController(odd)
    junk = tmp_path / "junk.fmu"
    junk.write_text("not a zip")
    with pytest.raises(ConfigError, match="not an FMU"):
        FmuController(junk)
    empty = tmp_path / "empty.fmu"
    with zipfile.ZipFile(empty, "w") as z:
        z.writestr("readme.txt", "no model description")
    with pytest.raises(ConfigError, match="modelDescription.xml is not FMI 2.0"):
        FmuController(empty)
    with pytest.raises(ConfigError, match="no such file"):
        FmuController(tmp_path / "absent.fmu")
