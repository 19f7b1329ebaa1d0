"""Classical fourth-order Runge-Kutta. Fourth order; four derivative evaluations per step."""

ORDER = 4
STAGES = (0.0, 0.5, 0.5, 1.0)


def step(f, t, xs, dt, k1=None):
    """One RK4 step; ``k1`` may pass derivatives already evaluated at (t, xs)."""
    k1 = f(t, xs) if k1 is None else k1
    k2 = f(t + 0.5 * dt, [x + 0.5 * dt * k for x, k in zip(xs, k1, strict=True)])
    k3 = f(t + 0.5 * dt, [x + 0.5 * dt * k for x, k in zip(xs, k2, strict=True)])
    k4 = f(t + dt, [x + dt * k for x, k in zip(xs, k3, strict=True)])
    return [
        x + (dt / 6.0) * (a + 2.0 * b + 2.0 * c + d)
        for x, a, b, c, d in zip(xs, k1, k2, k3, k4, strict=True)
    ]
