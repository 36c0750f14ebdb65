"""A kernel call's inputs built for all its members at once: each seed's counter-stream state, the
controllers' matrix and its errors."""

from __future__ import annotations

import numpy as np
import pytest

from asyncevo.control.elman import n_params
from asyncevo.evaluators.kinematic_inputs import FEW_SEEDS, controller_matrix, stream_states
from asyncevo.task import noise_stream as ns


def test_the_states_are_each_seeds_stream_state() -> None:
    seeds = [0, 1, 77, 2**32 - 1, 2**63, 2**64 - 1, np.int64(5), np.uint64(2**64 - 2)]
    assert stream_states(seeds).tolist() == [ns.stream_state(s) for s in seeds]
    negative = [3, -1, -(2**63)]  # modulo 2**64, as stream_state takes them
    assert stream_states(negative).tolist() == [ns.stream_state(s) for s in negative]
    assert stream_states([]).shape == (0,) and stream_states([]).dtype == np.uint64


@pytest.mark.parametrize("n", range(1, FEW_SEEDS + 3))
def test_few_seeds_mixed_in_python_give_the_compiled_calls_states(n) -> None:
    seeds = [2**64 - 1, -5, np.int64(9), np.uint64(2**63), 0][:n]
    many = stream_states(seeds * (FEW_SEEDS + 1))  # past FEW_SEEDS: the compiled call
    got = stream_states(seeds)
    assert got.dtype == np.uint64 and got.tolist() == many[:n].tolist() == [ns.stream_state(s) for s in seeds]


def test_the_matrix_holds_the_members_vectors_in_order() -> None:
    size = n_params(3, 2)
    params = [np.full(size, float(i)) for i in range(5)]
    mat = controller_matrix(params, [4, 0, 2], 3, 2)
    assert mat.dtype == np.float64 and mat.shape == (3, size)
    assert mat[:, 0].tolist() == [4.0, 0.0, 2.0]
    assert controller_matrix([p.astype(np.float32) for p in params], [1], 3, 2).dtype == np.float64


def test_one_members_matrix_is_its_vector_as_a_c_contiguous_writeable_row() -> None:
    size = n_params(3, 2)
    rows = np.arange(3.0 * size).reshape(3, size)
    frozen = rows[1].copy()
    frozen.flags.writeable = False
    for vector in (rows[1], rows[1].astype(np.float32), rows[1].tolist(), np.repeat(rows[1], 2)[::2], frozen):
        mat = controller_matrix([rows[0], vector], [1], 3, 2)
        assert mat.shape == (1, size) and mat.dtype == np.float64 and mat.tolist() == [rows[1].tolist()]
        assert mat.flags.c_contiguous and mat.flags.behaved  # the kernel's one compiled array type


@pytest.mark.parametrize("shapes", [[(7,)], [None, (7,)], [None, (1, None)], [(1, None), (1, None)]])
def test_a_vector_of_another_size_is_an_error_naming_the_networks_size(shapes) -> None:
    size = n_params(3, 2)
    params = [np.zeros(tuple(size if d is None else d for d in s)) if s else np.zeros(size) for s in shapes]
    with pytest.raises(ValueError, match=f"3 inputs and 2 outputs has {size} parameters, got a vector of shape"):
        controller_matrix(params, list(range(len(params))), 3, 2)
