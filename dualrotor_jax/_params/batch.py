"""Batches of parameter sets: a leading member axis on every leaf.

A batch is one :class:`~dualrotor_jax._params.groups.Params` whose leaves have shape
``(n_members,)``; it is what the engine integrates as one ODE.
"""

from __future__ import annotations

from collections.abc import Sequence

import jax
import numpy as np

from .groups import Params

__all__ = ["stack_params", "unstack_params", "as_batch", "take_members", "pad_batch"]


def as_batch(params) -> tuple[Params, bool]:
    """``(batch, batched)``: a batch with leading member axis, and whether the
    caller passed one (a batched :class:`Params` or a list) or a single set."""
    if isinstance(params, Params):
        shape = params.batch_shape
        if shape == ():
            return jax.tree.map(lambda x: np.asarray(x)[None], params), False
        if len(shape) != 1:
            raise ValueError(f"params: a batch must have one member axis, got leaf shape {shape}.")
        return params, True
    if isinstance(params, Sequence) and not isinstance(params, str):
        return stack_params(params), True
    raise TypeError(f"params: expected Params or a list of Params, got {type(params).__name__}.")


def stack_params(members) -> Params:
    """Stack a sequence of single parameter sets into one batch (leading axis)."""
    members = list(members)
    if not members:
        raise ValueError("stack_params: empty list of parameter sets.")
    for i, m in enumerate(members):
        if not isinstance(m, Params):
            raise TypeError(f"stack_params: member {i} is {type(m).__name__}, not Params.")
        if m.batch_shape != ():
            raise ValueError(f"stack_params: member {i} is already a batch.")
    for option, value in (("allow_any_lam", lambda m: m.operating.allow_any_lam), ("allow_out_of_bounds", lambda m: m.allow_out_of_bounds)):
        if len({value(m) for m in members}) > 1:  # one static value per batch: the opt-in
            members = [m.replace(**{option: True}) for m in members]
    return jax.tree.map(lambda *xs: np.stack([np.asarray(x) for x in xs]), *members)


def unstack_params(batch: Params) -> list[Params]:
    """The members of a batch as single parameter sets."""
    (n,) = batch.batch_shape
    return [jax.tree.map(lambda x, i=i: np.asarray(x)[i], batch) for i in range(n)]


def take_members(batch: Params, index) -> Params:
    """The members ``index`` (an int: one set; a list: a smaller batch) of a batch."""
    if isinstance(index, (int, np.integer)):
        return jax.tree.map(lambda x: np.asarray(x)[int(index)], batch)
    index = np.asarray([int(i) for i in index])
    return jax.tree.map(lambda x: np.asarray(x)[index], batch)


def pad_batch(batch: Params, size: int) -> Params:
    """``batch`` padded to ``size`` members with copies of its last member (a chunk
    or shard of a fixed compiled shape; the copies' results are dropped)."""
    (n,) = batch.batch_shape
    if n >= size:
        return batch
    return jax.tree.map(lambda x: np.concatenate([np.asarray(x), np.repeat(np.asarray(x)[-1:], size - n, axis=0)]), batch)
