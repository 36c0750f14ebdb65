"""The controller archive: best controller found so far per (wheels, leg joints, sensors).

Every count is 0..8. An entry is replaced only by a *strictly* better controller (higher fitness). A new
robot whose counts match an entry starts learning from that entry's parameters (the learner's
``start``: the mean of its first CMA-ES). The archive round-trips through plain dicts (JSON-ready:
ints, floats, lists) so the engine can record it.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

MAX_COUNT = 8
Key = tuple[int, int, int]


class _HasOrganCounts(Protocol):
    n_wheels: int
    n_leg_joints: int
    n_sensors: int


def make_key(wheels: int, leg_joints: int, sensors: int) -> Key:
    """A validated archive key ``(wheels, leg_joints, sensors)``, each an integer in 0..8."""
    out = []
    for name, value in (("wheels", wheels), ("leg_joints", leg_joints), ("sensors", sensors)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 0 <= value <= MAX_COUNT:
            raise ValueError(f"controller archive key: {name} must be an integer in 0..{MAX_COUNT}, got {value!r}")
        out.append(int(value))
    return (out[0], out[1], out[2])


def key_of(body: _HasOrganCounts) -> Key:
    """The archive key of a body-plan (anything with ``n_wheels``, ``n_leg_joints``, ``n_sensors``)."""
    return make_key(body.n_wheels, body.n_leg_joints, body.n_sensors)


@dataclass(frozen=True, eq=False)
class ArchiveEntry:
    """One cell: the controller's parameters (read-only copy) and its fitness."""

    params: np.ndarray
    fitness: float


class ControllerArchive:
    """Best controller per organ-count combination; see the module docstring."""

    def __init__(self) -> None:
        self._cells: dict[Key, ArchiveEntry] = {}

    def __len__(self) -> int:
        return len(self._cells)

    def __contains__(self, key: object) -> bool:
        return key in self._cells

    def __iter__(self) -> Iterator[Key]:
        return iter(sorted(self._cells))

    def items(self) -> list[tuple[Key, ArchiveEntry]]:
        """``(key, entry)`` pairs in key order."""
        return [(k, self._cells[k]) for k in sorted(self._cells)]

    def lookup(self, key: Key) -> ArchiveEntry | None:
        """The entry for ``key`` (validated), or None."""
        return self._cells.get(make_key(*key))

    def offer(self, key: Key, params: np.ndarray, fitness: float) -> bool:
        """Store ``params`` if the cell is empty or ``fitness`` is strictly better; True if stored."""
        key = make_key(*key)
        fitness = float(fitness)
        if not math.isfinite(fitness):
            raise ValueError(f"controller archive: fitness must be finite, got {fitness}")
        vec = np.array(params, dtype=np.float64, copy=True)
        if vec.ndim != 1 or vec.size == 0 or not np.all(np.isfinite(vec)):
            raise ValueError(f"controller archive: params must be a non-empty finite vector, got shape {vec.shape}")
        old = self._cells.get(key)
        if old is not None and old.params.size != vec.size:
            raise ValueError(f"controller archive cell {key} holds {old.params.size} parameters, offered {vec.size}")
        if old is not None and not fitness > old.fitness:
            return False
        vec.flags.writeable = False
        self._cells[key] = ArchiveEntry(vec, fitness)
        return True

    def start_point(self, key: Key, n_params: int) -> np.ndarray | None:
        """A copy of the cell's parameters to start a learner of ``n_params`` from, or None if empty."""
        entry = self.lookup(key)
        if entry is None:
            return None
        if entry.params.size != n_params:
            raise ValueError(f"controller archive cell {key} holds {entry.params.size} parameters, "
                             f"the learner has {n_params}")
        return entry.params.copy()

    def to_dict(self) -> dict[str, Any]:
        """Plain, JSON-ready form: ``{"entries": [{"wheels", "leg_joints", "sensors", "fitness", "params"}]}``."""
        return {"entries": [
            {"wheels": k[0], "leg_joints": k[1], "sensors": k[2], "fitness": e.fitness,
             "params": [float(v) for v in e.params]}
            for k, e in self.items()
        ]}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "ControllerArchive":
        """Inverse of :meth:`to_dict` (validates every entry; a duplicated key is an error)."""
        archive = cls()
        entries = data.get("entries")
        if not isinstance(entries, list):
            raise ValueError("controller archive dict needs an 'entries' list")
        for row in entries:
            key = make_key(row["wheels"], row["leg_joints"], row["sensors"])
            if key in archive:
                raise ValueError(f"controller archive dict lists cell {key} twice")
            archive.offer(key, np.asarray(row["params"], dtype=np.float64), row["fitness"])
        return archive
