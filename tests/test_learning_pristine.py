"""pristine: kept pycma instances without their diagonal matrices, copied into the same instances."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest

from asyncevo.learning.pristine import DiagonalStandIn, compact_diagonals, freeze, thaw


class _Holder:
    def __init__(self, **kw) -> None:
        self.__dict__.update(kw)


def _same(a, b) -> None:
    """``a`` and ``b`` equal as deep copies: arrays by bytes, dtype, shape, memory order and ownership."""
    assert type(a) is type(b)
    if isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes("A") == b.tobytes("A")
        flags = ("c_contiguous", "f_contiguous", "owndata", "writeable")
        assert [getattr(a.flags, f) for f in flags] == [getattr(b.flags, f) for f in flags]
    elif isinstance(a, dict):
        assert a.keys() == b.keys()
        for k in a:
            _same(a[k], b[k])
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b)
        for x, y in zip(a, b):
            _same(x, y)
    elif hasattr(a, "__dict__"):
        _same(vars(a), vars(b))
    else:
        assert a == b or (a != a and b != b)


def _instance_like() -> _Holder:
    """Matrices referred to only from the returned object's attributes (as in a pycma instance)."""
    eye_f = np.asfortranarray(np.eye(6))[:, np.arange(6)]  # F-ordered, not owning its data (as pycma's B)
    c = np.diag(np.exp(np.arange(6) / 1e4))
    neg_zero = np.diag(np.ones(6))
    neg_zero[0, 1] = -0.0  # equal to a diagonal matrix, but not its bytes
    inner = _Holder(C=c, B=eye_f, dC=np.diag(c), full=np.ones((6, 6)), z=neg_zero, small=np.eye(2))
    return _Holder(C=c, sm=inner, listed=[np.eye(7)], x={"eye": np.eye(7)})


def test_diagonal_matrices_stand_in_and_copies_rebuild_them() -> None:
    root = _instance_like()
    reference = copy.deepcopy(root)
    assert not reference.sm.B.flags.c_contiguous and reference.sm.B.flags.f_contiguous
    stand_ins = compact_diagonals(root, 36)
    assert len(stand_ins) == 3  # C, B and the dict's eye; not the listed one, the full one, -0.0 nor the small one
    assert isinstance(root.C, DiagonalStandIn) and root.sm.C is root.C and isinstance(root.sm.B, DiagonalStandIn)
    assert root.sm.dC.base is None and isinstance(root.x["eye"], DiagonalStandIn)
    assert isinstance(root.listed[0], np.ndarray) and isinstance(root.sm.z, np.ndarray)
    for made in (copy.deepcopy(root), copy.deepcopy(root), thaw(pickle.dumps(root, protocol=4), None)):
        _same(made, reference)
        assert made.C is made.sm.C and made.sm.B.flags.f_contiguous and made.sm.B.flags.owndata


def test_a_frozen_instance_thaws_into_new_copies_holding_the_given_object() -> None:
    placeholder, marker = object(), object()
    root = _instance_like()
    root.randn = placeholder
    root.sm.randn = placeholder
    reference = copy.deepcopy(root, {id(placeholder): marker})
    data = freeze(root, placeholder, 36)
    assert len(data) < len(pickle.dumps(reference))
    a, b = thaw(data, marker), thaw(data, marker)
    assert a.randn is marker and a.sm.randn is marker and a.C is a.sm.C and a.C is not b.C
    a.randn = b.randn = a.sm.randn = b.sm.randn = reference.randn = reference.sm.randn = None
    _same(a, reference)
    _same(b, reference)


def test_a_matrix_referred_to_from_elsewhere_is_kept() -> None:
    c = np.eye(5)
    root = _Holder(C=c, other=_Holder(C=c))
    hidden = c  # a reference the search does not see
    assert compact_diagonals(root, 25) == () and root.C is hidden and root.other.C is hidden


@pytest.mark.parametrize("n", [3, 40])
def test_non_diagonal_or_small_matrices_are_left(n: int) -> None:
    full = np.arange(float(n * n)).reshape(n, n)
    root = _Holder(a=full, b=np.eye(n).astype(np.float32))
    assert compact_diagonals(root, 9) == () and root.a is full


def test_a_search_of_given_holders_compacts_what_they_hold_and_keeps_what_is_held_elsewhere() -> None:
    root = _instance_like()
    reference = copy.deepcopy(root)
    stand_ins = compact_diagonals(root, 36, (root, root.sm))
    assert len(stand_ins) == 2 and root.sm.C is root.C and isinstance(root.sm.B, DiagonalStandIn)
    assert root.sm.dC.base is None and isinstance(root.x["eye"], np.ndarray)  # not searched: left as it is
    _same(copy.deepcopy(root), reference)
    c = np.eye(5)
    shared = _Holder(C=c, other=_Holder(C=c))
    assert compact_diagonals(shared, 25, (shared,)) == () and shared.C is c  # other.C is not in a holder


def _bytes_of_diag(x: np.ndarray) -> bool:
    """The definition: the bytes of ``np.diag`` of its diagonal."""
    return np.diag(np.diag(x)).tobytes() == np.ascontiguousarray(x).tobytes()


def test_the_diagonal_check_counts_bits_as_the_bytes_definition_compares() -> None:
    from asyncevo.learning import pristine
    nan_payload = np.frombuffer(np.uint64(0x7FF8000000000123).tobytes(), dtype=np.float64)[0]
    cases = []
    for order in ("C", "F"):
        base = np.array(np.diag(np.linspace(-1.0, 2.0, 5)), order=order)
        cases.append(base)
        for i, j, v in ((0, 1, -0.0), (3, 2, 1e-300), (4, 0, np.nan), (2, 2, -0.0), (1, 1, nan_payload),
                        (0, 4, nan_payload), (2, 3, 0.0)):
            m = base.copy(order=order)
            m[i, j] = v
            cases.append(m)
    for m in cases:
        assert pristine._is_exact_diagonal(m, 25) == _bytes_of_diag(m), m
    assert not pristine._is_exact_diagonal(np.eye(4)[:, ::2][:2], 0)  # not square
    assert not pristine._is_exact_diagonal(np.eye(4)[::2, ::2], 0)  # square, not contiguous


def test_a_placeholder_the_pickler_saves_without_its_table_is_refused() -> None:
    root = _instance_like()
    for placeholder in (None, 3, "x", (1,), [1]):
        with pytest.raises(ValueError, match="cannot be left out"):
            freeze(root, placeholder, 36)


def test_other_objects_of_the_placeholders_class_are_copied_as_they_are() -> None:
    placeholder, kept, marker = _Holder(v=1), _Holder(v=2), object()
    root = _Holder(a=placeholder, b=kept, c=[placeholder, kept])
    copy_ = thaw(freeze(root, placeholder, 36), marker)
    assert copy_.a is marker and copy_.c[0] is marker
    assert type(copy_.b) is _Holder and copy_.b.v == 2 and copy_.b is copy_.c[1] and copy_.b is not kept
