"""Sweep overrides: seeds ranges, grid axes, sets, one type for overrides."""

import pytest

from asyncevo.errors import UserError
from asyncevo.sweep import Sweep
from asyncevo.sweep_overrides import override_sweep, parse_grid, parse_seeds


def test_seeds_and_grids_parse_like_the_shell_gives_them():
    assert parse_seeds("1-5") == [1, 2, 3, 4, 5] and parse_seeds("1,3,7") == [1, 3, 7] and parse_seeds("0-1,9") == [0, 1, 9]
    assert parse_grid("evolution.n_sync=1,5,25") == ("evolution.n_sync", [1, 5, 25])
    assert parse_grid("evolution.removal=oldest,worst") == ("evolution.removal", ["oldest", "worst"])
    for bad in ("", "a", "3-1", "1,1", "-2"):
        with pytest.raises(UserError):
            parse_seeds(bad)


def test_overrides_replace_axes_add_sets_and_replace_seeds():
    base = Sweep(base={}, grid={"cluster.cores": [8], "evolution.n_sync": [1]}, sets={"stop.robots": 5}, seeds=[1])
    new = override_sweep(base, sets=["learning.budget=9", "cluster.cores=4"], grid={"evolution.n_sync": [1, 2]}, replicates=3)
    assert new.grid == {"cluster.cores": [8], "evolution.n_sync": [1, 2]}
    assert new.sets == {"stop.robots": 5, "learning.budget": 9}  # the grid axis wins over a fixed value of its key
    assert new.seeds == [1, 2, 3] and base.seeds == [1]
    assert override_sweep(base, seeds="2-3").seeds == [2, 3]
    with pytest.raises(UserError, match="not both"):
        override_sweep(base, seeds=[1], replicates=2)
