import tomllib

import pytest

from asyncevo.config import apply_sets, config_from_dict, load_config, parse_set, to_toml
from asyncevo.errors import UserError


def test_defaults_resolve_and_round_trip_through_toml():
    cfg = config_from_dict({})
    assert cfg.evolution.pool_size == 25 and cfg.n_sync == 1 and cfg.cluster.dispatch == "fifo"
    text = to_toml(cfg.to_dict())
    again = config_from_dict(tomllib.loads(text))
    assert again == cfg
    assert "sync_ratio" not in text


@pytest.mark.parametrize(
    "data, message",
    [
        ({"evolution": {"poolsize": 3}}, "unknown config key evolution.poolsize"),
        ({"bogus": 1}, "unknown config key bogus"),
        ({"cluster": {"cores": 0}}, "cluster.cores = 0 must be between 1 and 1e+07"),
        ({"cluster": {"cores": "many"}}, "cluster.cores = 'many' must be an integer"),
        ({"evolution": {"pool_size": 5, "n_sync": 6}}, "n_sync = 6 must be <= evolution.pool_size = 5"),
        ({"evolution": {"removal": "youngest"}}, "must be one of oldest, worst"),
        ({"task": {"evaluator": "mujoco"}}, "task.evaluator = 'mujoco' must be one of"),
        ({"learning": {"budget": -5}}, "budget"),
        ({"learning": {"no_such": 1}}, "unknown config key learning.no_such"),
        ({"stop": {"robots": 0}}, "sets no limit"),
        ({"evolution": {"n_sync": 2, "sync_ratio": 0.5}}, "give only one"),
        ({"evolution": {"sync_ratio": 1.5}}, "between 0 and 1"),
        ({"cluster": "big"}, "must be a [cluster] table"),
        ({"seed": -1}, "seed = -1"),
        ({"evolution": {"pool_size": True}}, "must be an integer"),
    ],
)
def test_bad_values_give_one_line_errors(data, message):
    with pytest.raises(UserError) as exc:
        config_from_dict(data)
    assert message in str(exc.value)
    assert "\n" not in str(exc.value)


def test_sync_ratio_resolves_to_n():
    assert config_from_dict({"evolution": {"pool_size": 25, "sync_ratio": 0.5}}).n_sync == 12
    assert config_from_dict({"evolution": {"pool_size": 25, "sync_ratio": 0.0}}).n_sync == 1
    assert config_from_dict({"evolution": {"pool_size": 25, "sync_ratio": 1.0}}).n_sync == 25


def test_set_assignments():
    assert parse_set("cluster.cores=32") == (["cluster", "cores"], 32)
    assert parse_set("task.evaluator=kinematic") == (["task", "evaluator"], "kinematic")
    assert parse_set("cost.lognormal.sigma=0.25") == (["cost", "lognormal", "sigma"], 0.25)
    assert parse_set("evolution.novelty_archive=true") == (["evolution", "novelty_archive"], True)
    data = apply_sets({"cluster": {"cores": 4}}, ["cluster.cores=8", "stop.robots=3"])
    assert data == {"cluster": {"cores": 8}, "stop": {"robots": 3}}
    with pytest.raises(UserError, match="expected key=value"):
        parse_set("cores")


def test_missing_and_malformed_files(tmp_path):
    with pytest.raises(UserError, match="does not exist"):
        load_config(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[evolution\npool_size = 3\n")
    with pytest.raises(UserError, match="not valid TOML"):
        load_config(bad)


def test_load_with_overrides(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text('seed = 4\n[cluster]\ncores = 2\n')
    cfg = load_config(path, sets=["cluster.cores=9"], seed=11)
    assert cfg.cluster.cores == 9 and cfg.seed == 11


def test_every_shipped_scenario_validates():
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "scenarios"
    files = sorted(root.glob("*.toml")) + sorted((root / "paper").glob("*.toml"))
    assert len(files) >= 6
    for f in files:
        cfg = load_config(f)
        load_config(f, sets=["task.evaluator=kinematic"])
        if f.parent.name == "paper":
            assert cfg.evolution.pool_size == 25 and cfg.learning["budget"] == 200
            assert cfg.task.arena == "side_obstacles"


@pytest.mark.parametrize("argv", [
    ["run", "{ws}/good.toml", "--set", "cluster..cores=3"],
    ["run", "{ws}/good.toml", "--set", "cluster.=3"],
    ["run", "{ws}/good.toml", "--set", ".cores=3"],
    ["sweep", "{ws}/sweep.toml", "--grid", "cluster..cores=2,3", "--dry-run"],
    ["sweep", "{ws}/dotted.toml", "--dry-run"],
], ids=["double dot", "trailing dot", "leading dot", "sweep --grid", "sweep file grid"])
def test_a_key_with_an_empty_part_is_refused_not_read_as_another_key(tmp_path, capsys, argv):
    """``cluster..cores`` is a typo, not ``cluster.cores``; ``cluster.=3`` is not the table ``cluster``."""
    from asyncevo.cli import main
    from engine_helpers import trivial_toml

    (tmp_path / "good.toml").write_text(trivial_toml(10))
    (tmp_path / "sweep.toml").write_text('base = "good.toml"\nreplicates = 1\n')
    (tmp_path / "dotted.toml").write_text('base = "good.toml"\n[grid]\n"cluster..cores" = [2, 3]\n')
    options = ["--quiet", "--no-report", "--executor", "inline"] if argv[0] == "run" else []
    assert main([*[a.format(ws=tmp_path) for a in argv], "--out", str(tmp_path / "new"), *options]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "the key has an empty part" in err and "e.g. cluster.cores" in err, err
    assert not (tmp_path / "new").exists()


@pytest.mark.parametrize("which", ["run", "sweep"])
def test_a_config_saved_with_a_byte_order_mark_is_named_as_such(tmp_path, capsys, which):
    """Some editors start a UTF-8 file with a BOM, which TOML does not allow: the error says so and how
    to save it, not only 'Invalid statement (at line 1, column 1)'."""
    from asyncevo.cli import main
    from engine_helpers import trivial_toml

    (tmp_path / "good.toml").write_text(trivial_toml(10))
    (tmp_path / "bom.toml").write_bytes(b"\xef\xbb\xbf" + (trivial_toml(10) if which == "run" else 'base = "good.toml"\n').encode())
    argv = ["run", str(tmp_path / "bom.toml"), "--quiet", "--no-report"] if which == "run" else ["sweep", str(tmp_path / "bom.toml"), "--dry-run"]
    assert main([*argv, "--out", str(tmp_path / "new")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "bom.toml is not valid TOML" in err and "it starts with a byte-order mark" in err and "without a BOM" in err, err
    assert not (tmp_path / "new").exists()


@pytest.mark.parametrize("text", ["", "\n\n", "# only a comment\n"])
def test_a_scenario_with_no_setting_is_refused_as_empty(tmp_path, text):
    from asyncevo.config import load_config

    path = tmp_path / "s.toml"
    path.write_text(text)
    with pytest.raises(UserError, match="holds no settings \\(empty, or truncated\\?\\)"):
        load_config(path)
