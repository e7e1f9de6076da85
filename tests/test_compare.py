"""``rss-pin compare`` on the Dask engine: the same report whatever the number of workers, and
the serial loop beside it."""

import json

from conftest import assert_rows_close


def _close(a: list, b: list) -> None:
    """Rows alike, numbers to 1e-4. A saturated run's last digits depend on what ran before it in
    the same process (5e-6 relative seen at this tick: the issue's note says more), so the three
    ways of running are held to each other at 1e-4, not bit for bit."""
    assert_rows_close(a, b, rel=1e-4, abs_tol=1e-9)


def test_compare_on_dask_gives_the_report_of_the_serial_loop(tmp_path):
    from rss_pin.allocation.compare import compare

    kw = dict(dt=0.02, platforms=("slide",), scenarios=("impulse", "sweep-y"), strategies=("workspace", "equal"),
              progress=False)
    one = compare(tmp_path / "one", workers=1, **kw)
    two = compare(tmp_path / "two", workers=2, **kw)
    serial = compare(tmp_path / "serial", workers=0, **kw)
    assert [(r["scenario"], r["strategy"]) for r in two] == [(s, t) for s in ("impulse", "sweep-y")
                                                             for t in ("workspace", "equal")]
    _close(one, two)
    _close(serial, two)
    assert json.loads((tmp_path / "two" / "report.json").read_text()) == two
    md = (tmp_path / "two" / "report.md").read_text().splitlines()
    assert md[0].startswith("# Allocation strategies") and sum(x.startswith("| slide") for x in md) == 4
    assert sorted(p.name for p in (tmp_path / "two").glob("*.png")) == ["slide_impulse.png", "slide_sweep-y.png"]
