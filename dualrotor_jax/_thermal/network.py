"""The bearing's steady heat network, Eqs. (7)-(8): assemble ``A T = B`` and solve it.

Nodes, in this order (temperatures in degC): ``T = (T_r, T_i, T_o, T_LP, T_HP, T_L)``:
rollers, inner race, outer race, LP rotor seat, HP rotor seat, lubricant; ambient
``T_inf``. With conductances ``G = 1/R`` (W/K), the energy balance of each node,
Eq. (7a)-(7f), reads (docs/model.md section 5; the paper's Appendix matrix is garbled, so
``A`` is derived from Eq. 7, and is symmetric)::

    -(G_ri+G_ro+G_Lr) T_r + G_ri T_i + G_ro T_o + G_Lr T_L  = -Q_r
     G_ri T_r - (G_ri+G_i+G_Li) T_i + G_i T_LP + G_Li T_L    = -Q_i
     G_ro T_r - (G_ro+G_o+G_Lo) T_o + G_o T_HP + G_Lo T_L    = -Q_o
     G_i T_i - (G_i+G_LP) T_LP                                = -G_LP T_inf
     G_o T_o - (G_o+G_HP) T_HP                                = -G_HP T_inf
     G_Lr T_r + G_Li T_i + G_Lo T_o - (G_Lr+G_Li+G_Lo) T_L    = 0

Heat leaves only through the seats, so ``G_LP (T_LP - T_inf) + G_HP (T_HP - T_inf) =
Q_r + Q_i + Q_o``. ``-A`` is symmetric positive definite whenever every ``G > 0``.

Two solvers: a direct one (Gaussian elimination, the default) and the paper's
Gauss-Seidel iteration (section 4.2: stop when ``max |T^(n) - T^(n-1)| <= 1e-12``),
which reports per point whether it converged within its iteration cap. Both are
vectorised over any batch shape (leading axes).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

__all__ = [
    "NODES",
    "GS_TOLERANCE",
    "GS_MAX_ITERATIONS",
    "conductance_matrix",
    "load_vector",
    "network_system",
    "solve_direct",
    "gauss_seidel",
    "solve_network",
]

#: Node names, in the order of ``T``.
NODES = ("T_r", "T_i", "T_o", "T_LP", "T_HP", "T_L")

#: The paper's stopping rule for Gauss-Seidel (K), section 4.2.
GS_TOLERANCE = 1e-12

#: Default iteration cap of Gauss-Seidel. At the defaults the iteration contracts
#: by ~0.99 per sweep (the contact conductances are ~100x the seat-to-air ones), so
#: 1e-12 takes a few thousand sweeps; the cap leaves a wide margin.
GS_MAX_ITERATIONS = 200_000


def conductance_matrix(R_ri, R_ro, R_i, R_o, R_Lr, R_Li, R_Lo, R_LP, R_HP):
    """The symmetric coefficient matrix ``A`` of Eq. (8) (W/K), shape ``(..., 6, 6)``.

    Arguments are the nine resistances of Eq. (7) (K/W), broadcast together.

    >>> A = conductance_matrix(*([1.0] * 9))
    >>> A[0].tolist(), bool((A == A.T).all())
    ([-3.0, 1.0, 1.0, 0.0, 0.0, 1.0], True)
    """
    R = jnp.broadcast_arrays(R_ri, R_ro, R_i, R_o, R_Lr, R_Li, R_Lo, R_LP, R_HP)
    G_ri, G_ro, G_i, G_o, G_Lr, G_Li, G_Lo, G_LP, G_HP = (1.0 / r for r in R)
    z = jnp.zeros_like(G_ri)
    rows = [
        [-(G_ri + G_ro + G_Lr), G_ri, G_ro, z, z, G_Lr],
        [G_ri, -(G_ri + G_i + G_Li), z, G_i, z, G_Li],
        [G_ro, z, -(G_ro + G_o + G_Lo), z, G_o, G_Lo],
        [z, G_i, z, -(G_i + G_LP), z, z],
        [z, z, G_o, z, -(G_o + G_HP), z],
        [G_Lr, G_Li, G_Lo, z, z, -(G_Lr + G_Li + G_Lo)],
    ]
    return jnp.stack([jnp.stack(row, axis=-1) for row in rows], axis=-2)


def load_vector(Q_r, Q_i, Q_o, R_LP, R_HP, T_inf):
    """The right-hand side ``B`` of Eq. (8), shape ``(..., 6)``: ``(-Q_r, -Q_i,
    -Q_o, -T_inf/R_LP, -T_inf/R_HP, 0)`` (W; Q in W, R in K/W, T_inf in degC)."""
    parts = jnp.broadcast_arrays(Q_r, Q_i, Q_o, R_LP, R_HP, T_inf)
    Q_r, Q_i, Q_o, R_LP, R_HP, T_inf = parts
    return jnp.stack(
        [-Q_r, -Q_i, -Q_o, -T_inf / R_LP, -T_inf / R_HP, jnp.zeros_like(Q_r)], axis=-1
    )


def network_system(resistances, Q_r, Q_i, Q_o, T_inf):
    """``(A, B)`` of Eq. (8) from a :class:`~dualrotor_jax._thermal.resistances.ThermalResistances`
    and the heats of Eq. (6) (W), broadcast to one batch shape."""
    r = resistances
    R = (r.R_ri, r.R_ro, r.R_i, r.R_o, r.R_Lr, r.R_Li, r.R_Lo, r.R_LP, r.R_HP)
    shape = jnp.broadcast_shapes(*(jnp.shape(x) for x in (*R, Q_r, Q_i, Q_o, T_inf)))
    R = [jnp.broadcast_to(x, shape) for x in R]
    A = conductance_matrix(*R)
    B = load_vector(*(jnp.broadcast_to(x, shape) for x in (Q_r, Q_i, Q_o)), R[7], R[8],
                    jnp.broadcast_to(T_inf, shape))
    return A, B


def solve_direct(A, B):
    """``T = A^-1 B`` by Gaussian elimination, batched over leading axes.

    Written out node by node, so that every operation is elementwise over the batch:
    a point's temperatures are then bitwise the same whatever the batch it is solved
    in (a batched LAPACK LU rounds differently for different batch sizes). No
    pivoting is needed: ``-A`` is symmetric positive definite (module docstring),
    for which elimination in the natural order is stable and never meets a zero pivot.

    Two nodes, unit conductances, 1 W into node 0, node 1 tied to 0 degC through
    1 K/W: T = (2, 1).

    >>> solve_direct(jnp.array([[-1.0, 1.0], [1.0, -2.0]]), jnp.array([-1.0, 0.0])).tolist()
    [2.0, 1.0]
    """
    n = A.shape[-1]
    a = [[A[..., i, j] for j in range(n)] for i in range(n)]
    b = [B[..., i] for i in range(n)]
    for k in range(n):  # forward elimination
        for i in range(k + 1, n):
            f = a[i][k] / a[k][k]
            for j in range(k + 1, n):
                a[i][j] = a[i][j] - f * a[k][j]
            b[i] = b[i] - f * b[k]
    x = [None] * n
    for i in reversed(range(n)):  # back substitution
        total = b[i]
        for j in range(i + 1, n):
            total = total - a[i][j] * x[j]
        x[i] = total / a[i][i]
    return jnp.stack(x, axis=-1)


def gauss_seidel(A, B, *, tolerance=GS_TOLERANCE, max_iterations=GS_MAX_ITERATIONS, T0=None):
    """Solve ``A T = B`` by Gauss-Seidel, as the paper does (section 4.2).

    Each sweep updates the nodes in order with the newest values; a point stops
    (keeps its temperatures) once ``max_k |T_k^(n) - T_k^(n-1)| <= tolerance`` (K).
    The loop runs until every point has stopped or ``max_iterations`` sweeps are done.

    Parameters
    ----------
    A : (..., n, n), B : (..., n)
        The system (A with a non-zero diagonal; Gauss-Seidel converges for the
        network's symmetric definite A).
    tolerance : float (K)
        Stopping rule on the largest change of one sweep (paper: 1e-12).
    max_iterations : int
        Iteration cap (a static Python int).
    T0 : (..., n), optional
        Starting guess; default 0.

    Returns
    -------
    (T, converged, iterations)
        ``converged`` (bool, batch shape) is False where the cap was reached first or
        the values are not finite; ``iterations`` (int) counts the sweeps each point
        needed.

    >>> T, ok, n = gauss_seidel(jnp.array([[-1.0, 1.0], [1.0, -2.0]]), jnp.array([-1.0, 0.0]))
    >>> [round(float(x), 9) for x in T], bool(ok)
    ([2.0, 1.0], True)
    """
    n = A.shape[-1]
    batch = jnp.broadcast_shapes(A.shape[:-2], B.shape[:-1])
    A = jnp.broadcast_to(A, batch + (n, n))
    B = jnp.broadcast_to(B, batch + (n,))
    T = jnp.zeros_like(B) if T0 is None else jnp.broadcast_to(jnp.asarray(T0, B.dtype), B.shape)
    diag = jnp.diagonal(A, axis1=-2, axis2=-1)

    others = ~jnp.eye(n, dtype=bool)

    def sweep(T):
        for k in range(n):  # sequential by definition: node k uses nodes < k already updated
            off = jnp.sum(jnp.where(others[k], A[..., k, :] * T, 0.0), axis=-1)
            T = T.at[..., k].set((B[..., k] - off) / diag[..., k])
        return T

    def running(change):
        # Non-finite points cannot converge: they must not keep the loop alive.
        return jnp.isfinite(change) & (change > tolerance)

    def cond(state):
        it, _, change, _ = state
        return (it < max_iterations) & jnp.any(running(change))

    def body(state):
        it, T, change, count = state
        active = running(change)
        # a point that has stopped keeps its temperatures: each point's result is then
        # its own iteration's, whatever the other points of its batch need
        T_new = jnp.where(active[..., None], sweep(T), T)
        change = jnp.where(active, jnp.max(jnp.abs(T_new - T), axis=-1), change)
        return it + 1, T_new, change, count + active.astype(count.dtype)

    # A finite "infinitely large" first change keeps every point running at the start.
    big = jnp.finfo(B.dtype).max
    init = (jnp.asarray(0), T, jnp.full(batch, big, dtype=B.dtype), jnp.zeros(batch, jnp.int32))
    _, T, change, count = jax.lax.while_loop(cond, body, init)
    return T, change <= tolerance, count


def solve_network(A, B, *, method="direct", tolerance=GS_TOLERANCE, max_iterations=GS_MAX_ITERATIONS, T0=None):
    """Node temperatures (degC) of Eq. (8), shape ``(..., 6)`` in :data:`NODES` order,
    with a per-point ``converged`` flag (always True for ``method="direct"``).

    ``method``: ``"direct"`` (LU, default) or ``"gauss-seidel"`` (the paper's
    iteration, :func:`gauss_seidel`; ``T0`` defaults to 0).
    """
    if method == "direct":
        T = solve_direct(A, B)
        return T, jnp.ones(T.shape[:-1], dtype=bool)
    if method in ("gauss-seidel", "gauss_seidel"):
        T, converged, _ = gauss_seidel(A, B, tolerance=tolerance, max_iterations=max_iterations, T0=T0)
        return T, converged
    raise ValueError(f"method: expected 'direct' or 'gauss-seidel', got {method!r}.")
