"""Changing a sweep without copying its file: ``--set``, ``--grid``, ``--seeds``, ``--replicates``.

The sweep file stays the definition (its relative ``base`` resolved against the file, wherever the
shell is); these only override it, the same way from the command line and from :func:`asyncevo.sweep`.
Overrides are always a dict of dotted keys (``{"learning.budget": 50}``).
"""

from __future__ import annotations

import dataclasses
import tomllib
from collections.abc import Mapping, Sequence
from typing import Any

from asyncevo.arguments import is_whole, seed_arg
from asyncevo.config import overrides_dict
from asyncevo.errors import UserError
from asyncevo.seeding import seed_problem
from asyncevo.sweep import Sweep

MAX_SEEDS = 100_000  # more replicates than this is a typo, not a study


def parse_seeds(text: str) -> list[int]:
    """``"1-5"`` -> [1, 2, 3, 4, 5]; ``"1,3,7"``; ``"1-3,10"``: replicate seeds (non-negative integers)."""
    seeds: list[int] = []
    for part in (p.strip() for p in str(text).split(",")):
        try:
            if "-" in part:
                lo, hi = (int(x) for x in part.split("-", 1))
                if hi < lo:
                    raise ValueError
                if hi - lo >= MAX_SEEDS:
                    raise UserError(f"--seeds {text}: more than {MAX_SEEDS} seeds")
                seeds.extend(range(lo, hi + 1))
            else:
                seeds.append(int(part))
        except ValueError:
            raise UserError(f"--seeds {text}: expected seeds like 1-5 or 1,3,7 (non-negative integers, low-high)") from None
    if not seeds or len(set(seeds)) != len(seeds):
        raise UserError(f"--seeds {text}: give distinct non-negative seeds, e.g. 1-5")
    for seed in (min(seeds), max(seeds)):
        if (problem := seed_problem(seed)) is not None:
            raise UserError(f"--seeds {text}: {seed}: {problem}")
    return seeds


def parse_grid(assignment: str) -> tuple[str, list[Any]]:
    """``"evolution.n_sync=1,5,25"`` -> ("evolution.n_sync", [1, 5, 25]); values are TOML values, bare words strings."""
    if "=" not in assignment:
        raise UserError(f"--grid {assignment!r}: expected key=a,b,c, e.g. --grid evolution.n_sync=1,5,25")
    key, raw = (x.strip() for x in assignment.split("=", 1))
    if not key or not raw:
        raise UserError(f"--grid {assignment!r}: expected key=a,b,c with a key and at least one value")
    values = []
    for item in (v.strip() for v in raw.split(",")):
        try:
            values.append(tomllib.loads(f"v = {item}")["v"])
        except tomllib.TOMLDecodeError:
            values.append(item)
    return key, values


def items_of(values: object, what: str, example: str) -> list[Any]:
    """``values`` (a list, tuple, range or numpy array; never one str or number) as a list, else a UserError."""
    if isinstance(values, (str, bytes, Mapping)) or not hasattr(values, "__iter__"):
        raise UserError(f"{what}={values!r}: expected a list of values, e.g. {example}")
    return list(values)  # type: ignore[call-overload]


def override_sweep(
    sweep: Sweep,
    sets: "Mapping[str, Any] | Sequence[str] | None" = None,
    grid: "Mapping[str, Sequence[Any]] | Sequence[str] | None" = None,
    seeds: "Sequence[int] | str | None" = None,
    replicates: int | None = None,
) -> Sweep:
    """``sweep`` with ``sets`` added to its ``[set]`` (a dict of dotted keys, or ``key=value`` strings),
    ``grid`` keys replacing or adding grid axes (a dict of lists, or ``key=a,b,c`` strings), and its seeds
    replaced by ``seeds`` (a list or ``"1-5"``) or ``replicates`` (seeds 1..K)."""
    if seeds is not None and replicates is not None:
        raise UserError("give --seeds or --replicates, not both")
    new_grid = dict(sweep.grid)
    if grid is not None:
        pairs = grid.items() if isinstance(grid, Mapping) else (parse_grid(g) for g in grid)
        for key, values in pairs:
            values = items_of(values, f"grid[{key!r}]", "[1, 5, 25]")
            if not values:
                raise UserError(f"--grid {key}: give at least one value")
            new_grid[key] = values
    new_sets = {**overrides_dict(sweep.sets), **overrides_dict(sets)}
    for key in new_grid:
        new_sets.pop(key, None)  # a grid axis wins over a fixed value of the same key
    new_seeds = list(sweep.seeds)
    if replicates is not None:
        if not is_whole(replicates) or replicates < 1 or replicates > MAX_SEEDS:
            raise UserError(f"--replicates {replicates}: must be a positive integer (at most {MAX_SEEDS})")
        new_seeds = list(range(1, int(replicates) + 1))
    elif seeds is not None:
        new_seeds = parse_seeds(seeds if isinstance(seeds, str) else ",".join(str(seed_arg(s, "seeds: seed")) for s in items_of(seeds, "seeds", "[1, 2, 3] or '1-5'")))
    return dataclasses.replace(sweep, grid=new_grid, sets=new_sets, seeds=new_seeds)
