"""IsolationMask (blocks/isolation.py): a declaration held while another wheel's larger one
stands, released release_min after that one's flag fell (the exact tick), raised when it
persists past the mask; never held once raised; maskable 0; the kernels compiled."""

from __future__ import annotations

import numpy as np
from kernel_checks import check_batched, check_numba_scalar

from acsflow.blocks.isolation import IsolationMask
from acsflow.runtime.harness import BlockHarness

PERIOD = 6.0


def steps(params, flags, severities):
    """Drive the block sample by sample (t = 6 s·k): its outputs at each sample."""
    h = BlockHarness(IsolationMask, **params)
    x = h.initial_state()
    seen = []
    for k, (f, s) in enumerate(zip(flags, severities, strict=True)):
        seen.append(h.outputs(PERIOD * k, x, flag=f, severity=s))
        x = h.update(PERIOD * k, x, None, flag=f, severity=s)
    return seen


def schedule(n, rows):
    """(flags, severities), n samples x wheels, from rows (wheel, first, last, class)."""
    wheels = 1 + max(r[0] for r in rows)
    flags, sev = np.zeros((n, wheels)), np.zeros((n, wheels))
    for w, first, last, c in rows:
        flags[first:last + 1, w] = 1.0
        sev[first:last + 1, w] = c
    return flags, sev


def column(seen, key, wheel):
    return [float(s[key][wheel]) for s in seen]


def test_small_declaration_held_under_a_large_one_then_raised_at_the_release_tick():
    """Wheel 0 large (class 3) at samples 10-19; wheel 1 small (class 1) at samples 12-39.
    release_min = 1 min: wheel 0's flag was last up at t = 114 s, so the mask stands while
    t - 114 <= 60 s, up to sample 29 (t = 174 s); wheel 1 is raised at sample 30 (t = 180
    s) and stays up to 39. Wheel 0 is never held (the largest class)."""
    flags, sev = schedule(45, [(0, 10, 19, 3), (1, 12, 39, 1)])
    seen = steps({"release_min": 1.0, "maskable": [1, 1]}, flags, sev)
    assert column(seen, "flag", 0) == list(flags[:, 0])
    assert column(seen, "flag", 1) == [0.0] * 30 + [1.0] * 10 + [0.0] * 5
    assert column(seen, "held", 1) == [0.0] * 12 + [1.0] * 18 + [0.0] * 15
    assert column(seen, "held", 0) == [0.0] * 45


def test_release_zero_raises_at_the_first_sample_the_masking_flag_is_down():
    flags, sev = schedule(30, [(0, 5, 9, 2), (1, 6, 20, 1)])
    seen = steps({"release_min": 0.0, "maskable": [1, 1]}, flags, sev)
    assert column(seen, "flag", 1) == [0.0] * 10 + [1.0] * 11 + [0.0] * 9


def test_a_held_declaration_that_ends_inside_the_mask_is_never_raised():
    flags, sev = schedule(60, [(0, 0, 40, 3), (1, 5, 30, 1)])
    seen = steps({"release_min": 30.0, "maskable": [1, 1]}, flags, sev)
    assert column(seen, "flag", 1) == [0.0] * 60
    assert sum(column(seen, "held", 1)) == 26.0


def test_a_class_that_grows_to_the_maskers_is_raised_in_that_sample():
    """Wheel 1 small from sample 3, medium from 8, under wheel 0's medium (class 2) from
    sample 0: raised at sample 8 (equal classes do not mask)."""
    flags, sev = schedule(15, [(0, 0, 14, 2), (1, 3, 14, 1)])
    sev[8:, 1] = 2.0
    seen = steps({"release_min": 30.0, "maskable": [1, 1]}, flags, sev)
    assert column(seen, "flag", 1) == [0.0] * 8 + [1.0] * 7


def test_raised_before_the_masker_it_stays_raised():
    flags, sev = schedule(20, [(1, 2, 19, 1), (0, 5, 19, 3)])
    seen = steps({"release_min": 30.0, "maskable": [1, 1]}, flags, sev)
    assert column(seen, "flag", 1) == [0.0] * 2 + [1.0] * 18


def test_a_wheel_not_maskable_is_never_held_and_three_wheels_mask_independently():
    """Wheel 0 large at samples 0-9; wheels 1 (maskable 0) and 2 (maskable 1) small at
    samples 2-15; release_min = 0.1 min (6 s: one sample): wheel 2 raised at sample 11."""
    flags, sev = schedule(16, [(0, 0, 9, 3), (1, 2, 15, 1), (2, 2, 15, 1)])
    seen = steps({"release_min": 0.1, "maskable": [1, 0, 1]}, flags, sev)
    assert column(seen, "flag", 1) == list(flags[:, 1])
    assert column(seen, "flag", 2) == [0.0] * 11 + [1.0] * 5


def test_kernels_compile_with_numba(numba_ops):
    x = np.array([12.0, -1.0, -1.0, 3.0, 0.0, 0.0, 1.0, 0.0, 0.0])
    check_numba_scalar(IsolationMask, {"release_min": 1.0}, x=x, t=30.0,
                       flag=[0.0, 1.0, 1.0], severity=[0.0, 1.0, 3.0])


def test_batched_equals_per_scenario():
    check_batched(IsolationMask, [
        {"params": {"release_min": 1.0}, "inputs": {"flag": [0, 1, 1], "severity": [0, 1, 3]},
         "x": [12.0, -1.0, -1.0, 3.0, 0, 0, 1.0, 0, 0]},
        {"params": {"release_min": 0.0}, "inputs": {"flag": [1, 1, 0], "severity": [3, 1, 0]}}],
        t=30.0)


def test_the_isolation_diagram_replayed_on_wheel_records_is_the_block(monkeypatch):
    """diagrams/fdi/isolation_mask.yaml played on (B, T, 3) flag and severity records
    (fdi/studies/replays.py isolation, as the envelope campaign runs it) gives, per
    scenario, the block stepped here: 2 scenarios, wheel 0 large over samples 10-19 and
    wheel 2 small over 12-59 in the first; the second with the roles of wheels 1 and 2."""
    from acsflow.fdi.studies import replays

    monkeypatch.setattr(replays, "BACKEND", "interpreted")
    a = schedule(60, [(0, 10, 19, 3), (2, 12, 59, 1)])
    b = (a[0][:, [0, 2, 1]], a[1][:, [0, 2, 1]])
    got = replays.isolation(np.stack([a[0], b[0]]), np.stack([a[1], b[1]]))
    assert got["flag"].shape == (2, 60, 3)
    for k, (flags, sev) in enumerate((a, b)):
        seen = steps({}, flags, sev)  # the block's defaults: release_min 30 > this run
        want = np.array([s["flag"] for s in seen])
        np.testing.assert_array_equal(got["flag"][k], want)
        assert want[:, 0].sum() == 10 and want[:, 1:].sum() == 0   # held for the whole run
        np.testing.assert_array_equal(got["held"][k].sum(axis=0), [0, 48 * k, 48 * (1 - k)])
        np.testing.assert_array_equal(got["held"][k], np.array([s["held"] for s in seen]))
