"""Every script in examples/ runs to the end and prints what it promises. (06_lab.py's run is held
when this shared machine stalls its loop for long enough: its test asks for the report, not for a
run without a hold, which tests/test_runtime.py holds in its own terms.)"""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parent.parent / "examples").glob("*.py"))
EXPECT = {"01_platform_ik.py": "forward kinematics back to the pose", "02_compare_strategies.py": "workspace: reach",
          "03_identify_payload.py": "mass 79.5", "04_docking.py": "model: restitution 0.84",
          "05_sweep.py": "again: 0 computed, 6 found already done", "06_lab.py": "holds: ",
          "07_view.py": "replay page: docking.html", "08_controller.py": "model: closing at 1.50 cm/s"}


def test_every_example_is_checked():
    assert sorted(p.name for p in EXAMPLES) == sorted(EXPECT)


@pytest.mark.parametrize("path", [pytest.param(p, marks=pytest.mark.serial) if p.name == "06_lab.py" else p
                                  for p in EXAMPLES], ids=lambda p: p.name)  # (06: a lab run, keeping real time)
def test_example_runs(path, tmp_path):
    out = subprocess.run([sys.executable, str(path)], cwd=tmp_path, capture_output=True, text=True, timeout=600,
                         env={"MPLBACKEND": "Agg", "PATH": "/usr/bin:/bin"})
    assert out.returncode == 0, out.stderr
    assert EXPECT[path.name] in out.stdout
