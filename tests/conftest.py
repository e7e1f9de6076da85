import io
import os
import shutil
import time

import numpy as np
import pytest

from rss_pin import load_platform
from rss_pin.platform.kinematics import reachable_batch
from rss_pin.spatial import rpy_to_matrix_batch

#: reruns of a ``realtime`` test: a lab run over the network, the runtime and the emulated lab two
#: processes keeping real time on this shared 2-core machine. Its assertions are of what the run did
#: (limits, holds, physics), so a defect fails both runs; a stall of the machine can spoil one (a
#: shared machine can run several times slower for minutes, and miss hundreds of a run's
#: deadlines). pytest's summary counts the reruns.
REALTIME_RERUNS = 1


@pytest.hookimpl(tryfirst=True)  # (before ``-m`` selects by marker: a realtime test is serial too)
def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.get_closest_marker("realtime") is not None or item.get_closest_marker("alone") is not None:
            item.add_marker(pytest.mark.flaky(reruns=REALTIME_RERUNS, reruns_delay=2))
            item.add_marker(pytest.mark.serial)
        if "browser" in getattr(item, "fixturenames", ()):  # chromium renders in software: beside two
            item.add_marker(pytest.mark.serial)  # busy test processes a screenshot outlasted its 30 s
            # (and beside another browser: the serial part runs two tests at a time, never two of these)
            item.add_marker(pytest.mark.xdist_group("browser"))


@pytest.fixture(scope="session", params=["slide", "rotary"])
def platform(request):
    return load_platform(request.param)


@pytest.fixture(scope="session")
def slide():
    return load_platform("slide")


@pytest.fixture(scope="session")
def rotary():
    return load_platform("rotary")


def random_reachable(platform, n, seed=0, scale=(0.5, 0.5, 0.35, 0.45, 0.45, 0.6)):
    """n random reachable poses (p, R) as (n, 3), (n, 3, 3), and their offsets."""
    rng = np.random.default_rng(seed)
    out_p, out_R, out_o = [], [], []
    while sum(len(x) for x in out_p) < n:
        off = rng.uniform(-1, 1, (4 * n, 6)) * np.asarray(scale)
        p = platform.neutral_position + off[:, :3]
        R = rpy_to_matrix_batch(off[:, 3:]) @ platform.neutral_rotation
        ok = reachable_batch(platform, p, R)
        out_p.append(p[ok])
        out_R.append(R[ok])
        out_o.append(off[ok])
    return (np.concatenate(out_p)[:n], np.concatenate(out_R)[:n], np.concatenate(out_o)[:n])


def assert_rows_close(a: list, b: list, rel: float, abs_tol: float) -> None:
    """Two lists of result rows alike: the same keys; text, None and booleans exactly; numbers to
    ``rel`` (and ``abs_tol``). A run's last digits can depend on what its process ran before (see
    tests/test_compare.py), so results of different processes are held to a tolerance."""
    import math

    assert len(a) == len(b)
    for ra, rb in zip(a, b, strict=True):
        assert ra.keys() == rb.keys()
        for k, v in ra.items():
            if isinstance(v, float) and not isinstance(rb[k], bool):
                assert math.isclose(v, rb[k], rel_tol=rel, abs_tol=abs_tol), (k, v, rb[k])
            else:
                assert v == rb[k], k


# -- a real browser (tests/test_replay.py, tests/test_live.py) ----------------------------------------

@pytest.fixture(scope="session")
def browser():
    exe = shutil.which("chromium")
    if exe is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is not installed: .ci/run installs it (apt-get install chromium)")
        pytest.skip("no chromium here (apt-get install chromium); under CI this fails instead")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        # the flags: no sandbox (root), and no background connections (this machine's network is closed)
        b = p.chromium.launch(executable_path=exe, timeout=60_000,
                              args=["--no-sandbox", "--disable-gpu", "--disable-background-networking",
                                    "--disable-component-update", "--disable-sync", "--no-first-run"])
        yield b
        b.close()


def screen_region(page) -> np.ndarray:
    """The screenshot's platforms region (the middle of the canvas, left of the control panel)."""
    from PIL import Image

    img = np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("L"), float)
    h, w = img.shape
    return img[int(0.3 * h): int(0.8 * h), int(0.2 * w): int(0.7 * w)]


def poll(fn, timeout: float, what: str):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = fn()
        if value is not None:
            return value
        time.sleep(0.5)
    pytest.fail(f"timed out after {timeout:g} s waiting for {what}")


def open_page(browser, url):
    page = browser.new_page(viewport={"width": 1280, "height": 800})
    page.goto(url, timeout=90_000)
    page.get_by_text("Connected").wait_for(timeout=90_000)
    return page
