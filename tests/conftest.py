import numpy as np
import pytest

from rss_pin import load_platform
from rss_pin.platform.kinematics import reachable_batch
from rss_pin.spatial import rpy_to_matrix_batch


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
