"""Profiles: a named set of config values that fills in only what the config leaves out, recorded
in full in config.toml, and one table (asyncevo.profiles.PROFILES) holding every value."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from asyncevo.config import RunConfig, config_from_dict, to_toml
from asyncevo.errors import UserError
from asyncevo.profiles import PROFILES, apply_profile

ROOT = Path(__file__).resolve().parents[1]


def _value(config: RunConfig, dotted: str):
    section, key = dotted.split(".")
    part = getattr(config, section)
    return part[key] if isinstance(part, dict) else getattr(part, key)


def test_paper_is_every_default() -> None:
    assert PROFILES["paper"] == {}
    assert config_from_dict({"profile": "paper"}) == config_from_dict({})


@pytest.mark.parametrize("dotted", sorted(PROFILES["reference"]))
def test_reference_sets_each_of_its_keys_to_a_non_default_value(dotted: str) -> None:
    ref, paper = config_from_dict({"profile": "reference"}), config_from_dict({})
    assert _value(ref, dotted) == PROFILES["reference"][dotted]
    assert _value(ref, dotted) != _value(paper, dotted)


def test_a_key_set_in_the_config_wins_over_the_profile() -> None:
    c = config_from_dict({"profile": "reference", "learning": {"novelty_k": 7}, "task": {"sensor_noise": 0.01}})
    assert c.learning["novelty_k"] == 7 and c.task.sensor_noise == 0.01
    assert c.evolution.update_sequence == "reference"


def test_apply_profile_copies_tables() -> None:
    data = {"evolution": {"pool_size": 4}}
    out = apply_profile(data, "reference")
    assert data == {"evolution": {"pool_size": 4}} and out["evolution"]["pool_size"] == 4


def test_the_resolved_config_round_trips_with_every_value() -> None:
    c = config_from_dict({"profile": "reference", "stop": {"robots": 5}})
    text = to_toml(c.to_dict())
    data = tomllib.loads(text)
    assert data["profile"] == "reference" and data["evolution"]["worst_ties"] == "earliest"
    assert config_from_dict(data) == c
    data["profile"] = "paper"  # every value is explicit: the profile name alone changes nothing else
    assert config_from_dict(data).evolution == c.evolution


def test_unknown_profile_is_a_user_error() -> None:
    with pytest.raises(UserError, match="profile"):
        config_from_dict({"profile": "as-published"})


def test_reference_sequence_needs_the_fill_warm_up() -> None:
    with pytest.raises(UserError, match="warmup"):
        config_from_dict({"profile": "reference", "evolution": {"warmup": "breed"}})


@pytest.mark.parametrize("variant", ["sgo", "ago", "sgw", "agw", "anw"])
def test_reference_scenarios_differ_from_the_paper_ones_by_the_profile_only(variant: str) -> None:
    ref = tomllib.loads((ROOT / "scenarios" / "reference" / f"{variant}.toml").read_text())
    paper = tomllib.loads((ROOT / "scenarios" / "paper" / f"{variant}.toml").read_text())
    assert ref.pop("profile") == "reference"
    assert ref.pop("name") == f"{variant}-reference" and paper.pop("name") == variant
    assert ref == paper


def test_bad_profile_on_the_command_line_exits_2_in_one_line(tmp_path: Path) -> None:
    proc = subprocess.run([sys.executable, "-m", "asyncevo", "run", str(ROOT / "scenarios" / "quickstart.toml"),
                           "--out", str(tmp_path / "run"), "--set", "profile=nope"], capture_output=True, text=True)
    assert proc.returncode == 2 and "profile" in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.parametrize("evaluator", ["kinematic", pytest.param("pybullet", marks=pytest.mark.slow)])
@pytest.mark.parametrize("profile", ["paper", "reference"])
def test_both_profiles_run_and_verify_on_both_evaluators(tmp_path: Path, evaluator: str, profile: str, capsys) -> None:
    # the commands in this process (asyncevo.cli.main): the claim is the profiles' runs, not the command line
    # (the one-line error of a bad profile is checked in a real process above)
    from asyncevo.cli import main

    out = tmp_path / "run"
    sets = [f"profile={profile}", f"task.evaluator={evaluator}", "evolution.pool_size=4", "evolution.n_sync=4",
            "stop.robots=12", "learning.pop_size=4", "learning.budget=8", "task.duration=12.0", "cluster.cores=4"]
    code = main(["run", str(ROOT / "scenarios" / "quickstart.toml"), "--out", str(out), "--quiet", *[a for s in sets for a in ("--set", s)]])
    assert code == 0, capsys.readouterr().err
    recorded = config_from_dict(tomllib.loads((out / "config.toml").read_text()))
    assert recorded.profile == profile and recorded.task.evaluator == evaluator
    assert (recorded.evolution.update_sequence == "reference") == (profile == "reference")
    code = main(["verify", str(out), "--recompute", "8"])
    assert code == 0, "".join(capsys.readouterr())


def test_a_recorded_config_without_a_later_key_reads_as_it_ran() -> None:
    # task.noise_stream's default became "counter": a config.toml written before the key existed ran
    # with the old stream, and its resume, replay and verify must keep it
    from asyncevo.config import config_from_dict
    from asyncevo.profiles import RECORDED_BEFORE, recorded_config

    old = {"seed": 3, "task": {"evaluator": "kinematic"}}
    assert config_from_dict(recorded_config(old)).task.noise_stream == "seed_sequence"
    assert config_from_dict(old).task.noise_stream == "counter"  # a new config takes the new default
    set_explicitly = {"task": {"noise_stream": "counter"}}
    assert recorded_config(set_explicitly)["task"]["noise_stream"] == "counter"
    assert old == {"seed": 3, "task": {"evaluator": "kinematic"}}  # not modified in place
    assert all(k.count(".") in (1, 2) for k in RECORDED_BEFORE)  # a section's key, or a plug-in table's
    # evolution.cppn_sums became "ordered" (mirror-image organ ties): an older run re-decodes with BLAS sums
    assert config_from_dict(recorded_config(old)).evolution.cppn_sums == "blas"
    assert config_from_dict(old).evolution.cppn_sums == "ordered"


def test_a_recorded_kinematic_run_without_its_table_ran_numpys_arithmetic() -> None:
    # [task.kinematic] arithmetic's default became "fast": a config.toml without the table (every run
    # recorded before it) ran the numpy arithmetic; a run of another evaluator ignores the table
    from asyncevo.config import config_from_dict
    from asyncevo.profiles import recorded_config

    old = {"seed": 3, "task": {"evaluator": "kinematic"}}
    assert config_from_dict(recorded_config(old)).task.evaluator_settings.arithmetic == "numpy"
    assert config_from_dict(old).task.evaluator_settings.arithmetic == "fast"
    new = {"task": {"evaluator": "kinematic", "kinematic": {"arithmetic": "fast"}}}
    assert config_from_dict(recorded_config(new)).task.evaluator_settings.arithmetic == "fast"
    pybullet = config_from_dict(recorded_config({"task": {"evaluator": "pybullet"}}))
    assert "kinematic" not in pybullet.to_dict()["task"] and pybullet.task.evaluator_settings.time_step == 1 / 40


def test_the_flat_cost_layout_reads_in_todays_tables() -> None:
    # before issue 22 every cost model's keys sat in [cost]: the chosen model's move to its table, the
    # others (never read by the run) are dropped; today's layout passes unchanged
    from asyncevo.profiles import FLAT_LAYOUT, current_layout, recorded_config

    flat = {"cost": {"model": "trace", "trace": "t.csv", "mean_s": 2.0, "body_setup_s": 0.5}, "task": {"evaluator": "trivial"}}
    assert current_layout(flat) == {"cost": {"model": "trace", "trace": {"path": "t.csv"}}, "task": {"evaluator": "trivial"}}
    assert current_layout(current_layout(flat)) == current_layout(flat)
    assert recorded_config(flat)["task"]["noise_stream"] == "seed_sequence" and flat["cost"]["trace"] == "t.csv"
    body = current_layout({"cost": {"model": "body", "body_setup_s": 0.5, "setup_s": 0.1}})
    assert body == {"cost": {"model": "body", "body": {"setup_s": 0.5}}}
    assert config_from_dict(body).cost.model_settings.setup_s == 0.5
    assert all(new.startswith(old.split(".")[0] + ".") and new.count(".") == 2 for old, new in FLAT_LAYOUT.items())
