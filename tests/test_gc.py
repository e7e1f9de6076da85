"""The loops' hold on the garbage collector (rss_pin._gc): off and frozen for a run, put back
as it was after it -- also after a failure, with a freeze made before left alone, and after the
last of overlapping holds."""

import gc

import pytest

from rss_pin._gc import hold_collections


@pytest.fixture(autouse=True)
def collector_as_found():
    enabled = gc.isenabled()
    yield
    gc.unfreeze()
    if enabled:
        gc.enable()


def test_held_then_put_back():
    assert gc.isenabled() and gc.get_freeze_count() == 0
    restore = hold_collections()
    assert not gc.isenabled() and gc.get_freeze_count() > 0
    restore()
    assert gc.isenabled() and gc.get_freeze_count() == 0


def test_a_disabled_collector_stays_disabled_and_a_freeze_made_before_stays():
    gc.disable()
    gc.freeze()
    frozen = gc.get_freeze_count()
    restore = hold_collections(collect=True)
    assert not gc.isenabled()
    restore()
    # still frozen (less what reference counting freed meanwhile), not unfrozen
    assert not gc.isenabled() and gc.get_freeze_count() > frozen // 2


def test_overlapping_holds_end_with_the_last():
    a = hold_collections()
    b = hold_collections()
    a()
    a()  # (a second call ends nothing more)
    assert not gc.isenabled() and gc.get_freeze_count() > 0  # b still holds
    b()
    assert gc.isenabled() and gc.get_freeze_count() == 0

