"""The isolation logic in the three-wheel FDI subsystem (diagrams/fdi/acs.yaml `isolated`):
three physics-CUSUM slots on synthetic telemetry, one wheel missing a medium-class torque,
another a small one; the small declaration is held while the medium one stands, and the
subsystem's `isolated` output is isolation_mask.yaml replayed on its own flags."""

import os

import numpy as np

from acsflow.blocks.wheel import friction_trim
from acsflow.fdi.studies import replays
from acsflow.runtime.manifest import REPO

KG = 0.029 * 0.19   # k_t*G_d, N*m/V
MODELS = os.path.join(REPO, "models")


def test_a_small_declaration_is_held_while_a_larger_one_stands(monkeypatch):
    """Healthy wheels at 25 rad/s on their friction trim, no reaction torque (the steady
    balance). Roll commands 1 V more from 1 min on and delivers none of it (5.5e-3 N*m
    missing: medium), 1-4 min; pitch 0.1 V more (5.5e-4 N*m: small) from 2 min to the end
    (8 min); yaw healthy. Both declare (CUSUM); pitch's is held until release_min = 1 min
    after roll's flag falls, then raised."""
    monkeypatch.setattr(replays, "BACKEND", "interpreted")
    t = 6.0 * np.arange(1, 81)  # 8 min of 6-s samples from t = 6 s
    trim = friction_trim(25.0, 23.0, 0.002, 0.01, 0.029, 0.19)
    extra = np.zeros((80, 3))
    extra[(t >= 60.0) & (t < 240.0), 0] = 1.0
    extra[t >= 120.0, 1] = 0.1
    u = (trim + extra)[None]
    rec = {"command": u, "clipped": u, "torque": np.zeros_like(u),
           "speed": np.full_like(u, 25.0), "mean_speed": np.full_like(u, 25.0),
           "setpoint": np.zeros_like(u)}
    sets = {"detector": "detectors/physics_cusum.yaml", "isolation.release_min": 1.0,
            **{f"{a}_{k}": os.path.join(MODELS, f) for a in ("roll", "pitch", "yaw")
               for k, f in (("model", "physics.npz"), ("curves", "physics_cusum_thresholds.npz"))}}
    out = replays.play(os.path.join(replays.FDI_DIR, "acs.yaml"), rec, sets)
    flag, sev = out["flag"][0], out["severity"][0]
    assert flag[:, 0].any() and set(sev[flag[:, 0] > 0.5, 0]) == {2.0}
    assert flag[:, 1].any() and set(sev[flag[:, 1] > 0.5, 1]) == {1.0}
    assert not flag[:, 2].any()
    mask = replays.isolation(out["flag"], out["severity"], {"release_min": 1.0})
    np.testing.assert_array_equal(out["isolated"], mask["flag"])
    np.testing.assert_array_equal(out["held"], mask["held"])
    last_roll = t[np.flatnonzero(flag[:, 0])[-1]]
    raised = t[out["isolated"][0, :, 1] > 0.5]
    assert out["held"][0, :, 1].any() and raised[0] == last_roll + 66.0  # 1 min + a sample
    np.testing.assert_array_equal(out["isolated"][0, :, 0], flag[:, 0])
