"""A robot's life-cycle state has one writer: the evolution policy."""

from __future__ import annotations

import ast
import dataclasses
from pathlib import Path

import numpy as np

from asyncevo.evolution import EvolutionPolicy, Learned
from asyncevo.evolution.config import EvolutionConfig
from asyncevo.evolution.robot import STATE_FIELDS, Robot
from asyncevo.seeding import SeedTree

ROOT = Path(__file__).resolve().parents[1] / "asyncevo"
WRITER = ROOT / "evolution" / "policy.py"


def robot_state_writes(source: str) -> list[str]:
    """``obj.field = ...`` (or ``+=``) of a robot life-cycle field on anything but ``self``."""
    found = []
    for node in ast.walk(ast.parse(source)):
        targets = node.targets if isinstance(node, ast.Assign) else [node.target] if isinstance(node, (ast.AugAssign, ast.AnnAssign)) else []
        for target in targets:
            for t in ast.walk(target):
                if isinstance(t, ast.Attribute) and t.attr in STATE_FIELDS and not (isinstance(t.value, ast.Name) and t.value.id == "self"):
                    found.append(f"line {t.lineno}: {ast.unparse(t)}")
    return found


def test_the_state_fields_are_the_robots_fields_after_its_birth():
    names = [f.name for f in dataclasses.fields(Robot)]
    assert tuple(names[names.index("born_update") + 1:]) == STATE_FIELDS


def test_the_checker_sees_a_write():
    assert robot_state_writes("robot.fitness = 1.0\nr.age += 1\nself.age = 0\n") == ["line 1: robot.fitness", "line 2: r.age"]


def test_only_the_policy_writes_robot_state():
    writes = {str(p.relative_to(ROOT)): robot_state_writes(p.read_text(encoding="utf-8"))
              for p in ROOT.rglob("*.py") if p != WRITER}
    assert {p: w for p, w in writes.items() if w} == {}
    assert robot_state_writes(WRITER.read_text(encoding="utf-8"))  # the writer is where the writes are


def test_finishing_records_what_the_learner_found():
    policy = EvolutionPolicy(EvolutionConfig(pool_size=3), SeedTree(1))
    robot = policy.initial_population()[0]
    policy.started(robot, 2.0)
    learned = Learned(n_evals=7, fitness=0.25, best_params=np.ones(3), stop_reason="budget")
    assert policy.finished(robot, learned, 5.0) is None
    assert (robot.learn_start, robot.learn_end, robot.n_evals, robot.fitness, robot.stop_reason) == (2.0, 5.0, 7, 0.25, "budget")
    assert robot.pool_index == 0 and robot.age == 0 and robot.finished and policy.parents == [robot]
