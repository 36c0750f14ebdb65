"""The body-encoding registry (asyncevo.body.encoding): both encodings, JSON by config, today's unchanged."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import polars as pl
import pytest

from asyncevo.body import crossover, decode, genome_to_json, mutate, random_genome
from asyncevo.body.encoding import (
    BODY_ENCODINGS,
    NoViableBody,
    decode_any,
    encoding,
    genome_from_json_as,
    genome_to_json_any,
    plan_from_json,
    random_viable_with,
)


def test_both_encodings_are_registered_and_the_config_accepts_them():
    assert list(BODY_ENCODINGS) == ["asyncevo", "reference", "reference_crossover"]
    from asyncevo.config import config_from_dict
    from asyncevo.errors import UserError

    base = {"stop": {"robots": 5}}
    assert config_from_dict(base).evolution.body_encoding == "asyncevo"
    assert config_from_dict(base).evolution.morph_extent == "voxels"
    assert config_from_dict({**base, "evolution": {"body_encoding": "reference"}}).evolution.body_encoding == "reference"
    with pytest.raises(UserError, match="asyncevo, reference, reference_crossover"):
        config_from_dict({**base, "evolution": {"body_encoding": "nn2"}})


def test_asyncevo_encoding_is_todays_functions():
    enc = encoding("asyncevo")
    a, b = np.random.default_rng(4), np.random.default_rng(4)
    g1, g2 = enc.random(a), random_genome(b)
    assert genome_to_json(g1) == genome_to_json(g2)
    h = random_genome(b)
    assert enc.to_json(enc.mutate(enc.crossover(g1, enc.random(a), a), a)) == genome_to_json(mutate(crossover(g2, h, b), b))
    assert enc.decode(g1).same_as(decode(g2))


@pytest.mark.parametrize("name", ["asyncevo", "reference", "reference_crossover"])
def test_offspring_is_the_encoding_s_mutate_of_its_crossover(name: str):
    enc = encoding(name)
    rng = np.random.default_rng(17)
    for _ in range(10):
        a, b = enc.random(rng), enc.random(rng)
        a_text, b_text = enc.to_json(a), enc.to_json(b)
        r1, r2 = np.random.default_rng(3), np.random.default_rng(3)
        assert enc.to_json(enc.offspring(a, b, r1)) == enc.to_json(enc.mutate(enc.crossover(a, b, r2), r2))
        assert (enc.to_json(a), enc.to_json(b)) == (a_text, b_text)


def test_the_run_s_cppn_sums_reach_the_asyncevo_decoder():
    genome = random_genome(np.random.default_rng(243))
    for _ in range(3):  # the seed of tests/test_body_decode.py's mirror-image tie
        genome = mutate(genome, np.random.default_rng(244), rate=0.5)
    text = genome_to_json(genome)
    old, new = decode(genome, "blas"), decode(genome)
    assert not old.same_as(new)
    assert encoding("asyncevo", "blas").decode(genome).same_as(old) and encoding("asyncevo").decode(genome).same_as(new)
    assert plan_from_json(text, "asyncevo", "blas").same_as(old) and plan_from_json(text, None, "blas").same_as(old)
    assert plan_from_json(text, "asyncevo").same_as(new)
    assert encoding("reference", "blas") is encoding("reference")  # read by the asyncevo encoding only


@pytest.mark.parametrize("name", ["asyncevo", "reference", "reference_crossover"])
def test_genomes_round_trip_through_json_and_re_decode(name):
    enc = encoding(name)
    rng = np.random.default_rng(11)
    genome, plan, tries = random_viable_with(enc, rng)
    assert plan.viable and tries >= 1
    child = enc.mutate(enc.crossover(genome, enc.random(rng), rng), rng)
    text = genome_to_json_any(child)
    assert enc.equal(genome_from_json_as(text, name), child)
    assert plan_from_json(text, name).same_as(enc.decode(child)) and plan_from_json(text).same_as(decode_any(child))
    other, writer = ("reference", "asyncevo") if name == "asyncevo" else ("asyncevo", "reference")
    with pytest.raises(ValueError, match=f"set evolution.body_encoding to '{writer}'"):
        genome_from_json_as(text, other)


def test_the_reference_crossover_as_it_ran_returns_parent_1_and_the_written_rule_is_its_own_encoding():
    rng = np.random.default_rng(6)
    ran, written = encoding("reference"), encoding("reference_crossover")
    a, b = ran.random(rng), ran.random(rng)
    a_text, b_text = ran.to_json(a), ran.to_json(b)
    assert ran.to_json(ran.crossover(a, b, rng)) == a_text
    children = [written.crossover(a, b, np.random.default_rng(s)) for s in range(20)]
    assert any(ran.to_json(c) != a_text for c in children)  # activations taken from parent 2
    assert all(c.edges == a.edges for c in children)
    assert (ran.to_json(a), ran.to_json(b)) == (a_text, b_text)  # parents untouched


def test_random_viable_gives_up_with_the_count():
    class Never:
        def random(self, rng):
            return None

        def decode(self, genome):
            class P:
                viable = False
            return P()

    with pytest.raises(NoViableBody, match="3 draws"):
        random_viable_with(Never(), np.random.default_rng(0), max_tries=3)


def test_a_short_kinematic_study_runs_with_each_encoding(tmp_path, capsys):
    from asyncevo.cli import main

    for name in BODY_ENCODINGS:  # in this process (asyncevo.cli.main); the bad encoding below in a real one
        out = tmp_path / name
        argv = ["run", "scenarios/quickstart.toml", "--out", str(out), "--executor", "inline",
                "--quiet", "--no-report", "--set", "task.evaluator=kinematic", "--set", "stop.robots=12", "--set", "learning.budget=6",
                "--set", f"evolution.body_encoding={name}", "--set", "evolution.morph_extent=connectors"]
        assert main(argv) == 0, capsys.readouterr().err
        assert f'body_encoding = "{name}"' in (out / "config.toml").read_text()
        robots = pl.read_parquet(out / "robots.parquet")
        assert robots.height >= 12 and (robots["parent_a"] >= 0).any()
        for text in robots["genome"].to_list():
            plan = plan_from_json(text, name)
            assert plan.n_wheels == robots.filter(pl.col("genome") == text)["n_wheels"][0]
    bad = subprocess.run([sys.executable, "-m", "asyncevo", "run", "scenarios/quickstart.toml", "--out", str(tmp_path / "bad"),
                          "--set", "evolution.body_encoding=nn2"], capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "body_encoding" in bad.stderr and "Traceback" not in bad.stderr
