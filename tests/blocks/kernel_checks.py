"""Kernel checks shared by the plant block tests: numba scalar mode and batch equivalence."""

import numba
import numpy as np

from acsflow.runtime.harness import BlockHarness


def check_numba_scalar(blk, params=None, x=None, t=1.3, **inputs):
    """Each kernel compiles with numba.njit in scalar mode (one scenario: floats for scalar
    ports and parameters, arrays for vector ones, as the compiled backend calls it) and
    agrees with the Python kernel; scalar outputs come back as plain floats."""
    h = BlockHarness(blk, **(params or {}))
    node, shapes = h._node(inputs)
    u, p = h._one(inputs, shapes)
    x = h.initial_state() if x is None else np.asarray(x, dtype=np.float64)
    xk = h.kernel_state(x)  # the state as the compiled loop passes it
    pairs = [("output", (t, xk, u, p))]
    if blk.rate.kind == "continuous":
        pairs.append(("derivative", (t, xk, u, p)))
    if blk.rate.kind == "discrete":
        pairs.append(("update", (t, xk, u, p, h.kernel_noise(np.full(h.nw, 0.7)))))
    for name, args in pairs:
        kernel = getattr(blk, name)
        want, got = kernel(*args), numba.njit(kernel)(*args)
        if name == "output":
            assert len(got) == len(node.output_shapes)
            for a, b, shape in zip(want, got, node.output_shapes, strict=True):
                assert np.shape(b) == shape and (shape or isinstance(b, float)), (name, b)
                np.testing.assert_allclose(b, a, rtol=1e-13, atol=0)
        else:
            np.testing.assert_allclose(np.asarray(got, dtype=np.float64).reshape(x.shape),
                                       np.asarray(want, dtype=np.float64).reshape(x.shape),
                                       rtol=1e-13, atol=0)


def check_batched(blk, cases, t=1.3):
    """A batched harness (one vectorised call for the whole batch) equals one single-scenario
    harness per case; ``cases`` are dicts of params, x (optional), inputs and w (optional)."""
    hb = BlockHarness(blk, scenarios=[c.get("params", {}) for c in cases])
    singles = [BlockHarness(blk, **c.get("params", {})) for c in cases]
    xs = [s.initial_state() if c.get("x") is None else np.asarray(c["x"], dtype=np.float64)
          for c, s in zip(cases, singles, strict=True)]
    ins = {i.name: np.stack([np.asarray(c["inputs"][i.name], dtype=np.float64) for c in cases])
           for i in blk.inputs}
    got = {"outputs": hb.outputs(t, x=np.stack(xs), **ins)}
    if blk.rate.kind == "continuous":
        got["derivative"] = hb.derivative(t, x=np.stack(xs), **ins)
    ws = [np.asarray(c.get("w", np.full(hb.nw, 0.3 * (b + 1))), dtype=np.float64)
          for b, c in enumerate(cases)]
    if blk.rate.kind == "discrete":
        got["update"] = hb.update(t, x=np.stack(xs), w=np.stack(ws), **ins)
    assert np.stack(xs).shape == hb.initial_state().shape
    # the cases really differ (else the comparison would prove little): some output,
    # derivative or update differs between scenarios
    results = [*got["outputs"].values(), *(got[k] for k in ("derivative", "update") if k in got)]
    assert any(not np.array_equal(v[0], v[b]) for v in results for b in range(1, len(v))), \
        f"{blk.__name__}: every case gives the same results"
    for b, (c, s) in enumerate(zip(cases, singles, strict=True)):
        for k, want in s.outputs(t, x=xs[b], **c["inputs"]).items():
            assert got["outputs"][k].shape == (len(cases), *np.shape(want))
            np.testing.assert_allclose(got["outputs"][k][b], want, rtol=1e-14, atol=0,
                                       err_msg=f"{blk.__name__}.{k}, scenario {b}")
        if "derivative" in got:
            np.testing.assert_allclose(got["derivative"][b], s.derivative(t, x=xs[b],
                                       **c["inputs"]), rtol=1e-14, atol=0)
        if "update" in got:
            np.testing.assert_allclose(got["update"][b], s.update(t, x=xs[b], w=ws[b],
                                       **c["inputs"]), rtol=1e-14, atol=0)
