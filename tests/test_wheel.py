"""The wheel carries everything the library reads at run time.

The wheel is built from this checkout and installed, without dependencies, into a fresh virtual
environment outside it; the dependencies are read from the test's own environment through a path
entry placed after the new environment's site-packages (so the wheel's rss_pin, not this
checkout's, is the one imported -- the test asserts it). From a directory that is not the checkout,
the installed ``rss-pin`` then describes both platforms, solves IK, simulates, identifies a
synthetic log and runs a docking's loop. A data file missing from the wheel fails one of them.

The wheel carries the compiled core (rss_pin._native), built with it: the installed commands run
compiled from their first call, and nothing is compiled or cached when they run.
"""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

def _run(cmd, cwd, timeout=600, env=None):
    out = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)
    assert out.returncode == 0, f"{cmd}: {out.stdout}\n{out.stderr}"
    return out.stdout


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
                  "import rss_pin, rss_pin.urdf, importlib.resources as r; print(rss_pin.__file__); "
                  "print(r.files('rss_pin.urdf')); print(rss_pin.__version__)"], work).split()
    assert str(venv) in where[0] and str(venv) in where[1] and str(ROOT) not in where[0]
    for name in ("slide.urdf", "rotary.urdf", "slide.yaml", "rotary.yaml", "rss_platform.xacro",
                 "platform.urdf.xacro", "lab.yaml"):
        assert (Path(where[1]) / name).is_file(), name
    assert (Path(where[0]).parent / "py.typed").is_file()


def test_the_installed_kernels_are_the_wheel_s_compiled_module(installed):
    """A leg's length from the installed kernels (base corner (1, 1, 1), plate at the origin:
    sqrt(3)), through the wheel's own extension module; no kernel cache is written beside it, and
    numba is not imported."""
    venv, work = installed
    out = _run([str(venv / "bin" / "python"), "-c",
                "import sys, numpy as np, rss_pin._kernels as k; print(k._native.__file__); "
                "print(k.lengths(np.zeros(3), np.eye(3), np.ones((6, 3)), np.zeros((6, 3)))[0]); "
                "print('numba' in sys.modules)"], work).split()
    assert str(venv) in out[0] and out[0].endswith(".so"), out[0]
    assert float(out[1]) == pytest.approx(3 ** 0.5, rel=1e-15)
    assert out[2] == "False"
    package = Path(out[0]).parent
    assert not list(package.rglob("*.nbi")) and not list(package.rglob("*.nbc"))
    assert not list(package.rglob("*.cpp")), "the C++ sources are built, not shipped"


def test_installed_command_runs_from_elsewhere(installed):
    venv, work = installed
    cli = str(venv / "bin" / "rss-pin")
    assert _run([cli, "--version"], work).startswith("rss-pin ")
    for name in ("slide", "rotary"):
        assert json.loads(_run([cli, "describe", name, "--json"], work))["name"] == name
    (work / "poses.csv").write_text("x,y,z,roll,pitch,yaw\n0.1,0,0,0,0,0\n")
    _run([cli, "ik", "slide", "--poses", "poses.csv", "--out", "legs.csv"], work)
    assert (work / "legs.csv").read_text().startswith("l1,")
    _run([cli, "simulate", "rotary", "--scenario", "impulse", "--duration", "0.5", "--dt", "0.004",
            "--out", "run.csv"], work)
    _run([cli, "synthetic-log", "--duration", "20", "--out", "log.csv"], work)
    _run([cli, "identify", "log.csv", "--method", "joint", "--json", "payload.json"], work)
    assert json.loads((work / "payload.json").read_text())["mass"] == pytest.approx(79.5, rel=0.01)
    # the docking's files (the lab layout, both platforms, the emulated lab) and its loop
    assert "compensation: model" in _run([cli, "dock", "--print-config"], work)
    out = _run([str(venv / "bin" / "python"), "-c",
                  "from rss_pin.simulator.loop import Docking; "
                  "log = Docking({'contact': {'gap': 0.004}}, prepare=False).run(0.3); "
                  "print(log.column('contact_force').max())"], work)
    assert 100.0 < float(out) < 1000.0  # the probe met the face at 5 cm/s: hundreds of newtons
    # the lab runtime's subpackage and its defaults (from the shipped layout)
    assert "sensors:" in _run([cli, "lab", "config"], work)
