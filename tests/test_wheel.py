"""The wheel carries everything the library reads at run time.

The wheel is built from this checkout and installed, without dependencies, into a fresh virtual
environment outside it; the dependencies are read from the test's own environment through a path
entry placed after the new environment's site-packages (so the wheel's rss_pin, not this
checkout's, is the one imported -- the test asserts it). From a directory that is not the checkout,
the installed ``rss-pin`` then describes both platforms, solves IK, simulates, identifies a
synthetic log and runs a docking's loop. A data file missing from the wheel fails one of them.

The installed package compiles its kernels afresh (numba's cache is kept beside each source file):
one kernel is compiled and cached there, and the commands run with numba's JIT off, as plain
Python: compiled, the simulation and the docking would spend most of this test's time compiling
what the checkout's own tests compile anyway.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

#: the environment of the installed commands: numba's JIT off (see the module's docstring)
PLAIN = {**os.environ, "NUMBA_DISABLE_JIT": "1"}


def _run(cmd, cwd, timeout=600, env=None):
    out = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)
    assert out.returncode == 0, f"{cmd}: {out.stdout}\n{out.stderr}"
    return out.stdout


def _plain(cmd, cwd):
    """``_run`` with numba's JIT off."""
    return _run(cmd, cwd, env=PLAIN)


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("wheel")
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(tmp / "dist"),
          str(ROOT)], tmp)
    wheels = list((tmp / "dist").glob("rss_pin-*.whl"))
    assert len(wheels) == 1
    venv = tmp / "venv"
    _run([sys.executable, "-m", "venv", str(venv)], tmp)
    py = venv / "bin" / "python"
    _run([str(py), "-m", "pip", "install", "-q", "--no-deps", "--no-index", str(wheels[0])], tmp)
    # the dependencies: this environment's import path (its site-packages and what their .pth files
    # add, e.g. Pinocchio's cmeel prefix), after the new one's; nested .pth files are not processed,
    # so this environment's editable rss_pin does not come with them
    purelib = Path(_run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], tmp).strip())
    deps = [p for p in sys.path if p.startswith(sys.prefix) and Path(p).is_dir()]
    (purelib / "zz_rss_pin_test_deps.pth").write_text("\n".join(deps) + "\n")
    work = tmp / "work"
    work.mkdir()
    return venv, work


def test_wheel_imports_its_own_package(installed):
    venv, work = installed
    where = _run([str(venv / "bin" / "python"), "-c",
                  "import rss_pin, rss_pin.data, importlib.resources as r; print(rss_pin.__file__); "
                  "print(r.files('rss_pin.data')); print(rss_pin.__version__)"], work).split()
    assert str(venv) in where[0] and str(venv) in where[1] and str(ROOT) not in where[0]
    for name in ("slide.urdf", "rotary.urdf", "slide.yaml", "rotary.yaml", "rss_platform.xacro",
                 "platform.urdf.xacro", "lab.yaml"):
        assert (Path(where[1]) / name).is_file(), name
    assert (Path(where[0]).parent / "py.typed").is_file()


def test_the_installed_kernels_compile_and_cache_beside_the_installed_package(installed):
    """A leg's length from the installed kernels (base corner (1, 1, 1), plate at the origin:
    sqrt(3)), compiled there and cached in the installed package's ``__pycache__``."""
    venv, work = installed
    out = _run([str(venv / "bin" / "python"), "-c",
                "import numpy as np, rss_pin._kernels as k; print(k.__file__); "
                "print(k.lengths(np.zeros(3), np.eye(3), np.ones((6, 3)), np.zeros((6, 3)))[0])"], work).split()
    assert str(venv) in out[0]
    assert float(out[1]) == pytest.approx(3 ** 0.5, rel=1e-15)
    cached = [p.name for p in (Path(out[0]).parent / "__pycache__").glob("_kernels.lengths-*.nbi")]
    assert len(cached) == 1, cached


def test_installed_command_runs_from_elsewhere(installed):
    venv, work = installed
    cli = str(venv / "bin" / "rss-pin")
    assert _plain([cli, "--version"], work).startswith("rss-pin ")
    for name in ("slide", "rotary"):
        assert json.loads(_plain([cli, "describe", name, "--json"], work))["name"] == name
    (work / "poses.csv").write_text("x,y,z,roll,pitch,yaw\n0.1,0,0,0,0,0\n")
    _plain([cli, "ik", "slide", "--poses", "poses.csv", "--out", "legs.csv"], work)
    assert (work / "legs.csv").read_text().startswith("l1,")
    _plain([cli, "simulate", "rotary", "--scenario", "impulse", "--duration", "0.5", "--dt", "0.004",
            "--out", "run.csv"], work)
    _plain([cli, "synthetic-log", "--duration", "20", "--out", "log.csv"], work)
    _plain([cli, "identify", "log.csv", "--method", "joint", "--json", "payload.json"], work)
    assert json.loads((work / "payload.json").read_text())["mass"] == pytest.approx(79.5, rel=0.01)
    # the docking's files (the lab layout, both platforms, the emulated lab) and its loop, unprepared:
    # a prepared docking's probe fit takes minutes as plain Python (test_loop holds the whole docking)
    assert "compensation: model" in _plain([cli, "dock", "--print-config"], work)
    out = _plain([str(venv / "bin" / "python"), "-c",
                  "from rss_pin.simulator.loop import Docking; "
                  "log = Docking({'contact': {'gap': 0.004}}, prepare=False).run(0.3); "
                  "print(log.column('contact_force').max())"], work)
    assert 100.0 < float(out) < 1000.0  # the probe met the face at 5 cm/s: hundreds of newtons
    # the lab runtime's subpackage and its defaults (from the shipped layout)
    assert "sensors:" in _plain([cli, "lab", "config"], work)
