"""The PyBullet evaluator: the issue's checks with real physics (slow tests, still run in CI)."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from asyncevo.control.elman import n_params
from asyncevo.evaluators import EvalRequest, TaskSettings, evaluator_for
from asyncevo.evaluators.pybullet.build import build_robot, merge_voxels
from asyncevo.evaluators.pybullet.evaluator import body_origin
from asyncevo.task import examples
from asyncevo.task.robot_io import footprint
from test_evaluators_kinematic import HEAD_HALF, clearance, random_requests, results_in_two_processes, same

pytestmark = pytest.mark.slow


def test_merged_boxes_cover_the_voxels_exactly() -> None:
    rng = np.random.default_rng(0)
    for _ in range(5):
        vox = rng.random((11, 11, 11)) < 0.4
        cover = np.zeros_like(vox, dtype=int)
        for lo, hi in merge_voxels(vox):
            cover[lo[0] : hi[0] + 1, lo[1] : hi[1] + 1, lo[2] : hi[2] + 1] += 1
        assert np.array_equal(cover, vox.astype(int))
        assert len(merge_voxels(vox)) < vox.sum()


def _plans_for_geometry() -> list:
    return [make() for make in examples.EXAMPLES.values()] + [r.body for r in random_requests(6, 1, seed=2)]


def test_organ_geometry_fits_its_envelope_at_rest() -> None:
    margin = 0.003  # metres: Bullet pads every AABB by its collision margin
    for plan in _plans_for_geometry():
        client = p.connect(p.DIRECT)
        try:
            robot = build_robot(plan, (0.0, 0.0, 0.0), client)
            origin = body_origin(client, robot)
            assert np.allclose(origin[:2], 0.0, atol=1e-9)
            link = 0
            for organ in plan.organs:
                n_links = {"wheel": 1, "caster": 1, "leg": 2, "sensor": 0}[organ.kind]
                lo_env, hi_env = (np.array(c) for c in organ.envelope)
                for _ in range(n_links):
                    lo, hi = (np.array(c) - origin for c in p.getAABB(robot.body, link, physicsClientId=client))
                    assert np.all(lo >= lo_env - margin) and np.all(hi <= hi_env + margin), (organ, lo, hi, lo_env, hi_env)
                    link += 1
            fp = footprint(plan)
            lo, hi = (np.array(c) - origin for c in p.getAABB(robot.body, -1, physicsClientId=client))
            assert lo[0] >= fp[0] - margin and hi[0] <= fp[1] + margin and lo[1] >= fp[2] - margin and hi[1] <= fp[3] + margin
        finally:
            p.disconnect(client)


def test_two_wheeler_driven_forward_moves_forward_and_visits_tiles() -> None:
    plan = examples.two_wheeler()
    res = evaluator_for("pybullet").evaluate(EvalRequest(plan, examples.constant_output_params(plan, [1, -1]), seed=0))
    assert res.moved and res.sim_time == pytest.approx(60.0)
    five_s = res.trajectory[int(round(5 / (60 / 179)))]
    assert five_s[0] < 0.6 - 0.4 and abs(five_s[1] + 0.61) < 0.05  # forward = body +x = world -x
    assert res.descriptor.sum() > 1


def test_zero_outputs_are_not_moved_after_ten_seconds() -> None:
    plan = examples.two_wheeler()
    res = evaluator_for("pybullet").evaluate(EvalRequest(plan, np.zeros(n_params(*plan.controller_shape)), seed=1))
    assert not res.moved and res.sim_time == pytest.approx(10.0) and res.fitness == 1 / 64
    assert res.steps == 20 + 400  # 0.5 s of settling, then 10 s of 1/40 s steps


def test_same_request_in_two_processes_is_identical() -> None:
    req, warm = random_requests(2, 1, seed=5)
    a, b = results_in_two_processes("pybullet", req, warm)
    assert same(a, b) and same(a, evaluator_for("pybullet").evaluate(req))


def test_nothing_leaves_the_arena_or_enters_an_obstacle() -> None:
    ev = evaluator_for("pybullet")
    task = TaskSettings(stop_if_still_after=60.0)
    reqs = [EvalRequest(r.body, r.params, r.seed, task) for r in random_requests(24, 1, seed=21)]
    plan = examples.two_wheeler()
    reqs.append(EvalRequest(plan, examples.constant_output_params(plan, [1, -0.5]), seed=0, task=task))
    for req in reqs:
        res = ev.evaluate(req)
        assert clearance(res.trajectory, "side_obstacles").min() > HEAD_HALF - 0.01


def test_not_moved_rule_drops_at_most_still_moves_moving_steps_in_the_first_ten_seconds() -> None:
    import pybullet as pb

    from asyncevo.evaluators.pybullet.evaluator import PhysicsSettings, run_episode
    from test_evaluators_kinematic import moving_steps

    plan = examples.two_wheeler()
    params = examples.constant_output_params(plan, [1, -1])
    client = pb.connect(pb.DIRECT)
    try:
        episode = run_episode(plan, params, 0, TaskSettings(duration=12.0, stop_if_still_after=60.0), client, PhysicsSettings())
    finally:
        pb.disconnect(client)
    m = moving_steps(episode.xyz, 0.001, 100)  # x, y or z, as the reference's move_counter
    assert 10 < m <= 100
    for still_moves, dropped in ((m, True), (m - 1, False)):
        res = evaluator_for("pybullet").evaluate(EvalRequest(plan, params, seed=0, task=TaskSettings(still_moves=still_moves)))
        assert res.moved is not dropped
        assert res.sim_time == pytest.approx(10.0 if dropped else 60.0)
