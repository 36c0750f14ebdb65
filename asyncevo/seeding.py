"""One SeedSequence tree per run, with named child streams.

Every stochastic function in asyncevo takes a ``numpy.random.Generator`` explicitly; the generators
come from a :class:`SeedTree`. A child is addressed by a *name* (``tree.child("robot", 17)``), so the
stream a component gets does not depend on the order in which other components asked for theirs.
Nothing in the package touches numpy's or Python's global random state.
"""

from __future__ import annotations

import hashlib

import numpy as np

_WORD = 2**32
INT64_MAX = 2**63 - 1  # records hold signed 64-bit integers (config, manifest, tables): every config integer's bound
MAX_SEED = INT64_MAX  # a run seed is recorded as one


def seed_problem(seed: object) -> str | None:
    """What is wrong with ``seed`` as a run seed given by a user (None if nothing): the one rule for
    every way in (config key, ``--seed``, ``--seeds``, a sweep's seeds, the Python API), an integer
    from 0 to :data:`MAX_SEED`."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        return "a seed must be a non-negative integer"
    if not 0 <= int(seed) <= MAX_SEED:
        return f"a seed must be a non-negative integer, at most 2**63 - 1 = {MAX_SEED}"
    return None


def _key(part: str | int) -> int:
    """A stable 32-bit integer for one path element (ints map to themselves, strings are hashed)."""
    if isinstance(part, bool):
        raise TypeError("seed path elements must be str or int, not bool")
    if isinstance(part, (int, np.integer)):
        value = int(part)
        if not 0 <= value < _WORD:
            raise ValueError(f"seed path integer {value} outside 0..2**32-1")
        return value
    if isinstance(part, str):
        # strings are hashed into the upper half so they never collide with small integers
        digest = hashlib.blake2b(part.encode("utf-8"), digest_size=4).digest()
        return (int.from_bytes(digest, "little") | 0x80000000) & (_WORD - 1)
    raise TypeError(f"seed path elements must be str or int, got {type(part).__name__}")


class SeedTree:
    """A node of the run's seed tree: ``SeedTree(seed).child("learner", 3).rng()``."""

    __slots__ = ("_seq",)

    def __init__(self, seed: int | np.random.SeedSequence) -> None:
        if isinstance(seed, np.random.SeedSequence):
            self._seq = seed
        else:
            if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or int(seed) < 0:
                raise ValueError(f"a run seed must be a non-negative integer, got {seed!r}")
            self._seq = np.random.SeedSequence(int(seed))

    @property
    def path(self) -> tuple[int, ...]:
        """The spawn key of this node (root: empty tuple)."""
        return tuple(self._seq.spawn_key)

    @property
    def entropy(self) -> int:
        """The root entropy (the run seed)."""
        return int(self._seq.entropy)  # type: ignore[arg-type]

    def child(self, *names: str | int) -> "SeedTree":
        """The named descendant ``names[0] / names[1] / ...`` of this node."""
        if not names:
            raise ValueError("child() needs at least one name")
        key = tuple(self._seq.spawn_key) + tuple(_key(n) for n in names)
        return SeedTree(np.random.SeedSequence(self._seq.entropy, spawn_key=key))

    def rng(self, *names: str | int) -> np.random.Generator:
        """A fresh PCG64 generator for this node (or for ``child(*names)``)."""
        node = self.child(*names) if names else self
        return np.random.Generator(np.random.PCG64(node._seq))

    def integer(self, *names: str | int) -> int:
        """A 32-bit integer seed for this node, for libraries that want an int (e.g. pycma)."""
        node = self.child(*names) if names else self
        return int(node._seq.generate_state(1, dtype=np.uint32)[0])

    def __repr__(self) -> str:
        return f"SeedTree(entropy={self._seq.entropy}, path={self.path})"
