"""Fixed-step integrator pieces: classical RK4 (default) and explicit Euler (the paper's choice).

Numba cannot cache a kernel that receives another compiled function as an argument, so there is no
generic ``rk4(f, x, dt)``. A driver writes the stages itself with these helpers, holding its inputs
(forces, actuator outputs, wind) constant over the step (FIDELITY 3.3):

.. code-block:: python

    derivative(x, ..., k1)
    axpy_into(x, k1, 0.5 * dt, xs, n); derivative(xs, ..., k2)
    axpy_into(x, k2, 0.5 * dt, xs, n); derivative(xs, ..., k3)
    axpy_into(x, k3, dt, xs, n);       derivative(xs, ..., k4)
    rk4_combine(x, k1, k2, k3, k4, dt, n)

or, for Euler, ``derivative(x, ..., k1); euler_update(x, k1, dt, n)``. All helpers work on the first
``n`` entries of 1-D arrays (e.g. one row of the ``(N, NX)`` state) and never allocate.
"""

from __future__ import annotations

from tvc_gym.physics.jit import jit

INTEGRATOR_RK4 = 0
INTEGRATOR_EULER = 1
INTEGRATOR_NAMES = ("rk4", "euler")  # index == integrator id


def integrator_id(name: str) -> int:
    """Return the integer id (``INTEGRATOR_*``) of an integrator name.

    Args:
        name: ``"rk4"`` or ``"euler"`` (case-insensitive).

    Raises:
        ValueError: for any other name.
    """
    key = name.lower() if isinstance(name, str) else name
    if key not in INTEGRATOR_NAMES:
        raise ValueError(f"integrator must be one of {INTEGRATOR_NAMES}, got {name!r}")
    return INTEGRATOR_NAMES.index(key)


@jit
def axpy_into(x, k, h, out, n):
    """Write ``out[:n] = x[:n] + h k[:n]`` (an RK stage point).

    Args:
        x: 1-D state array.
        k: 1-D derivative array (units of x per second).
        h: step [s].
        out: 1-D array written in place (may not alias ``k``; may alias ``x``).
        n: number of leading entries to update.
    """
    for i in range(n):
        out[i] = x[i] + h * k[i]


@jit
def rk4_combine(x, k1, k2, k3, k4, dt, n):
    """Classical RK4 update in place: ``x[:n] += dt/6 (k1 + 2 k2 + 2 k3 + k4)``.

    Args:
        x: 1-D state array, updated in place.
        k1: derivative at the start of the step.
        k2: derivative at the first midpoint.
        k3: derivative at the second midpoint.
        k4: derivative at the end point.
        dt: step [s].
        n: number of leading entries to update.
    """
    c = dt / 6.0
    for i in range(n):
        x[i] += c * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@jit
def euler_update(x, k, dt, n):
    """Explicit Euler update in place: ``x[:n] += dt k[:n]``.

    Args:
        x: 1-D state array, updated in place.
        k: derivative at the start of the step.
        dt: step [s].
        n: number of leading entries to update.
    """
    for i in range(n):
        x[i] += dt * k[i]
