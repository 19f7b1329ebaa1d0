"""Threshold curves: statistics over aligned records, alpha search, files."""

import numpy as np
import pytest

from acsflow.fdi.decision.thresholds import Thresholds, build, search_alphas


def records(seed, b=40, n=300, bias=0.0):
    """Filtered fault-free records (B, T) and their minutes since the setpoint change
    (one change at the first sample), as the detectors log them; 6-s samples."""
    rng = np.random.default_rng(seed)
    since = np.tile(np.arange(n) * 0.1, (b, 1))
    return bias + 0.01 * rng.standard_normal((b, n)), since


TIME_S = np.arange(300) * 6.0


def test_curves_are_mean_and_std_of_the_filtered_residuals():
    filtered, since = records(1)
    th = build(filtered, since, alpha_upper=3.0, alpha_lower=-4.0)
    np.testing.assert_allclose(th.mean, filtered.mean(axis=0), atol=1e-15)
    np.testing.assert_allclose(th.std, filtered.std(axis=0), rtol=1e-9)
    np.testing.assert_allclose(th.upper, th.mean + 3.0 * th.std)
    np.testing.assert_allclose(th.lower, th.mean - 4.0 * th.std)
    assert th.times_min[1] == pytest.approx(0.1)
    assert (th.window, build(filtered, since, approach="training").window) == (250, 305)


def test_alpha_search_is_the_smallest_clean_alpha_of_the_grid():
    """The bisection finds what a linear scan finds, for any flags that shrink with α (here
    a sample beyond the band, no persistence)."""
    train, (filtered, since) = build(*records(2)), records(3)

    def flags_of(th):
        up = np.interp(since, th.times_min, th.upper)
        lo = np.interp(since, th.times_min, th.lower)
        return (filtered > up) | (filtered < lo)

    th = search_alphas(train, flags_of, margin=1.25)
    grid = np.arange(0.5, 60.0, 0.25)
    up = next(a for a in grid if not flags_of(train.with_alphas(a, -1e9)).any())
    lo = next(a for a in grid if not flags_of(train.with_alphas(1e9, -a)).any())
    assert (th.alpha_upper, th.alpha_lower) == pytest.approx((1.25 * up, -1.25 * lo))
    floored = search_alphas(train, flags_of, margin=1.0, floor=50.0)
    assert (floored.alpha_upper, floored.alpha_lower) == (50.0, -50.0)


def test_alpha_search_on_the_decision_diagram_replayed():
    """Raw fault-free residuals of a 25-min design: decision.yaml's 25-min average, band and
    20-min persistence (replayed, fdi/studies/replays.py) give no flag with the searched
    α on fresh records, and flag a 5-sigma bias of the filtered residual."""
    from acsflow.fdi.studies import physics_detector, replays

    rng = np.random.default_rng(7)
    raw = lambda bias=0.0: bias + 0.01 * rng.standard_normal((6, 400))  # noqa: E731
    sp = np.zeros((6, 400))
    design = raw()
    train = build(*physics_detector.filtered(design, sp, 250), steady_min=5.0)
    th = search_alphas(train, replays.decision_flags(design, sp), margin=1.25)
    assert not replays.decision_flags(raw(), sp)(th).any()
    spread = th.std_floor
    assert replays.decision_flags(raw(5 * th.alpha_upper * spread), sp)(th)[:, -1].all()


def test_round_trip_and_corrupt_file(tmp_path):
    th = build(*records(6), approach="training")
    path = str(tmp_path / "th.npz")
    th.save(path)
    back = Thresholds.load(path)
    np.testing.assert_array_equal(back.upper, th.upper)
    assert (back.window, back.approach, back.alpha_lower) == (305, "training", -9.0)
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
    build(*records(6)).save(path)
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
