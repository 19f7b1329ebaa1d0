"""Tests of the recovery blocks (blocks/array_recovery.py): reconfiguration logic, flags."""

from __future__ import annotations

import numpy as np
import pytest
from kernel_checks import check_batched, check_numba_scalar

from acsflow.blocks.array_recovery import FlagSchedule, Reconfiguration
from acsflow.runtime.harness import BlockHarness
from acsflow.runtime.params import ParamError

S = 1.0 / np.sqrt(3.0)
PYRAMID = [[S, -S, -S, S], [S, S, -S, -S], [S, S, S, S]]


def steps(params, flags, capability, period=6.0):
    """Drive Reconfiguration sample by sample; returns the outputs at each sample."""
    h = BlockHarness(Reconfiguration, **params)
    x = h.initial_state()
    seen = []
    for k, flag in enumerate(flags):
        t = k * period
        seen.append(h.outputs(t, x, flag=flag, capability=capability))
        x = h.update(t, x, None, flag=flag, capability=capability)
    return seen


def test_declaration_takes_the_wheel_out_in_its_sample_and_restores_it_after_restore_s():
    """Flag up at samples 2-4 -> out from sample 2 (the flag's own sample: feedthrough);
    flag down from sample 5 -> restored at the sample where it has been down for
    restore_s = 30 s (5 samples of 6 s: samples 5-9): from sample 9."""
    flags = [[0, 0, 0, 0]] * 2 + [[0, 1, 0, 0]] * 3 + [[0, 0, 0, 0]] * 8
    seen = steps({"axes": PYRAMID, "restore_s": 30.0}, flags, [0.0] * 4)
    out = [s["weight"][1] for s in seen]
    assert out == [1.0] * 2 + [0.0] * 7 + [1.0] * 4
    assert [s["reconfigured"][1] for s in seen] == [0.0] * 2 + [1.0] * 7 + [0.0] * 4
    assert all(s["weight"][i] == 1.0 for s in seen for i in (0, 2, 3))
    assert all(np.all(s["lost"] == 0.0) for s in seen)  # 3 pyramid wheels span every axis


def test_out_at_the_declaration_then_readmitted_at_the_identified_capability():
    """The identification reports capability 0 until it has identified the fault (3 samples
    here), then 0.6: the wheel is out from the flag's sample and derated to 0.6 in the
    sample the capability arrives."""
    h = BlockHarness(Reconfiguration, axes=PYRAMID)
    x, seen = h.initial_state(), []
    for k in range(7):
        flag = [0.0, 0.0, 1.0 if k >= 2 else 0.0, 0.0]
        cap = [1.0, 1.0, 0.6 if k >= 5 else (0.0 if k >= 2 else 1.0), 1.0]
        seen.append(float(h.outputs(6.0 * k, x, flag=flag, capability=cap)["weight"][2]))
        x = h.update(6.0 * k, x, None, flag=flag, capability=cap)
    assert seen == [1.0, 1.0, 0.0, 0.0, 0.0, 0.6, 0.6]


def test_the_capability_is_held_while_the_flag_is_down_until_restore_s():
    """FaultIdentifier reports the nominal capability (1) once its flag falls: the wheel
    derated to 0.6 while flagged keeps 0.6 through the restore_s wait (30 s: samples 4-8)
    and is restored at 1 after it; a new flag takes the new capability."""
    h = BlockHarness(Reconfiguration, axes=PYRAMID, restore_s=30.0)
    x, seen = h.initial_state(), []
    for k in range(12):
        up = 1 <= k <= 3 or k == 10
        flag = [0.0, 1.0 if up else 0.0, 0.0, 0.0]
        cap = [1.0, (0.6 if k < 10 else 0.3) if up else 1.0, 1.0, 1.0]
        seen.append(float(h.outputs(6.0 * k, x, flag=flag, capability=cap)["weight"][1]))
        x = h.update(6.0 * k, x, None, flag=flag, capability=cap)
    assert seen == [1.0] + [0.6] * 7 + [1.0] * 2 + [0.3, 0.3]


def test_a_flag_back_up_before_restore_s_restarts_the_wait():
    """restore_s = 24 s: restored at the 4th sample down (sample 4) without the second
    flag; with it (sample 4) the wait restarts and ends at sample 8."""
    flags = [[1, 0, 0]] + [[0, 0, 0]] * 3 + [[1, 0, 0]] + [[0, 0, 0]] * 6
    seen = steps({"restore_s": 24.0}, flags, [0.0] * 3)
    assert [s["weight"][0] for s in seen] == [0.0] * 8 + [1.0] * 3
    once = steps({"restore_s": 24.0}, flags[:4] + [[0, 0, 0]] * 7, [0.0] * 3)
    assert [s["weight"][0] for s in once] == [0.0] * 4 + [1.0] * 7


def test_capability_derates_or_takes_out():
    flags = [[1, 1, 1, 0]] * 2
    seen = steps({"axes": PYRAMID}, flags, [0.6, 0.2, 1.7, 0.0])
    for s in seen:  # from the flag's first sample on
        np.testing.assert_array_equal(s["weight"], [0.6, 0.0, 1.0, 1.0])  # 0.2 < c_min


def test_confirm_s_needs_the_flag_up_that_long():
    """confirm_s = 18 s: the third consecutive sample up (each counts its 6 s) declares."""
    flags = [[1, 0, 0]] * 2 + [[0, 0, 0]] + [[1, 0, 0]] * 4
    seen = steps({"confirm_s": 18.0}, flags, [0.0] * 3)
    assert [s["weight"][0] for s in seen] == [1.0] * 5 + [0.0] * 2


def test_three_wheels_one_out_names_the_lost_axis():
    seen = steps({}, [[0, 0, 1]] * 2, [0.0] * 3)
    np.testing.assert_array_equal(seen[0]["lost"], [0.0, 0.0, 1.0])
    tilted = [[1.0, 0.0, 0.0], [0.0, 0.6, 0.8], [0.0, -0.8, 0.6]]  # columns: wheel axes
    lost = steps({"axes": tilted}, [[0, 1, 0]] * 2, [0.0] * 3)[1]["lost"]
    np.testing.assert_allclose(np.abs(lost), [0.0, 0.6, 0.8], atol=1e-15)  # wheel 2's axis
    two_out = steps({}, [[0, 1, 1]] * 2, [0.0] * 3)[1]
    assert np.all(two_out["lost"] == 0.0)  # rank 1: no single lost direction


def test_recovery_off_ignores_every_flag():
    seen = steps({"enabled": False}, [[1, 1, 1]] * 4, [0.0] * 3)
    assert all(np.all(s["weight"] == 1.0) and np.all(s["lost"] == 0.0) for s in seen)


def test_flag_schedule_rows_per_wheel():
    h = BlockHarness(FlagSchedule, declarations=[[1.0, 2.0, 2], [1.5, 3.0, 4]])
    at = {t: h.outputs(t * 60.0)["flag"].tolist() for t in (0.5, 1.2, 1.7, 2.5, 3.0)}
    assert at == {0.5: [0, 0, 0, 0], 1.2: [0, 1, 0, 0], 1.7: [0, 1, 0, 1], 2.5: [0, 0, 0, 1],
                  3.0: [0, 0, 0, 0]}
    with pytest.raises(ParamError, match="wheel 5"):
        BlockHarness(FlagSchedule, declarations=[[1.0, 2.0, 5]])


def test_kernels_compile_with_numba(numba_ops):
    x = np.array([1.0, 0, 0, 0, 12.0, 0, 0, 0, 6.0, 0, 0, 0, 0.5, 0, 0, 0])
    check_numba_scalar(Reconfiguration, {"axes": PYRAMID}, x=x, flag=[0.0, 1.0, 0.0, 0.0],
                       capability=[0.5, 0.0, 0.0, 0.0])
    check_numba_scalar(FlagSchedule, {"declarations": [[0.0, 1.0, 2]]}, t=30.0)


def test_batched_equals_per_scenario():
    check_batched(Reconfiguration, [
        {"params": {"axes": PYRAMID}, "inputs": {"flag": [1, 0, 0, 0], "capability": [0] * 4},
         "x": [1.0, 0, 0, 0, 12.0, 0, 0, 0, 0, 0, 0, 0, 0.5, 0, 0, 0]},
        {"params": {"axes": PYRAMID}, "inputs": {"flag": [0, 0, 0, 0], "capability": [0] * 4}}])
    check_batched(FlagSchedule, [{"params": {"declarations": [[0.0, 1.0, 2]]}, "inputs": {}},
                                 {"params": {"declarations": []}, "inputs": {}}], t=30.0)
