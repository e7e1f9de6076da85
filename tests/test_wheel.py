"""The wheel carries everything the library reads at run time.

The wheel is built from this checkout and installed, without dependencies, into a fresh virtual
environment outside it; the dependencies are read from the test's own environment through a path
entry placed after the new environment's site-packages (so the wheel's rss_pin, not this
checkout's, is the one imported -- the test asserts it). From a directory that is not the checkout,
the installed ``rss-pin`` then describes both platforms, solves IK, simulates, identifies a
synthetic log and docks. A data file missing from the wheel fails one of them.
"""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _run(cmd, cwd, timeout=600):
    out = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout)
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
                  "import rss_pin, rss_pin.data, importlib.resources as r; print(rss_pin.__file__); "
                  "print(r.files('rss_pin.data')); print(rss_pin.__version__)"], work).split()
    assert str(venv) in where[0] and str(venv) in where[1] and str(ROOT) not in where[0]
    for name in ("slide.urdf", "rotary.urdf", "slide.yaml", "rotary.yaml", "rss_platform.xacro",
                 "platform.urdf.xacro", "lab.yaml"):
        assert (Path(where[1]) / name).is_file(), name
    assert (Path(where[0]).parent / "py.typed").is_file()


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
    (work / "dock.yaml").write_text("duration: 1.0\ncontact: {gap: 0.02}\n")
    s = json.loads(_run([cli, "dock", "dock.yaml", "--out", "dock.parquet", "--json", "s.json"], work))
    assert abs(s["restitution"] - s["restitution_ideal"]) < 0.01
    # the lab runtime's subpackage and its defaults (from the shipped layout)
    assert "sensors:" in _run([cli, "lab", "config"], work)
