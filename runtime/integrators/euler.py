"""Forward Euler: x(t + dt) = x(t) + dt·f(t, x). First order."""

ORDER = 1
STAGES = (0.0,)


def step(f, t, xs, dt, k1=None):
    """One Euler step; ``k1`` may pass derivatives already evaluated at (t, xs)."""
    k1 = f(t, xs) if k1 is None else k1
    return [x + dt * k for x, k in zip(xs, k1, strict=True)]
