"""The sweep file: a job, its base configuration, the axes to sweep, and how to sample them.

.. code-block:: yaml

    job: dock                  # dock | compare | identify
    base: {duration: 4.0}      # the job's own configuration (for dock: the keys of its CONFIG)
    grid:                      # every combination; dotted keys reach into base
      delay: [0.0, 0.004, 0.008]
      contact.stiffness: {logspace: [4, 6, 3]}   # also {linspace: [a, b, n]}, {range: [start, stop, step]}
    random: {samples: 0, seed: 1, axes: {}}      # optional Monte Carlo within every grid point
    figures: [peak_force, restitution_error]     # optional: the figures mapped (default the job's main one)

A key's last part may index a vector: ``chaser.velocity[0]`` (its results' column has that name).
An axis is a list of values, ``{logspace: [a, b, n]}`` (``n`` values from ``10**a`` to ``10**b``),
``{linspace: [a, b, n]}`` or ``{range: [start, stop, step]}`` (``stop`` included when the steps land
on it). ``random.axes`` take the same forms: each of the ``samples`` draws per grid point takes a
list's values with equal chance, a ``range``/``linspace`` uniformly over its span and a ``logspace``
log-uniformly. Every point is checked by the job before any task runs
(:class:`~rss_pin.errors.ConfigError` naming the key and the value).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from ..io import read_yaml
from .jobs import JOBS

FORMS = ("logspace", "linspace", "range")
MAX_POINTS = 1_000_000


@dataclass
class Axis:
    """One swept key: its values, and the form they were given in (for random sampling)."""

    key: str
    values: list
    form: str = "list"  # list | logspace | linspace | range

    def draw(self, rng: np.random.Generator):
        """One random value of the axis (see the module docstring).

        Args:
            rng: The generator.

        Returns:
            A value: one of a list, or uniform (in log for ``logspace``) between its bounds.
        """
        if self.form == "list":
            return self.values[int(rng.integers(len(self.values)))]
        lo, hi = min(self.values), max(self.values)
        if self.form == "logspace":
            return float(10.0 ** rng.uniform(math.log10(lo), math.log10(hi)))
        return float(rng.uniform(lo, hi))


@dataclass
class Sweep:
    """A checked sweep: ``job``, its ``base`` configuration, ``grid`` and ``random`` axes."""

    job: str
    base: dict
    grid: list[Axis]
    random: list[Axis] = field(default_factory=list)
    samples: int = 0
    seed: int = 0
    source: str = "<sweep>"
    figures: list[str] = field(default_factory=list)  # the figures of merit mapped (default: the job's main one)

    @property
    def keys(self) -> list[str]:
        return [a.key for a in self.grid] + [a.key for a in self.random]

    def points(self) -> list[dict]:
        """Every point of the sweep, reproducibly (one generator seeded by ``seed``).

        Returns:
            The grid's product, each with ``samples`` random draws when there are random axes.
        """
        rng = np.random.default_rng(self.seed)
        out = []
        for combo in itertools.product(*(a.values for a in self.grid)):
            point = dict(zip((a.key for a in self.grid), combo, strict=True))
            if self.random and self.samples:
                for _ in range(self.samples):
                    out.append({**point, **{a.key: a.draw(rng) for a in self.random}})
            else:
                out.append(point)
        return out


def point_key(job: str, base: dict, point: dict, version: str) -> str:
    """The identity of a point's result, so that a resumed sweep knows what it has.

    Args:
        job: The job's name.
        base: The sweep's base configuration.
        point: The point.
        version: The code's version.

    Returns:
        A 16-digit hex key.
    """
    text = json.dumps({"job": job, "base": base, "point": point, "version": version}, sort_keys=True, default=str)
    return hashlib.sha1(text.encode()).hexdigest()[:16]


def _scalar(value, key, path):
    if isinstance(value, bool) or value is None or isinstance(value, int | float | str):
        if isinstance(value, float) and not math.isfinite(value):
            raise ConfigError(path, key, value, "must be finite")
        return value
    if isinstance(value, list) and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value):
        return value  # a vector value (a velocity, an offset)
    raise ConfigError(path, key, value, "must be a number, a string, a boolean or a list of numbers")


def _axis(key, value, path) -> Axis:
    where = f"grid.{key}"
    if isinstance(value, list):
        if not value:
            raise ConfigError(path, where, value, "an empty axis: give at least one value")
        return Axis(key, [_scalar(v, where, path) for v in value])
    if isinstance(value, dict) and len(value) == 1 and next(iter(value)) in FORMS:
        form, args = next(iter(value.items()))
        if (not isinstance(args, list) or len(args) != 3
                or not all(isinstance(a, int | float) and not isinstance(a, bool) and math.isfinite(a) for a in args)):
            raise ConfigError(path, where, value, f"{form} takes three finite numbers")
        a, b, n = args
        if form in ("logspace", "linspace"):
            if not (float(n).is_integer() and n >= 1):
                raise ConfigError(path, where, value, f"{form}'s count must be a whole number >= 1")
            vals = np.logspace(a, b, int(n)) if form == "logspace" else np.linspace(a, b, int(n))
        else:
            if n == 0 or (b - a) / n < 0:
                raise ConfigError(path, where, value, "range's step must be non-zero and lead from start to stop")
            count = int(math.floor((b - a) / n + 1e-9)) + 1
            if count > MAX_POINTS:
                raise ConfigError(path, where, value, f"{count} values, more than {MAX_POINTS}")
            vals = a + n * np.arange(count)
        return Axis(key, [float(v) for v in vals], form)
    raise ConfigError(path, where, value, f"must be a list or one of {{{', '.join(f + ': [a, b, n]' for f in FORMS)}}}")


def load_sweep(source, path="<sweep>") -> Sweep:
    """Load and check a sweep, every point by its job too.

    Args:
        source: A YAML path or a mapping with ``job``, ``base`` and ``grid`` or ``random``.
        path: The file the mapping came from, for errors.

    Returns:
        The sweep.

    Raises:
        ConfigError: A key, an axis or a point is wrong (the file, the key and the value named),
            or the YAML file cannot be read or parsed.
    """
    if isinstance(source, str | Path):
        path = str(source)
        doc = read_yaml(source)
    else:
        doc = source
    if not isinstance(doc, dict):
        raise ConfigError(path, "(top)", doc, "must be a mapping with job, base, grid")
    extra = set(doc) - {"job", "base", "grid", "random", "figures"}
    if extra:
        k = sorted(extra)[0]
        raise ConfigError(path, k, doc[k], "unknown key; expected job, base, grid, random, figures")
    job = doc.get("job")
    if not isinstance(job, str) or job not in JOBS:
        raise ConfigError(path, "job", job, f"must be one of {', '.join(JOBS)}")
    base = doc.get("base") or {}
    if not isinstance(base, dict):
        raise ConfigError(path, "base", base, "must be a mapping (the job's configuration)")
    grid = doc.get("grid") or {}
    if not isinstance(grid, dict):
        raise ConfigError(path, "grid", grid, "must be a mapping of key: values")
    axes = [_axis(str(k), v, path) for k, v in grid.items()]
    rnd = doc.get("random") or {}
    if not isinstance(rnd, dict) or set(rnd) - {"samples", "seed", "axes"}:
        raise ConfigError(path, "random", rnd, "must be {samples: N, seed: S, axes: {key: values}}")
    samples, seed = rnd.get("samples", 0), rnd.get("seed", 0)
    for name, v in (("samples", samples), ("seed", seed)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise ConfigError(path, f"random.{name}", v, "must be a whole number >= 0")
    raxes_doc = rnd.get("axes") or {}
    if not isinstance(raxes_doc, dict):
        raise ConfigError(path, "random.axes", raxes_doc, "must be a mapping of key: values")
    raxes = [_axis(str(k), v, path) for k, v in raxes_doc.items()]
    dup = {a.key for a in axes} & {a.key for a in raxes}
    if dup:
        k = sorted(dup)[0]
        raise ConfigError(path, f"random.axes.{k}", raxes_doc[k], "already a grid axis")
    if raxes and not samples:
        raise ConfigError(path, "random.samples", samples, "random axes need samples >= 1")
    figures = doc.get("figures", [JOBS[job].figure])
    if isinstance(figures, str):
        figures = [figures]
    if not isinstance(figures, list) or not figures:
        raise ConfigError(path, "figures", figures, "must be a list of the job's figures")
    for k, f in enumerate(figures):
        if f not in JOBS[job].figures:
            raise ConfigError(path, f"figures[{k}]", f, f"not a figure of {job}; one of {', '.join(JOBS[job].figures)}")
    sweep = Sweep(job, base, axes, raxes, samples, seed, path, list(figures))
    n = math.prod(len(a.values) for a in axes) * (samples if raxes else 1)
    if n > MAX_POINTS:
        raise ConfigError(path, "grid", n, f"{n} points, more than {MAX_POINTS}")
    JOBS[job].check(sweep)
    return sweep
