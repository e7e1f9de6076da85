"""Every notebook in notebooks/ executes top to bottom without error, and its committed outputs are
what it prints now (the documentation renders the committed ones: ``make notebooks`` refreshes them).

Numbers are compared to 1 % (a last digit may move between machines); every other character of a
printed line must match.
"""

import re
from pathlib import Path

import nbclient
import nbformat
import pytest

NOTEBOOKS = sorted((Path(__file__).resolve().parent.parent / "notebooks").glob("*.ipynb"))
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def _printed(nb) -> list[str]:
    """Each code cell's printed text (its stdout streams), in order."""
    return ["".join(o.get("text", "") for o in c.get("outputs", []) if o.get("output_type") == "stream"
                    and o.get("name") == "stdout") for c in nb.cells if c.cell_type == "code"]


def _same(now: str, committed: str) -> bool:
    if _NUMBER.sub("#", now) != _NUMBER.sub("#", committed):
        return False
    for a, b in zip(_NUMBER.findall(now), _NUMBER.findall(committed), strict=True):
        x, y = float(a), float(b)
        if abs(x - y) > 0.01 * max(abs(x), abs(y)) + 1e-6:
            return False
    return True


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_executes_and_its_outputs_are_current(path, monkeypatch):
    monkeypatch.delenv("MPLBACKEND", raising=False)  # (the inline backend: figures as outputs, as committed)
    committed = nbformat.read(path, as_version=4)
    nb = nbformat.read(path, as_version=4)
    nbclient.NotebookClient(nb, timeout=300, kernel_name="python3",
                            resources={"metadata": {"path": str(path.parent)}}).execute()
    now, then = _printed(nb), _printed(committed)
    assert any(then), f"{path.name} is committed without its outputs: run make notebooks"
    for k, (a, b) in enumerate(zip(now, then, strict=True)):
        assert _same(a, b), f"{path.name}, code cell {k + 1}: prints\n{a}\nbut the committed output is\n{b}\n" \
                            "(run make notebooks)"
    figures = sum(1 for c in committed.cells if c.cell_type == "code" for o in c.get("outputs", [])
                  if "image/png" in o.get("data", {}))
    assert figures == sum(1 for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
                          if "image/png" in o.get("data", {}))


def test_numbers_are_compared_to_a_percent():
    assert _same("e 0.8485 for 0.8485", "e 0.8486 for 0.8485")
    assert not _same("e 0.8485 for 0.8485", "e 0.9000 for 0.8485")
    assert not _same("e 0.8485 for 0.8485", "f 0.8485 for 0.8485")
