"""Model files: exact round trip; truncated, corrupt, mismatched and out-of-bounds files
refused in one line naming the file (and the field)."""

import json

import numpy as np
import pytest

from acsflow.fdi.observers.atdnn import ATDNN
from acsflow.fdi.observers.model import ATDNNModel, load_model, save_model
from acsflow.fdi.observers.normalise import MinMax


def _model(**kw):
    net = ATDNN(**kw).init_(7)
    E = 1 + net.spec.n_extra
    return net.to_model(in_norm=MinMax(np.full(E, -1.3), np.full(E, 4.7)),
                        out_norm=MinMax(np.array([-0.011]), np.array([0.023])),
                        u0=np.full(E, 0.1), y0=1e-3,
                        meta={"data": "synthetic", "seeds": [0, 1], "final_mse": 1.5e-5})


def _same(a: ATDNNModel, b: ATDNNModel):
    assert a.layers == b.layers and a.n_extra == b.n_extra and a.u_lag == b.u_lag
    assert a.use_y == b.use_y and a.tau_max == b.tau_max and a.y0 == b.y0
    mine, theirs = a.weights + a.delays + (a.biases or []), b.weights + b.delays + (b.biases or [])
    for x, y in zip(mine, theirs, strict=True):
        assert np.array_equal(x, y)
    assert (a.biases is None) == (b.biases is None)
    for m, n in ((a.in_norm, b.in_norm), (a.out_norm, b.out_norm)):
        assert np.array_equal(m.lo, n.lo) and np.array_equal(m.hi, n.hi)
    assert np.array_equal(a.u0, b.u0) and a.meta == b.meta


@pytest.mark.parametrize("kw", [{}, {"exo_input": "speed", "bias": True, "u_lag": 0}])
def test_round_trip_is_exact(tmp_path, kw):
    m = _model(**kw)
    _same(m, load_model(save_model(m, tmp_path / "m.npz")))


def test_describe_lists_66_numbers():
    text = _model().describe()
    assert text.count("@") == 33 and len(text.splitlines()) == 1 + 6 + 3 + 1


@pytest.mark.parametrize("cut", [0.5, 0.9, 0.0])
def test_truncated_file_refused_naming_it(tmp_path, cut):
    path = save_model(_model(), tmp_path / "m.npz")
    data = path.read_bytes()
    bad = tmp_path / "cut.npz"
    bad.write_bytes(data[:int(len(data) * cut)])
    with pytest.raises(ValueError, match="cut.npz") as err:
        load_model(bad)
    assert "\n" not in str(err.value)


def test_missing_and_garbage_files_refused(tmp_path):
    with pytest.raises(ValueError, match="nowhere.npz"):
        load_model(tmp_path / "nowhere.npz")
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip at all" * 10)
    with pytest.raises(ValueError, match="junk.npz"):
        load_model(junk)


def _rewrite(path, out, **changes):
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    man = json.loads(bytes(arrays["manifest"]).decode())
    for k, v in changes.items():
        if k in man:
            man[k] = v
        else:
            arrays[k] = v
    arrays["manifest"] = np.frombuffer(json.dumps(man).encode(), np.uint8)
    np.savez(out, **arrays)
    return out


@pytest.mark.parametrize("changes,msg", [
    ({"format_version": 99}, "format version 99"),
    ({"format": "something-else"}, "not an ATDNN model file"),
    ({"layers": [5, 3, 1]}, "do not match layout"),
    ({"w2": np.zeros((3, 5))}, "do not match layout"),
    ({"tau1": np.full((6, 2), np.nan)}, "NaN"),
])
def test_mismatched_file_refused(tmp_path, changes, msg):
    path = save_model(_model(), tmp_path / "m.npz")
    bad = _rewrite(path, tmp_path / "bad.npz", **changes)
    with pytest.raises(ValueError, match=msg) as err:
        load_model(bad)
    assert "bad.npz" in str(err.value)


@pytest.mark.parametrize("changes,field", [
    ({"tau_max": 1e12}, "tau_max"),  # would allocate terabytes in recall
    ({"tau_max": -1.0}, "tau_max"),
    ({"tau1": np.full((6, 2), 500.0)}, "delays of layer 1"),  # beyond tau_max = 200
    ({"w1": np.full((6, 2), 1e9)}, "weights of layer 1"),
    ({"in_hi": np.array([-5.0])}, "in_lo/in_hi"),
    ({"use_y": "yes"}, "use_y"),
])
def test_out_of_bounds_file_refused_naming_file_and_field(tmp_path, changes, field):
    path = save_model(_model(), tmp_path / "m.npz")
    bad = _rewrite(path, tmp_path / "bad.npz", **changes)
    with pytest.raises(ValueError, match=f"bad.npz: {field} = .* is out of bounds") as err:
        load_model(bad)
    assert "\n" not in str(err.value)


def test_text_file_named_npz_gets_our_line_not_numpys_pickle_hint(tmp_path):
    text = tmp_path / "notes.npz"
    text.write_text("these are notes, not arrays\n")
    with pytest.raises(ValueError, match="notes.npz: .*not an .npz file") as err:
        load_model(text)
    assert "pickle" not in str(err.value)
