"""Identification on synthetic logs: recovered ground truth, diagnostics, and zero-g compensation."""

import json
import warnings

import numpy as np
import pytest

from rss_pin.cli import main
from rss_pin.io import write_sensor_log
from rss_pin.zerog.identification import IdentifiabilityWarning, IdentificationError, identify, identify_log
from rss_pin.zerog.payload import compensate_log
from rss_pin.zerog.synthetic import dynamic_program, make_log, paper_program, ur20_payload


@pytest.fixture(scope="module")
def truth(slide):
    return ur20_payload(slide)


@pytest.fixture(scope="module")
def dynamic_log(slide, truth):
    return make_log(slide, truth, dynamic_program(slide), pushes=0, seed=11)


@pytest.fixture(scope="module")
def paper_log(slide, truth):
    return make_log(slide, truth, paper_program(slide), seed=12)


def _errors(res, log, truth):
    pl = res.payload
    b = log.truth["bias"]
    return (abs(pl.mass - truth.mass) / truth.mass, np.abs(pl.com - truth.com).max(),
            np.linalg.norm(pl.inertia - truth.inertia) / np.linalg.norm(truth.inertia),
            np.abs(res.force_bias - b[:3]).max(), np.abs(res.torque_bias - b[3:]).max())


@pytest.mark.parametrize("program", [paper_program, dynamic_program])
def test_excitation_programs_stay_within_reach_and_leg_speed(slide, rotary, program):
    for P in (slide, rotary):
        prog = program(P)
        check = prog.check(rate=250.0)
        assert check["reachable"] and check["peak_leg_speed"] <= check["leg_speed_limit"], check
    assert paper_program(slide).duration * 250 == pytest.approx(62_875)  # 125 poses, ~62,500 samples


def test_payload_is_the_papers_79_5_kg(truth):
    assert truth.mass == pytest.approx(79.5, abs=1e-9)


@pytest.mark.parametrize("method", ["joint", "consistent"])
def test_dynamic_excitation_recovers_everything(slide, dynamic_log, truth, method):
    res = identify_log(dynamic_log, slide.sensor_placement, method)
    dm, dc, dI, dfb, dtb = _errors(res, dynamic_log, truth)
    assert dm < 1e-3 and dc < 1e-3 and dI < 0.05 and dfb < 0.2 and dtb < 0.02, (dm, dc, dI, dfb, dtb)
    assert res.diagnostics["physically_consistent"] and res.inertia_identified
    assert res.diagnostics["rank"] == 16
    d = res.diagnostics
    assert d["residual_rms_force"] < 1.0 and d["std"]["m"] < 0.05


def test_paper_program_and_the_sequential_method(slide, paper_log, truth):
    seq = identify_log(paper_log, slide.sensor_placement, "sequential")
    joint = identify_log(paper_log, slide.sensor_placement, "joint")
    # the paper's method ignores the motion between poses: close, but the joint fit is far closer
    assert abs(seq.payload.mass - 79.5) < 1.0
    assert abs(joint.payload.mass - 79.5) < 0.08 < abs(seq.payload.mass - 79.5) + 0.08
    assert seq.diagnostics["steps"]["eq16"]["mass"] == pytest.approx(seq.payload.mass)


def test_static_poses_leave_inertia_unidentifiable_and_say_so(slide, paper_log):
    v = paper_log.truth["v"]
    static = np.linalg.norm(v, axis=1) < 1e-9  # the holds only
    assert static.sum() > 10_000
    zeros = np.zeros((static.sum(), 6))
    with pytest.warns(IdentifiabilityWarning, match="Ixx"):
        res = identify(paper_log.rotations[static], zeros, zeros, paper_log.wrench[static],
                       slide.sensor_placement, "joint")
    assert not res.inertia_identified and res.to_dict()["inertia"] is None
    assert {"Ixx", "Iyy", "Izz"} <= set(res.diagnostics["unidentifiable"])
    assert abs(res.payload.mass - 79.5) < 0.05  # mass and centre of mass are still found
    with pytest.warns(IdentifiabilityWarning):
        cons = identify(paper_log.rotations[static], zeros, zeros, paper_log.wrench[static],
                        slide.sensor_placement, "consistent")
    assert cons.diagnostics["physically_consistent"]


def test_too_few_samples(slide):
    with pytest.raises(IdentificationError, match="at least 4"):
        identify(np.eye(3)[None], np.zeros((1, 6)), np.zeros((1, 6)), np.zeros((1, 6)), slide.sensor_placement)


def test_saturated_samples_are_left_out_and_counted(slide, dynamic_log):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentifiabilityWarning)
        res = identify_log(dynamic_log, slide.sensor_placement, "joint", force_limit=760.0)
    assert res.diagnostics["saturated_samples"] > 0
    assert res.diagnostics["samples"] == len(dynamic_log.t) - res.diagnostics["saturated_samples"]


@pytest.mark.parametrize("rate", [250.0, 1000.0])
def test_causal_compensation_removes_97_percent_with_pushes(slide, truth, rate):
    log = make_log(slide, truth, dynamic_program(slide, duration=40.0), rate=rate, pushes=8, seed=5)
    res = identify_log(make_log(slide, truth, dynamic_program(slide), rate=rate, seed=6), slide.sensor_placement)
    F = compensate_log(log, res.payload, slide.sensor_placement, res.force_bias, res.torque_bias)
    Ft = log.truth["F_ext"]
    n0 = int(0.16 * rate) + 1  # the estimator's window filling
    before = np.sqrt(((log.wrench - Ft)[n0:] ** 2).mean(axis=0))  # uncompensated: F_ext taken as F_S
    after = np.sqrt(((F - Ft)[n0:] ** 2).mean(axis=0))
    assert 1 - np.linalg.norm(after[:3]) / np.linalg.norm(before[:3]) >= 0.97
    assert 1 - np.linalg.norm(after[3:]) / np.linalg.norm(before[3:]) >= 0.97
    # during the accelerations too: the worst second of the run
    acc = np.linalg.norm(log.truth["a"][:, :3], axis=1) > 0.5 * np.linalg.norm(log.truth["a"][:, :3], axis=1).max()
    assert np.sqrt(((F - Ft)[acc, :3] ** 2).mean()) < 0.03 * np.sqrt(((log.wrench - Ft)[acc, :3] ** 2).mean())


def test_cli_identify_then_compensate(tmp_path, slide, dynamic_log, truth):
    path = write_sensor_log(tmp_path / "log.csv", dynamic_log)
    assert main(["identify", str(path), "--method", "consistent", "--json", str(tmp_path / "p.json")]) == 0
    out = json.loads((tmp_path / "p.json").read_text())
    assert set(out) >= {"mass", "com", "inertia", "force_bias", "torque_bias", "diagnostics"}
    assert out["mass"] == pytest.approx(79.5, rel=1e-3)
    assert main(["compensate", str(path), "--payload", str(tmp_path / "p.json"), "--out", str(tmp_path / "e.csv")]) == 0
    ext = np.loadtxt(tmp_path / "e.csv", delimiter=",", skiprows=1)
    assert ext.shape == (len(dynamic_log.t), 7)
    assert np.sqrt((ext[100:, 1:4] ** 2).mean()) < 2.0  # no pushes: F_ext ~ 0


def test_cli_compensate_flags_saturated_samples(tmp_path, dynamic_log, capsys):
    path = write_sensor_log(tmp_path / "log.csv", dynamic_log)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentifiabilityWarning)
        assert main(["identify", str(path), "--json", str(tmp_path / "p.json")]) == 0
    assert main(["compensate", str(path), "--payload", str(tmp_path / "p.json"), "--force-limit", "760",
                 "--out", str(tmp_path / "e.csv")]) == 0
    assert "samples at the sensor's range" in capsys.readouterr().err
    ext = np.loadtxt(tmp_path / "e.csv", delimiter=",", skiprows=1)
    expected = (np.abs(dynamic_log.wrench[:, :3]) >= 760).any(axis=1)
    np.testing.assert_array_equal(ext[:, 7].astype(bool), expected)


def test_cli_sensor_pose_flags_are_used(tmp_path, dynamic_log, capsys):
    path = write_sensor_log(tmp_path / "log.csv", dynamic_log)
    runs = {}
    explicit = ["--sensor-xyz", "0", "0", "0.10", "--sensor-rpy", "0", "0", "0"]
    for name, flags in (("default", []), ("explicit", explicit)):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", IdentifiabilityWarning)
            assert main(["identify", str(path), *flags, "--json", str(tmp_path / f"{name}.json")]) == 0
        runs[name] = json.loads((tmp_path / f"{name}.json").read_text())
    assert runs["explicit"]["mass"] == pytest.approx(runs["default"]["mass"], rel=1e-12)
    capsys.readouterr()
    # a sensor frame that is not the one the data was taken in cannot explain it: the residual is so
    # large that the mass is not determined, and identify says so instead of writing a wrong payload
    wrong = tmp_path / "wrong.json"
    assert main(["identify", str(path), "--sensor-rpy", "0", "0", "90", "--json", str(wrong)]) == 2
    err = capsys.readouterr().err
    assert "cannot identify the mass" in err and "--sensor-rpy, in degrees" in err and not wrong.exists()
    assert "dynamic_program" not in err  # the motion is rich: excitation is not what it lacks


def test_a_fit_far_above_the_sensor_s_noise_names_the_frame_not_the_excitation(tmp_path, dynamic_log, capsys):
    # radians given to a flag read in degrees: a frame 3.14 degrees off the one the data was taken in
    path = write_sensor_log(tmp_path / "log.csv", dynamic_log)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert main(["identify", str(path), "--json", str(tmp_path / "right.json")]) == 0
    assert not caught
    right = json.loads((tmp_path / "right.json").read_text())["diagnostics"]
    # the noise read off the readings alone: the log's 0.3 N and 0.03 N m
    assert right["noise_rms_force"] == pytest.approx(0.3, rel=0.05)
    assert right["noise_rms_torque"] == pytest.approx(0.03, rel=0.05)
    assert not right["model_mismatch"] and right["residual_rms_force"] < 1.5 * right["noise_rms_force"]
    with pytest.warns(IdentifiabilityWarning) as record:
        assert main(["identify", str(path), "--sensor-rpy", "0", "0", "3.14159",
                     "--json", str(tmp_path / "off.json")]) == 0
    text = " ".join(str(w.message) for w in record)
    assert "--sensor-rpy, in degrees" in text and "units" in text and "dynamic_program" not in text
    off = json.loads((tmp_path / "off.json").read_text())["diagnostics"]
    assert off["model_mismatch"] and off["residual_rms_force"] > 5 * off["noise_rms_force"]
    assert off["lacking_excitation"] == []


# --- bad logs (issue 12, groups 1 and 9): each raises IdentificationError naming why, never a bare crash


def _cli_identify(tmp_path, log, *extra):
    path = tmp_path / "log.csv"
    write_sensor_log(path, log)
    return main(["identify", str(path), "--json", str(tmp_path / "id.json"), *extra])


def _with(log, wrench=None, position=None, n=None):
    from rss_pin.zerog.synthetic import SensorLog

    k = slice(None, n)
    return SensorLog(log.t[k], (log.position if position is None else position)[k], log.quaternion[k],
                     (log.wrench if wrench is None else wrench)[k])


@pytest.mark.parametrize("method", ["joint", "sequential", "consistent"])
def test_forces_of_the_wrong_sign_are_refused_by_every_method(dynamic_log, slide, method):
    flipped = _with(dynamic_log, wrench=-dynamic_log.wrench)
    with pytest.raises(IdentificationError, match=r"mass of -\d.*wrong sign"):
        identify_log(flipped, slide.sensor_placement, method)  # consistent no longer returns 0 kg


@pytest.mark.parametrize("method", ["joint", "sequential", "consistent"])
def test_all_zero_forces_are_no_payload(dynamic_log, slide, method):
    with pytest.raises(IdentificationError, match="mass of 0 kg"):
        identify_log(_with(dynamic_log, wrench=np.zeros_like(dynamic_log.wrench)), slide.sensor_placement, method)


def test_eight_samples_cannot_identify_the_mass(dynamic_log, slide):
    with pytest.raises(IdentificationError, match=r"cannot identify the mass .*std"):
        identify_log(_with(dynamic_log, n=8), slide.sensor_placement, "joint")


def test_one_huge_force_is_named_as_a_corrupt_sample(dynamic_log, slide, tmp_path, capsys):
    w = dynamic_log.wrench.copy()
    w[10, 0] = 1e308
    with pytest.raises(IdentificationError, match=r"sample 10: fx = 1e\+308 N"):
        identify_log(_with(dynamic_log, wrench=w), slide.sensor_placement)
    assert _cli_identify(tmp_path, _with(dynamic_log, wrench=w)) == 2
    assert not (tmp_path / "id.json").exists()  # nothing half-written
    # the sensor's range leaves it out instead, and the rest identifies the payload
    res = identify_log(_with(dynamic_log, wrench=w), slide.sensor_placement, force_limit=2000.0)
    assert res.diagnostics["saturated_samples"] == 1 and abs(res.payload.mass - 79.5) < 0.1


def test_one_huge_position_is_named_not_an_svd_failure(dynamic_log, slide):
    p = dynamic_log.position.copy()
    p[10, 0] = 1e308
    with pytest.raises(IdentificationError, match=r"samples 9 and 10 .* m/s"):
        identify_log(_with(dynamic_log, position=p), slide.sensor_placement)


def test_a_nan_sensor_placement_is_refused_by_the_cli_and_the_api(dynamic_log, slide, tmp_path, capsys):
    import pinocchio as pin

    from rss_pin.errors import NonFiniteInputError

    M = pin.SE3(np.eye(3), np.array([np.nan, 0.0, 0.0]))
    with pytest.raises(NonFiniteInputError, match="sensor placement translation"):
        identify_log(dynamic_log, M)
    assert _cli_identify(tmp_path, _with(dynamic_log, n=400), "--sensor-xyz", "nan", "0", "0") == 2
    assert "--sensor-xyz" in capsys.readouterr().err


@pytest.mark.parametrize("n", [2, 6])
def test_a_log_too_short_to_smooth_says_so(dynamic_log, slide, tmp_path, capsys, n):
    from rss_pin.errors import OutOfRangeError

    with pytest.raises(OutOfRangeError, match=f"samples in the log .* is {n}, outside \\[7"):
        identify_log(_with(dynamic_log, n=n), slide.sensor_placement)
    assert _cli_identify(tmp_path, _with(dynamic_log, n=n)) == 2
    assert capsys.readouterr().err.count("\n") == 1


@pytest.mark.parametrize("method", ["joint", "sequential", "consistent"])
def test_a_single_noise_free_pose_flags_the_mass_as_unidentifiable(slide, truth, method):
    """Issue 12 group 9: one orientation gave 0.0, 1.7 and 78.7 kg, none flagged."""
    from rss_pin.zerog.synthetic import Program

    still = Program("still", 4.0, lambda t: np.zeros((len(t), 6)) + [0.01, 0.02, 0.0, 0.05, -0.04, 0.1], slide)
    log = make_log(slide, truth, still, force_noise=0.0, torque_noise=0.0, position_noise=0.0, rotation_noise=0.0)
    with pytest.raises(IdentificationError, match="cannot identify the mass .*rank .*null space"):
        identify_log(log, slide.sensor_placement, method)


def _jolted(log, share: float, seed: int = 3):
    """``log`` with jolts in ``share`` of its samples: pairs of samples (8 ms at 250 Hz) whose
    wrench carries a short inertial force of 20-300 N at 0.3 m against the motion -- a drive
    catching up on a late setpoint, which the pose barely shows and no motion estimate over 0.3 s
    resolves."""
    rng = np.random.default_rng(seed)
    w = log.wrench.copy()
    n = len(w) // 2
    hit = np.zeros(len(w), bool)
    v = log.truth["v"][:, :3]
    for k in rng.choice(n, size=int(share * n), replace=False):
        f = -(v[2 * k] + 1e-3 * rng.normal(size=3))
        f *= rng.uniform(20.0, 300.0) / np.linalg.norm(f)
        w[2 * k: 2 * k + 2] += np.concatenate([f, np.cross([0.0, 0.0, 0.3], f)])
        hit[2 * k: 2 * k + 2] = True
    return _with(log, wrench=w), hit


@pytest.mark.parametrize("share", [0.3, 0.7])
def test_rejection_leaves_out_the_jolts_and_recovers_the_payload(slide, dynamic_log, truth, share):
    """Jolts in 30 % of the samples move the plain fit's centre of mass by millimetres (4 mm); the fit
    that rejects beyond 6 robust standard deviations leaves out every jolted sample, few others,
    and recovers the payload as from the clean log -- also past half the samples jolted, where a
    median absolute deviation would be the jolts'."""
    log, hit = _jolted(dynamic_log, share)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IdentifiabilityWarning)
        plain = identify_log(log, slide.sensor_placement, "consistent")
    assert _errors(plain, dynamic_log, truth)[1] > 2e-3
    res = identify_log(log, slide.sensor_placement, "consistent", reject=6.0)
    dm, dc, dI, dfb, dtb = _errors(res, dynamic_log, truth)
    assert dm < 1e-3 and dc < 1e-3 and dI < 0.05 and dfb < 0.2 and dtb < 0.02, (dm, dc, dI, dfb, dtb)
    assert hit.sum() <= res.diagnostics["rejected"] <= hit.sum() + 0.01 * len(hit)
    assert res.diagnostics["samples"] == len(hit) - res.diagnostics["rejected"]


def test_rejection_keeps_every_sample_of_a_normal_spread_but_the_logs_ends(slide, dynamic_log):
    """No sample of a log with normal noise alone lies 6 standard deviations out (2e-9 each) but
    where the motion estimate is extrapolated -- the log's first and last 0.05 s, at the edges of
    its smoothing window: the rejecting fit leaves out those alone, and is the plain fit without
    them; so on noise-free data (its spread at least the noise floor)."""
    res = identify_log(dynamic_log, slide.sensor_placement, "joint", reject=6.0)
    n = len(dynamic_log.t)
    edges = np.r_[0:13, n - 13:n]
    assert 0 < res.diagnostics["rejected"] <= len(edges)
    mask = np.ones(n, bool)
    mask[edges] = False
    plain = identify_log(dynamic_log, slide.sensor_placement, "joint", mask=mask)
    assert res.diagnostics["samples"] >= plain.diagnostics["samples"]
    np.testing.assert_allclose(res.pi, plain.pi, rtol=1e-4, atol=1e-4)
    # exact data: residuals of round-off, within the noise floor's spread
    from rss_pin.zerog.identification import inliers, regressor

    t = dynamic_log.truth
    A = regressor(t["rotation"], t["v"], t["a"], slide.sensor_placement)
    x = np.concatenate([ur20_payload(slide).dynamic_parameters(), t["bias"]])
    assert inliers(A, A @ x, 3.0).all()


def test_a_log_mostly_jolted_is_refused_and_a_bad_reject_named(slide, dynamic_log):
    """85 % of the samples jolted: the fit of the rest is found, and refused (fewer than a fifth
    agree)."""
    log, _ = _jolted(dynamic_log, 0.85)
    with pytest.raises(IdentificationError, match=r"samples disagree with any one rigid body by over 6 robust"):
        identify_log(log, slide.sensor_placement, "consistent", reject=6.0)
    for bad in (1.0, True, "6", float("nan"), float("inf")):
        with pytest.raises(IdentificationError, match="reject must be a number of standard deviations"):
            identify_log(dynamic_log, slide.sensor_placement, reject=bad)


def test_a_mask_leaves_out_a_corrupt_stretch(slide, dynamic_log, truth):
    """``identify_log``'s mask: a stretch of made-up wrenches (a stall's gap, bridged by a line)
    left out gives the clean log's fit; a mask of the wrong shape is named."""
    w = dynamic_log.wrench.copy()
    w[3000:3500] = np.linspace(w[3000], w[3499], 500)  # 2 s bridged
    mask = np.ones(len(w), bool)
    mask[3001:3499] = False
    clean = identify_log(_with(dynamic_log, wrench=w), slide.sensor_placement, "joint", mask=mask)
    assert max(_errors(clean, dynamic_log, truth)[:2]) < 1e-3
    assert clean.diagnostics["samples"] == len(w) - 498
    with pytest.raises(IdentificationError, match=f"mask must be {len(w)} booleans"):
        identify_log(dynamic_log, slide.sensor_placement, mask=mask[1:])


def test_cli_identify_rejects_the_jolts(tmp_path, slide, dynamic_log, capsys):
    log, hit = _jolted(dynamic_log, 0.3)
    assert _cli_identify(tmp_path, log, "--method", "consistent", "--reject", "6") == 0
    out = json.loads((tmp_path / "id.json").read_text())
    assert out["mass"] == pytest.approx(79.5, rel=1e-3)
    assert out["diagnostics"]["rejected"] >= hit.sum()
    assert f"{out['diagnostics']['rejected']} samples rejected" in capsys.readouterr().out
