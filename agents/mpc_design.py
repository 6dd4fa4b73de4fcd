"""Condensed MPC quadratic programme at one design point, on the LQR's discrete model.

The model is the LQR's (``tvc_gym.agents.lqr_design``): the augmented discrete plant
``x+ = A x + B v`` with ``x = [dx - x_ref; d - u0_s; z]`` (states, the servo commands in flight,
the attitude integrators) and ``v = u - u0``, stage weights ``Qd``, ``Rd``. Over a horizon of
``N`` control steps the MPC minimises

    J = sum_{k=0}^{N-1} (x_k' Qd x_k + v_k' Rd v_k) + x_N' P x_N,

with ``P`` the DARE solution of the same weights: the cost-to-go of the LQR beyond the horizon,
so that without active constraints (and without move blocking) the first move is exactly the
LQR's ``v_0 = -K x_0`` (dynamic programming; ``unconstrained_gain``, tested).

**Reference preview.** As in the LQR, the reference ``r`` shifts the origin of the tracked states
(attitude, and body rates with ``rate_reference``), ``x = xi - E r``; its motion over the
horizon, known from the controller's own prefilter, enters as a known input:
``x_{k+1} = A x_k + B v_k + E w_k`` with ``w_k = A_rr r_k - r_{k+1}`` (``A_rr = E' A E``, the
tracked block of A; the reference's effect on the other states is neglected, as the LQR does).
The QP takes the trajectory ``R = [r_0; ...; r_N]`` and ``W = M R``.

**Move blocking.** The inputs are held over blocks of steps (``blocks``, summing to ``N``): with
``nb`` blocks the QP has ``nb m`` input variables instead of ``N m``, and the prediction stays
``N`` steps long.

**Condensing.** ``X = Sx x_0 + Su T V + Sw W`` (``X = [x_1; ...; x_N]``, ``T`` the blocking
matrix), so ``J = V' H V + 2 V' (Gx x_0 + Gw W) + const`` with ``H = (Su T)' Qb (Su T) + T' Rb T``
(``Qb = diag(Qd, ..., Qd, P)``): a dense QP in ``V``, its Hessian and constraint matrix fixed per
design point, only the linear term and the bounds change per step.

**Soft state bounds.** The tracked attitude and rate deviations are kept within bounds at the
block ends, softened by one slack per state ``s >= 0`` (``-b - s <= x_k <= b + s``) charged
``rho_1 s + rho_2 s^2 / 2`` against ``J / 2`` (``tvc_gym.agents.mpc``; an exact penalty for
``rho_1`` above the multipliers): the QP is always
feasible, since the hard constraints are on the inputs only and the previous command satisfies
them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_discrete_are

from tvc_gym.agents.lqr_design import LQRPointDesign

__all__ = [
    "CondensedMPC",
    "blocking_matrix",
    "condense",
    "prediction_matrices",
    "unconstrained_gain",
]

RATE_STATES = ("p_rad_s", "q_rad_s", "r_rad_s")


@dataclass(frozen=True, eq=False)
class CondensedMPC:
    """The condensed QP of one design point (module docstring); ``nv = nb m`` variables.

    Attributes:
        design: The LQR design it is built on.
        blocks: Steps per input block (sum ``N``).
        terminal: (nx, nx) terminal weight ``P`` (DARE).
        tracked: Indices into x of the reference-shifted states (attitude, then rates).
        hessian: (nv, nv) ``H``.
        grad_x: (nv, nx) ``Gx``; grad_r: (nv, (N + 1) nr) ``Gw M`` (linear term
            ``Gx x0 + Gw M R``).
        soft_states: Indices into x of the soft-bounded states.
        soft_steps: Prediction steps (1..N) where they are bounded.
        soft_u: (ns, nv), soft_x: (ns, nx), soft_r: (ns, (N + 1) nr): the bounded
            predictions ``soft_u V + soft_x x0 + soft_r R`` (rows: step-major, then
            ``soft_states``).
    """

    design: LQRPointDesign
    blocks: tuple[int, ...]
    terminal: np.ndarray
    tracked: tuple[int, ...]
    hessian: np.ndarray
    grad_x: np.ndarray
    grad_r: np.ndarray
    soft_states: tuple[int, ...]
    soft_steps: tuple[int, ...]
    soft_u: np.ndarray
    soft_x: np.ndarray
    soft_r: np.ndarray

    @property
    def horizon(self) -> int:
        """N, prediction steps."""
        return int(sum(self.blocks))

    @property
    def num_inputs(self) -> int:
        """m, inputs per step."""
        return int(self.design.B.shape[1])


def blocking_matrix(blocks: tuple[int, ...], m: int) -> np.ndarray:
    """(N m, nb m) 0/1 matrix: the per-step inputs ``v_k`` of the per-block inputs."""
    n = int(sum(blocks))
    t = np.zeros((n * m, len(blocks) * m))
    k = 0
    for b, length in enumerate(blocks):
        for _ in range(length):
            t[k * m : (k + 1) * m, b * m : (b + 1) * m] = np.eye(m)
            k += 1
    return t


def prediction_matrices(
    a: np.ndarray, b: np.ndarray, e: np.ndarray, horizon: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``X = Sx x0 + Su U + Sw W`` for ``x+ = a x + b u + e w``, ``X = [x_1; ...; x_N]``.

    Returns:
        Sx (N nx, nx), Su (N nx, N m), Sw (N nx, N nw).
    """
    nx, m, nw = a.shape[0], b.shape[1], e.shape[1]
    sx = np.zeros((horizon * nx, nx))
    su = np.zeros((horizon * nx, horizon * m))
    sw = np.zeros((horizon * nx, horizon * nw))
    power = np.eye(nx)
    powers = []  # a^j, j = 0..N-1
    for _ in range(horizon):
        powers.append(power)
        power = a @ power
    for k in range(horizon):  # x_{k+1} = a^{k+1} x0 + sum_j a^{k-j} (b u_j + e w_j)
        rows = slice(k * nx, (k + 1) * nx)
        sx[rows] = a @ powers[k]
        for j in range(k + 1):
            su[rows, j * m : (j + 1) * m] = powers[k - j] @ b
            sw[rows, j * nw : (j + 1) * nw] = powers[k - j] @ e
    return sx, su, sw


def condense(
    design: LQRPointDesign,
    blocks: tuple[int, ...],
    rate_reference: bool = True,
    soft_steps: tuple[int, ...] | None = None,
) -> CondensedMPC:
    """The condensed QP of ``design`` (module docstring).

    Args:
        design: LQR design at one point (its ``A``, ``B``, ``Qd``, ``Rd``).
        blocks: Steps per input block; their sum is the horizon N.
        rate_reference: Shift the body rates by the reference's rates too (else attitude only,
            as the LQR).
        soft_steps: Steps where the soft bounds apply (default: the block ends).
    """
    a, b, qd, rd = design.A, design.B, design.Qd, design.Rd
    nx, m = b.shape
    horizon = int(sum(blocks))
    names = design.states
    rates = tuple(names.index(s) for s in RATE_STATES if s in names)
    tracked = tuple(design.tracked) + (rates if rate_reference else ())
    e = np.zeros((nx, len(tracked)))
    e[list(tracked), np.arange(len(tracked))] = 1.0
    p = solve_discrete_are(a, b, qd, rd)
    sx, su, sw = prediction_matrices(a, b, e, horizon)
    t = blocking_matrix(blocks, m)
    sut = su @ t
    qb = np.kron(np.eye(horizon), qd)
    qb[-nx:, -nx:] = p
    rb = np.kron(np.eye(horizon), rd)
    hessian = sut.T @ qb @ sut + t.T @ rb @ t
    hessian = 0.5 * (hessian + hessian.T)
    # W = M R: w_k = A_rr r_k - r_{k+1}.
    nr = len(tracked)
    a_rr = a[np.ix_(tracked, tracked)]
    mw = np.zeros((horizon * nr, (horizon + 1) * nr))
    for k in range(horizon):
        mw[k * nr : (k + 1) * nr, k * nr : (k + 1) * nr] = a_rr
        mw[k * nr : (k + 1) * nr, (k + 1) * nr : (k + 2) * nr] = -np.eye(nr)
    swr = sw @ mw
    grad_x = sut.T @ qb @ sx
    grad_r = sut.T @ qb @ swr
    if soft_steps is None:
        soft_steps = tuple(int(s) for s in np.cumsum(blocks))
    soft_states = tuple(design.tracked) + rates
    rows = [(k - 1) * nx + i for k in soft_steps for i in soft_states]
    return CondensedMPC(
        design=design, blocks=tuple(blocks), terminal=p, tracked=tracked, hessian=hessian,
        grad_x=grad_x, grad_r=grad_r, soft_states=soft_states, soft_steps=tuple(soft_steps),
        soft_u=sut[rows], soft_x=sx[rows], soft_r=swr[rows],
    )  # fmt: skip


def unconstrained_gain(qp: CondensedMPC) -> tuple[np.ndarray, np.ndarray]:
    """(Kx (m, nx), Kr (m, (N + 1) nr)): the first move ``v_0 = -Kx x0 - Kr R``, unconstrained.

    ``V* = -H^-1 (Gx x0 + Gr R)``; without blocking and with ``R = 0`` ``Kx`` is the LQR gain.
    """
    m = qp.num_inputs
    first = np.linalg.solve(qp.hessian, np.hstack([qp.grad_x, qp.grad_r]))[:m]
    nx = qp.grad_x.shape[1]
    return first[:, :nx], first[:, nx:]
