"""Cost models: the body-dependent default, its fit, and the body-blind ones."""

from __future__ import annotations

import numpy as np
import pytest

from asyncevo.benchmarks.cost import design, fit, r_squared
from asyncevo.body import decode, random_genome
from asyncevo.config import config_from_dict
from asyncevo.costs import CostConfig
from asyncevo.costs import BODY_FEATURES, BodyCost, SimTimeCost, body_features, cost_model
from asyncevo.evaluators.protocol import EvalResult
from asyncevo.seeding import SeedTree


def result(sim_time: float) -> EvalResult:
    return EvalResult(1 / 64, np.zeros((8, 8), bool), np.zeros((180, 2)), sim_time > 10, sim_time, int(sim_time * 40))


def viable_bodies(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        plan = decode(random_genome(rng))
        if plan.viable:
            out.append(plan)
    return out


def test_the_default_cost_model_is_the_body_model():
    assert CostConfig().model == "body"
    assert isinstance(cost_model(config_from_dict({"stop": {"robots": 1}}).cost, SeedTree(0)), BodyCost)


def test_body_duration_is_set_up_plus_sim_time_times_the_body_rate():
    model = BodyCost(0.03, 0.002, (0.0005, 0.0001, 0.00005, 0.00002))
    for plan in viable_bodies(5):
        counts = np.array([plan.n_legs, plan.n_wheels, plan.n_casters, plan.n_sensors])
        rate = 0.002 + counts @ np.array([0.0005, 0.0001, 0.00005, 0.00002])
        assert model.duration(7, plan, result(60.0), 0.0) == pytest.approx(0.03 + 60.0 * rate)
        assert model.duration(7, plan, result(10.0), 0.0) == pytest.approx(0.03 + 10.0 * rate)


def test_body_duration_depends_on_the_body_deterministically():
    model = cost_model(CostConfig(), SeedTree(0))
    bodies = viable_bodies(12, seed=3)
    first = [model.duration(i, plan, result(60.0), cpu_s=0.123 * i) for i, plan in enumerate(bodies)]
    again = [cost_model(CostConfig(), SeedTree(9)).duration(i + 100, plan, result(60.0), 5.0) for i, plan in enumerate(bodies)]
    assert first == again  # neither the id, the seed nor the real CPU time matters: only the body and sim_time
    assert len(set(first)) > 1
    legged = max(bodies, key=lambda p: p.n_legs)
    wheeled = min(bodies, key=lambda p: p.n_legs)
    assert legged.n_legs > wheeled.n_legs
    assert model.duration(0, legged, result(60.0), 0.0) > model.duration(0, wheeled, result(60.0), 0.0)


def test_body_model_accepts_a_genome_and_refuses_no_body():
    genome = random_genome(np.random.default_rng(11))
    model = BodyCost(0.01, 0.001, (0.001, 0.0, 0.0, 0.0))
    assert model.duration(0, genome, result(60.0), 0.0) == model.duration(0, decode(genome), result(60.0), 0.0)
    with pytest.raises(ValueError, match="needs the evaluated body"):
        model.duration(3, None, result(60.0), 0.0)


def test_body_rate_is_never_negative():
    model = BodyCost(0.02, 0.0001, (-1.0, 0.0, 0.0, 0.0))
    legged = next(p for p in viable_bodies(30, seed=5) if p.n_legs)
    assert model.duration(0, legged, result(60.0), 0.0) == pytest.approx(0.02)


def test_sim_time_model_is_body_blind():
    model = SimTimeCost(0.04, 0.0043)
    a, b = viable_bodies(2, seed=8)
    assert model.duration(0, a, result(60.0), 0.0) == model.duration(1, b, result(60.0), 9.0) == pytest.approx(0.04 + 60 * 0.0043)


def test_every_body_cost_setting_is_a_config_key():
    cfg = config_from_dict({"stop": {"robots": 1}, "cost": {"body": {"s_per_sim_s_per_leg": 0.01, "setup_s": 0.5}}})
    model = cost_model(cfg.cost, SeedTree(0))
    assert model.setup_s == 0.5 and model.per_organ[BODY_FEATURES.index("n_legs")] == 0.01


def test_least_squares_fit_recovers_known_coefficients():
    rng = np.random.default_rng(4)
    feats = rng.integers(0, 5, (40, len(BODY_FEATURES))).astype(float)
    times = np.where(rng.random(40) < 0.5, 60.0, 10.0)
    true = np.array([0.03, 0.001, 0.0006, 0.0002, -0.00005, 0.00001])
    cpu = design(feats, times) @ true
    np.testing.assert_allclose(fit(feats, times, cpu), true, atol=1e-12)
    assert r_squared(cpu, cpu) == 1.0
    assert r_squared(cpu, np.full_like(cpu, cpu.mean())) == pytest.approx(0.0)


def test_body_features_are_the_organ_counts():
    plan = viable_bodies(1, seed=2)[0]
    assert body_features(plan).tolist() == [plan.n_legs, plan.n_wheels, plan.n_casters, plan.n_sensors]


@pytest.mark.slow
def test_bench_cost_prints_the_holdout_figures(capsys):
    from asyncevo.cli import main

    assert main(["bench", "cost", "--quick"]) == 0
    out = capsys.readouterr().out
    for figure in ("cost.r2_holdout", "cost.median_rel_error_holdout", "cost.setup_s", "cost.s_per_sim_s_per_leg"):
        assert figure in out


def test_a_new_cost_model_is_one_class_and_one_registration(monkeypatch):
    """A model with its own settings class and no base class: registering it is all it takes."""
    from dataclasses import dataclass

    from asyncevo import costs

    @dataclass(frozen=True)
    class NoKeys:
        pass

    class PerLegSecond:
        Settings = NoKeys
        deterministic = True

        @classmethod
        def from_settings(cls, settings, tree):
            return cls()

        def duration(self, eval_id, body, result, cpu_s):
            return 1.0 + body.n_legs

    monkeypatch.setitem(costs.COST_MODELS, "per_leg_second", PerLegSecond)
    config = config_from_dict({"stop": {"robots": 1}, "cost": {"model": "per_leg_second"}})  # validation reads the registry
    model = cost_model(config.cost, SeedTree(0))
    plan = viable_bodies(1, seed=4)[0]
    assert isinstance(model, PerLegSecond) and model.duration(0, plan, result(60.0), 0.0) == 1.0 + plan.n_legs
    assert costs.is_deterministic("per_leg_second") and not costs.is_deterministic("measured")


def test_each_cost_model_owns_its_settings_in_its_own_table():
    """[cost] holds model alone; the chosen model's keys are its own table's, unprefixed, and two
    models may share a key name without colliding."""
    from dataclasses import fields

    from asyncevo import costs
    from asyncevo.settings import keys

    assert list(keys(CostConfig)) == ["model"]
    assert [f.name for f in fields(costs.BodyCost.Settings)][0] == "setup_s" == [f.name for f in fields(costs.SimTimeCost.Settings)][0]
    cfg = config_from_dict({"stop": {"robots": 1}, "cost": {"model": "fixed", "fixed": {"duration_s": 2.5}}})
    assert cfg.cost.model_settings == costs.FixedCost.Settings(duration_s=2.5)
    assert cfg.to_dict()["cost"] == {"model": "fixed", "fixed": {"duration_s": 2.5}}
    sim = config_from_dict({"stop": {"robots": 1}, "cost": {"model": "sim_time", "sim_time": {"setup_s": 0.5}}})
    assert cost_model(sim.cost, SeedTree(0)).setup_s == 0.5 and CostConfig(model="sim_time").model_settings.setup_s == 0.04


def test_an_unregistered_cost_model_is_rejected_naming_the_registered_ones():
    from asyncevo.errors import UserError

    with pytest.raises(UserError, match="must be one of body, sim_time, lognormal, fixed, measured, trace"):
        config_from_dict({"stop": {"robots": 1}, "cost": {"model": "moon"}})


def test_expected_durations_are_known_before_the_evaluation_runs():
    """What dispatch orders see: no result, no real timing; the whole task at the body's rate."""
    from asyncevo.costs import FixedCost, LognormalCost, MeasuredCost, TraceCost
    from asyncevo.protocols import TaskSettings

    few, many = viable_bodies(2, seed=5)
    task = TaskSettings(duration=30.0)
    body = BodyCost(0.03, 0.001, (0.01, 0.002, 0.0005, 0.0001))
    assert body.expected(0, few, task) == pytest.approx(0.03 + 30.0 * body.rate(few))
    assert body.expected(0, few, task) == body.duration(9, few, result(30.0), 1.0)  # a full-length evaluation
    with pytest.raises(ValueError, match="needs the evaluated body"):
        body.expected(0, None, task)
    assert SimTimeCost(0.04, 0.0043).expected(3, many, task) == pytest.approx(0.04 + 30.0 * 0.0043)
    assert LognormalCost(0.8, 0.3, SeedTree(0)).expected(5, few, task) == 0.8
    assert FixedCost(0.5).expected(1, few, task) == 0.5
    assert MeasuredCost().expected(1, few, task) == 0.0
    assert TraceCost(np.array([1.0, 2.0, 6.0])).expected(7, few, task) == 3.0


def test_body_features_read_the_plans_memoised_counts():
    plan = viable_bodies(1, seed=3)[0]
    assert plan.organ_counts is plan.organ_counts and not plan.organ_counts.flags.writeable
    assert plan.organ_counts.tolist() == [plan.n_wheels, plan.n_sensors, plan.n_legs, plan.n_casters]
    features = body_features(plan)
    features[0] = 99.0  # a copy: the plan's counts are untouched
    assert body_features(plan)[0] == plan.n_legs
