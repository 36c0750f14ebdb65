"""Controllers: the Elman recurrent network (a stateless description and its stateful instance)."""

from asyncevo.control.elman import (
    N_CONTEXT,
    N_HIDDEN,
    ElmanBatch,
    ElmanShape,
    ElmanState,
    ElmanWeights,
    activation,
    n_params,
    unpack,
    unpack_batch,
)

__all__ = [
    "N_CONTEXT",
    "N_HIDDEN",
    "ElmanBatch",
    "ElmanShape",
    "ElmanState",
    "ElmanWeights",
    "activation",
    "n_params",
    "unpack",
    "unpack_batch",
]
