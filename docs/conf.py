"""Sphinx configuration of the rss_pin documentation (``make docs``; warnings are errors).

Two pages are generated here before each build, from the code and the measurements, so that they
cannot drift: ``_generated/equations.md`` (every equation of the paper and the code objects whose
docstrings cite it) and ``_generated/figures.md`` (the speed table of ``bench.json`` and the
figures of ``make demo`` found in ``report/``). The notebooks are copied in as committed, with
their outputs, and rendered by MyST-NB.
"""

from __future__ import annotations

import ast
import json
import re
import shutil
from pathlib import Path

from rss_pin import __version__

ROOT = Path(__file__).resolve().parents[1]
HERE = Path(__file__).resolve().parent

project = "rss_pin"
author = "the rss_pin developers"
copyright = "2026, the rss_pin developers"
release = version = __version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "myst_nb",
    "sphinxarg.ext",
]
source_suffix = {".md": "myst-nb", ".ipynb": "myst-nb", ".rst": "restructuredtext"}
nb_execution_mode = "off"  # the committed outputs (tests/test_notebooks.py holds them current)
myst_enable_extensions = ["dollarmath", "colon_fence"]
myst_heading_anchors = 3
exclude_patterns = ["_build"]
html_theme = "furo"
html_title = f"rss_pin {release}"
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_ivar = True  # "Attributes:" as fields of the class, not second descriptions of dataclass fields

# --- the paper's equations, and where the code holds each -------------------------------------------

EQUATIONS = {
    1: "the simulated spacecraft: F = M x'' - B x' + K x",
    2: "joint rates from the payload twist: q' = J^+ x' (7 columns, aux included)",
    3: "workspace-ratio error e = ws_plat - ws_aux",
    4: "the aux axis' PD force F_aux = K_d e' + K_p e",
    5: "the approximate workspace bound x_bound = plat_x,max cos(pi/2 y/y_max) cos(pi/2 z/z_max)",
    6: "the joint cost C = sum alpha_i (q_i - q0_i)^2",
    7: "its gradient along the aux axis",
    8: "the aux PD force on that gradient",
    9: "the external wrench F_ext = F_S - F_dyn",
    10: "gravity as the acceleration of {0}",
    11: "the plate's spatial acceleration",
    12: "twist and acceleration moved to the payload's centre of mass {D}",
    13: "Newton-Euler at {D} (13a), with the spatial inertia G_D (13b)",
    14: "F_dyn = -[Ad_DS]^T F_D, the sensor reads the reaction",
    15: "the static reading f_S = f_bias + m R^T g",
    16: "least squares for the mass and the force bias",
    17: "the static torque tau_S = tau_bias - [m R^T g] r",
    18: "least squares for the centre of mass and the torque bias",
    19: "least squares for the inertia",
}
_CITE = re.compile(r"Eqs?\.\s*(\d+)((?:\s*(?:-|,|and)\s*\d+)*)")


def _numbers(match: re.Match) -> list[int]:
    first = int(match.group(1))
    rest = match.group(2) or ""
    out = [first]
    for sep, num in re.findall(r"(-|,|and)\s*(\d+)", rest):
        n = int(num)
        out.extend(range(out[-1] + 1, n + 1) if sep == "-" else [n])
    return out


def _citations() -> dict[int, set[str]]:
    """Equation -> the documented objects (module, class, function) whose docstrings cite it."""
    found: dict[int, set[str]] = {}
    for base, package in ((ROOT / "rss_pin", "rss_pin"), (ROOT / "solvers", "rss_pin.solvers")):
        for path in sorted(base.rglob("*.py")):
            rel = path.relative_to(base).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            module = ".".join([package, *parts])
            if any(p.startswith("_") for p in parts) or module == "rss_pin.cli":
                continue
            tree = ast.parse(path.read_text(encoding="utf-8"))

            def visit(node, prefix, module=module):
                for m in _CITE.finditer(ast.get_docstring(node) or ""):
                    for n in _numbers(m):
                        if n in EQUATIONS:
                            found.setdefault(n, set()).add(prefix)
                for child in getattr(node, "body", []):
                    if isinstance(child, ast.FunctionDef | ast.ClassDef) and not child.name.startswith("_"):
                        visit(child, f"{prefix}.{child.name}")

            visit(tree, module)
    return found


def _equations_page() -> str:
    cites = _citations()
    lines = ["| Eq. | what it is | where the code holds it |", "|---|---|---|"]
    for n, what in EQUATIONS.items():
        where = ", ".join(f"{{py:obj}}`{o}`" for o in sorted(cites.get(n, ()))) or "(no docstring cites it)"
        lines.append(f"| {n} | {what} | {where} |")
    return "\n".join(lines) + "\n"


# --- the figures: make bench's table, make demo's pictures ------------------------------------------------


def _us(value) -> str:
    return "-" if not isinstance(value, int | float) else (f"{value:.3g}" if value < 100 else f"{value:,.0f}")


def _figures_page() -> str:
    out = ["# Figures", "", "## Speed (`make bench`)", "",
           "Medians (and the 99th percentile where `make bench` measures it: the control loop's worst",
           "ticks decide real time) kept in `bench.json`, each beside a baseline measured in the same run;",
           "absolute times move about 2x between machines, the ratios much less.", "",
           "| benchmark | median [us] | p99 [us] | baseline [us] | baseline |", "|---|---|---|---|---|"]
    for name, r in json.loads((ROOT / "bench.json").read_text()).items():
        if isinstance(r, dict):
            out.append(f"| `{name}` | {_us(r.get('median_us'))} | {_us(r.get('p99_us'))} | {_us(r.get('baseline_us'))}"
                       f" | {r.get('baseline', '')} |")
    out += ["", "## Reports (`make demo`)", ""]
    report = ROOT / "report"
    pictures = ([p for folder in ("", "sweep/", "fidelity/") for p in sorted(report.glob(f"{folder}*.png"))]
                if report.is_dir() else [])
    if not pictures:
        out.append("`make demo` has not been run in this checkout: run it, then `make docs`, to see its figures here.")
    target = HERE / "_generated" / "report"
    target.mkdir(parents=True, exist_ok=True)
    for png in pictures:
        shutil.copy2(png, target / png.name)
        out += [f"### {png.stem.replace('_', ' ')}", "", f"![{png.stem}](report/{png.name})", ""]
    return "\n".join(out) + "\n"


def _generate() -> None:
    gen = HERE / "_generated"
    gen.mkdir(exist_ok=True)
    (gen / "equations.md").write_text(_equations_page())
    (gen / "figures.md").write_text(_figures_page())
    # the notebooks as committed, outputs and all (Sphinx reads sources only below docs/)
    notebooks = gen / "notebooks"
    notebooks.mkdir(exist_ok=True)
    for nb in sorted((ROOT / "notebooks").glob("*.ipynb")):
        shutil.copy2(nb, notebooks / nb.name)


_generate()
