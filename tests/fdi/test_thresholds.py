"""Threshold curves: statistics over aligned records, alpha search, files."""

import numpy as np
import pytest

from acsflow.fdi.thresholds import Thresholds, build, search_alphas


def records(seed, b=40, n=300, bias=0.0):
    rng = np.random.default_rng(seed)
    setpoint = np.full((b, n), 0.1)  # one change before t = 0: time counts from 0
    return bias + 0.01 * rng.standard_normal((b, n)), setpoint


def test_curves_are_mean_and_std_of_the_filtered_records():
    residual, setpoint = records(1)
    th = build(residual, setpoint, window=10, alpha_upper=3.0, alpha_lower=-4.0)
    from acsflow.fdi.decision import moving_average
    filtered = moving_average(residual, 10)
    np.testing.assert_allclose(th.mean, filtered.mean(axis=0), atol=1e-15)
    np.testing.assert_allclose(th.std, filtered.std(axis=0), rtol=1e-9)
    np.testing.assert_allclose(th.upper, th.mean + 3.0 * th.std)
    np.testing.assert_allclose(th.lower, th.mean - 4.0 * th.std)
    assert th.times_min[1] == pytest.approx(0.1)


def test_alpha_search_gives_no_false_alarm_and_detects_a_bias():
    train, sp = records(2)
    th = search_alphas(build(train, sp, window=25), *records(3), margin=1.25)
    assert not th.decide(*records(4)).flag.any()               # fresh fault-free records
    faulty, sp = records(5, bias=0.02)
    assert th.decide(faulty, sp).flag[:, -1].all()              # a 2-sigma-raw bias is seen


def test_round_trip_and_corrupt_file(tmp_path):
    th = build(*records(6), window=30)
    path = str(tmp_path / "th.npz")
    th.save(path)
    back = Thresholds.load(path)
    np.testing.assert_array_equal(back.upper, th.upper)
    assert (back.window, back.approach, back.alpha_lower) == (30, "recall", -5.0)
    data = open(path, "rb").read()
    open(path, "wb").write(data[: len(data) // 2])
    with pytest.raises(ValueError, match="th.npz: not a threshold file"):
        Thresholds.load(path)


@pytest.mark.parametrize("field,value", [("window", 0), ("window", 10**9), ("sample_s", -6.0),
                                         ("persist_min", float("nan")),
                                         ("alpha_upper", float("inf")), ("std_floor", -1.0),
                                         ("approach", "magic")])
def test_out_of_bounds_threshold_file_refused_naming_the_field(tmp_path, field, value):
    import json

    path = str(tmp_path / "th.npz")
    build(*records(6), window=30).save(path)
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(str(arrays["_manifest"]))
    meta[field] = value
    arrays["_manifest"] = np.array(json.dumps(meta))
    np.savez(path, **arrays)
    with pytest.raises(ValueError, match=f"th.npz: {field} = .* is out of bounds"):
        Thresholds.load(path)


def test_text_file_is_not_a_threshold_file(tmp_path):
    path = tmp_path / "th.npz"
    path.write_text("hello")
    with pytest.raises(ValueError, match="th.npz: not a threshold file") as err:
        Thresholds.load(str(path))
    assert "pickle" not in str(err.value)
