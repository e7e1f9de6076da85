"""Execute every notebook in notebooks/ and save it with its outputs (``make notebooks``).

The documentation renders the committed outputs, and ``tests/test_notebooks.py`` holds them to
what the notebooks print now.
"""

import os
import sys
from pathlib import Path

import nbclient
import nbformat

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"


def main(names) -> None:
    os.environ.pop("MPLBACKEND", None)  # (the kernel's inline backend: the figures become outputs)
    for path in sorted(NOTEBOOKS.glob("*.ipynb")):
        if names and path.stem not in names:
            continue
        nb = nbformat.read(path, as_version=4)
        nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                                resources={"metadata": {"path": str(NOTEBOOKS)}}).execute()
        for cell in nb.cells:  # (the run's own bookkeeping: not a result)
            cell.get("metadata", {}).pop("execution", None)
        nbformat.write(nb, path)
        print(path.name)


if __name__ == "__main__":
    main(sys.argv[1:])
