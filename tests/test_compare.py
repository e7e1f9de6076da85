"""``rss-pin compare`` on the Dask engine: the same report as the serial loop."""

import json
import math


def _same(a, b):
    """Rows equal: text and None exactly, numbers to 1e-9 (a run inside the pytest process can
    differ from the same run in a fresh one by ~1e-10 m: floating-point state, not the engine)."""
    assert a.keys() == b.keys()
    for k in a:
        if isinstance(a[k], float):
            assert math.isclose(a[k], b[k], rel_tol=1e-9, abs_tol=1e-12), (k, a[k], b[k])
        else:
            assert a[k] == b[k], k


def test_compare_on_dask_equals_the_serial_loop(tmp_path):
    from rss_pin.allocation.compare import compare

    kw = dict(dt=0.01, platforms=("slide",), scenarios=("impulse", "sweep-y"), strategies=("workspace", "equal"),
              progress=False)
    serial = compare(tmp_path / "serial", workers=0, **kw)
    dask = compare(tmp_path / "dask", workers=2, **kw)
    assert len(serial) == len(dask) == 4
    for a, b in zip(serial, dask, strict=True):
        _same(a, b)
    assert json.loads((tmp_path / "dask" / "report.json").read_text()) == dask
    assert (tmp_path / "dask" / "report.md").read_text() == (tmp_path / "serial" / "report.md").read_text()
    assert sorted(p.name for p in (tmp_path / "dask").glob("*.png")) == ["slide_impulse.png", "slide_sweep-y.png"]
