"""The real evaluator: one exploration-task episode in PyBullet (DIRECT mode).

Every evaluation gets a fresh physics client (``p.connect(p.DIRECT)``, ~4 ms), so nothing carries over
between evaluations; ``deterministicOverlappingPairs=1`` makes the broadphase order independent of
memory addresses; sensor noise comes from the request's seed. A result therefore depends only on the
request (and this evaluator's physics settings below).

Episode: the robot is built at the arena's start pose (see ``Arena.start_pose``), its lowest point
1 mm above the floor, and allowed ``SETTLE_TIME`` = 0.5 s with wheels braked and legs at rest so that
dropping or tipping onto its chassis is over before the task clock starts (settling steps are counted
in ``steps`` but not in ``sim_time``). Then, every control period (0.1 s): read the sensors (one
``rayTestBatch``), step the Elman network, set the wheel velocities, and run the physics steps of the
period, moving each leg joint's target along its oscillator at every physics step. After each control
step the chassis centre is recorded; the step "moved" the robot when it went more than
``move_threshold`` (1 mm) in x, y or z (the reference's ``move_counter`` in ``M_NIPES::finish_eval``).
A robot with at most ``still_moves`` (10) moving control steps in the first ``stop_if_still_after``
(10 s) is stopped there and dropped: ``moved=False``, ``sim_time=10``.

Physics settings (the ``[task.pybullet]`` table, :class:`~asyncevo.evaluators.pybullet_settings.PhysicsSettings`;
the defaults), chosen on measurements on this machine
(24 random viable robots with random controllers, 60 s each, against a 1/240 s, 50-iteration reference;
CPU seconds per evaluation on a shared 2-core machine):

    step    iterations  CPU s/eval  Spearman(fitness)  Spearman(path length)  path length ratio
    1/120   10          0.59        0.82               0.95                   1.00
    1/60    10          0.36        0.67               0.92                   1.02
    1/60     5          0.34        0.62               0.86                   1.04
    1/40    10          0.28        0.64               0.84                   0.91
    1/30    10          0.23        0.58               0.84                   0.89

  Every setting agrees with the reference to about 0.01 in mean |fitness difference| (less than one
  tile) and none became unstable (no robot rose above its rest height). Contact dynamics are chaotic,
  so even 1/120 s only reaches 0.82 rank agreement with 1/240 s. We take **1/40 s with 10 solver
  iterations** (4 physics steps per control step): the cheapest setting that stays within the
  goal of 0.3 s per evaluation, at a small loss of agreement against 1/60 s (fewer iterations barely
  save time: contact set-up, not iterations, dominates a step). The robots weigh 0.65-1.0 kg, with
  contact features of 0.012-0.03 m, and move at most 0.18 m/s (4.5 mm per step).
- static arena bodies are rigid bodies (maximal coordinates): as multibodies they cost ~6 us each per step.
- the base's collision shape is one convex hull (of skeleton, head and sensor boards); see ``build.py``.
- wheel motors: velocity control, maximum torque 0.183 N m; leg servos: position control with
  ``positionGain`` 0.3 on a command rate-limited to 7 rad/s (``servo_command``), torque
  0.385 N m (yaw) and 0.742 N m (pitch, the joint that carries the weight).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pybullet as p

from asyncevo.body.geometry import LEG_TORQUES, SENSOR_RANGE, WHEEL_MAX_SPEED, WHEEL_TORQUE
from asyncevo.body.plan import BodyPlan
from asyncevo.control.elman import unpack
from asyncevo.evaluators.protocol import EvalRequest, EvalResult, TaskSettings
from asyncevo.evaluators.pybullet.build import ARENA_GROUP, RobotModel, build_arena, build_robot
from asyncevo.evaluators.pybullet_settings import PhysicsSettings
from asyncevo.task.arena import Arena, load_arena
from asyncevo.task.robot_io import (
    ControllerLayout,
    as_plan,
    footprint,
    leg_commands,
    sensor_noise,
)
from asyncevo.task.scoring import fitness, resample_trajectory, visited_matrix

SETTLE_TIME = 0.5  # seconds of physics before the task clock starts
LEG_POSITION_GAIN = 0.3


@dataclass
class Episode:
    """What one episode recorded: positions (m) of the chassis centre at t = 0 and after each control
    step, the controller's inputs and outputs per control step, steps, moved flag."""

    xyz: np.ndarray
    inputs: np.ndarray
    outputs: np.ndarray
    moved: bool
    control_steps: int
    physics_steps: int
    final_base: tuple[tuple[float, ...], tuple[float, ...]] = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
    final_joints: tuple[float, ...] = ()


def body_origin(client: int, robot: RobotModel) -> np.ndarray:
    """World position (m) of the chassis centre (body-frame origin) of a built robot."""
    (px, py, pz), (x, y, z, w) = p.getBasePositionAndOrientation(robot.body, physicsClientId=client)
    cx, cy, cz = robot.com_tuple
    # p - R(q) com, with R(q) the rotation of the unit quaternion (x, y, z, w); scalar maths is faster here
    rx = (1 - 2 * (y * y + z * z)) * cx + 2 * (x * y - z * w) * cy + 2 * (x * z + y * w) * cz
    ry = 2 * (x * y + z * w) * cx + (1 - 2 * (x * x + z * z)) * cy + 2 * (y * z - x * w) * cz
    rz = 2 * (x * z - y * w) * cx + 2 * (y * z + x * w) * cy + (1 - 2 * (x * x + y * y)) * cz
    return np.array([px - rx, py - ry, pz - rz])


def sensor_readings(hits: tuple, noise: np.ndarray) -> list[float]:
    """Readings (m) from ``rayTestBatch`` hits: ``asyncevo.task.robot_io.sensor_reading`` in scalar
    form (the same IEEE operations: ``min(max(d + noise, 0), range)`` for a hit, else 0)."""
    out = []
    for hit, eps in zip(hits, noise.tolist()):
        out.append(min(max(hit[2] * SENSOR_RANGE + eps, 0.0), SENSOR_RANGE) if hit[0] >= 0 else 0.0)
    return out


class _Motors:
    """The robot's motors: every joint's default velocity motor switched off, then wheels driven by
    velocity and leg joints by position (torque-limited)."""

    def __init__(self, robot: RobotModel, client: int) -> None:
        self.body, self.client = robot.body, client
        self.wheels, self.legs = list(robot.wheel_joints), list(robot.leg_joints)
        self.leg_forces = [LEG_TORQUES[1], LEG_TORQUES[2]] * (len(self.legs) // 2)
        self.gains = [LEG_POSITION_GAIN] * len(self.legs)
        for j in range(p.getNumJoints(robot.body, physicsClientId=client)):
            p.setJointMotorControl2(robot.body, j, p.VELOCITY_CONTROL, targetVelocity=0.0, force=0.0, physicsClientId=client)

    def drive_wheels(self, speed: np.ndarray) -> None:
        """Wheel speeds in rad/s."""
        if self.wheels:
            p.setJointMotorControlArray(self.body, self.wheels, p.VELOCITY_CONTROL, targetVelocities=list(speed),
                                        forces=[WHEEL_TORQUE] * len(self.wheels), physicsClientId=self.client)

    def drive_legs(self, target: list[float]) -> None:
        """Leg joint angles in radians."""
        if self.legs:
            p.setJointMotorControlArray(self.body, self.legs, p.POSITION_CONTROL, targetPositions=target,
                                        forces=self.leg_forces, positionGains=self.gains, physicsClientId=self.client)


def _world(plan: BodyPlan, task: TaskSettings, client: int, physics: PhysicsSettings, visual: bool) -> RobotModel:
    """The physics settings, the arena and the robot at its start pose in ``client``."""
    arena = load_arena(task.arena)
    p.setPhysicsEngineParameter(fixedTimeStep=physics.time_step, numSolverIterations=physics.solver_iterations,
                                numSubSteps=0, deterministicOverlappingPairs=1, physicsClientId=client)
    p.setGravity(0.0, 0.0, -9.81, physicsClientId=client)
    build_arena(arena, client, visual=visual)
    return build_robot(plan, arena.start_pose(footprint(plan)), client, visual=visual)


def _substeps(task: TaskSettings, physics: PhysicsSettings) -> int:
    """Physics steps per control period (the period must be a whole number of steps)."""
    return physics.substeps(task.control_period)


def run_episode(
    plan: BodyPlan,
    params: np.ndarray,
    seed: int,
    task: TaskSettings,
    client: int,
    physics: PhysicsSettings = PhysicsSettings(),
    visual: bool = False,
    on_control_step: Callable[[int, np.ndarray], None] | None = None,
) -> Episode:
    """Run one episode in ``client``, a freshly connected (empty) physics client; see the module docstring.
    ``visual`` adds colours (for GUI replays); ``on_control_step(k, xyz)`` is called after each control
    step with the chassis centre's position (metres)."""
    layout = ControllerLayout.of(plan)
    net = unpack(np.asarray(params, dtype=np.float64), layout.n_in, layout.n_out).instance()
    n_ctrl = int(round(task.duration / task.control_period))
    n_still = int(round(task.stop_if_still_after / task.control_period))
    move_threshold, still_moves = task.still_rule()
    sub = _substeps(task, physics)
    noise = sensor_noise(seed, n_ctrl, layout.n_in, task.noise_stream, task.sensor_noise)
    robot = _world(plan, task, client, physics, visual)
    motors = _Motors(robot, client)
    motors.drive_wheels(np.zeros(len(motors.wheels)))
    motors.drive_legs([0.0] * len(motors.legs))
    physics_steps = 0
    for _ in range(int(round(SETTLE_TIME / physics.time_step))):
        p.stepSimulation(physicsClientId=client)
        physics_steps += 1

    xyz = np.empty((n_ctrl + 1, 3))
    xyz[0] = body_origin(client, robot)
    inputs = np.zeros((n_ctrl, layout.n_in))
    outputs = np.zeros((n_ctrl, layout.n_out))
    phase = np.zeros(len(motors.legs))
    command = np.zeros(len(motors.legs))
    moves = 0  # control steps that moved the body
    moved = True  # until the not-moved rule drops the evaluation
    k = 0
    while k < n_ctrl:
        if layout.n_in:
            hits = p.rayTestBatch(robot.ray_from.tolist(), robot.ray_to.tolist(), parentObjectUniqueId=robot.body,
                                  parentLinkIndex=-1, collisionFilterMask=ARENA_GROUP, physicsClientId=client)
            inputs[k] = sensor_readings(hits, noise[k])
        out = net.step(inputs[k])
        outputs[k] = out
        motors.drive_wheels(out[layout.wheel_slice] * WHEEL_MAX_SPEED)
        if motors.legs:
            commands, phase, command = leg_commands(phase, command, out[layout.leg_slice], sub, physics.time_step,
                                                    task.leg_rule, k * task.control_period)
            rows = commands.tolist()
        for s in range(sub):
            if motors.legs:
                motors.drive_legs(rows[s])
            p.stepSimulation(physicsClientId=client)
            physics_steps += 1
        k += 1
        xyz[k] = body_origin(client, robot)
        moves += bool(np.any(np.abs(xyz[k] - xyz[k - 1]) > move_threshold))
        if on_control_step is not None:
            on_control_step(k, xyz[k])
        if k == n_still and moves <= still_moves:
            moved = False
            break
    base = p.getBasePositionAndOrientation(robot.body, physicsClientId=client)
    joints = tuple(state[0] for state in p.getJointStates(robot.body, range(p.getNumJoints(robot.body, physicsClientId=client)),
                                                          physicsClientId=client))
    return Episode(xyz[: k + 1], inputs[:k], outputs[:k], moved, k, physics_steps, base, joints)


def score(episode: Episode, task: TaskSettings, arena: Arena) -> EvalResult:
    """The task's :class:`EvalResult` from a recorded episode."""
    xy = episode.xyz[:, :2]
    descriptor = visited_matrix(xy, arena)
    times = np.arange(xy.shape[0]) * task.control_period
    return EvalResult(
        fitness=fitness(descriptor),
        descriptor=descriptor,
        trajectory=resample_trajectory(times, xy, task.duration),
        moved=episode.moved,
        sim_time=episode.control_steps * task.control_period,
        steps=episode.physics_steps,
    )


class PyBulletEvaluator:
    """``evaluate(request) -> EvalResult`` in a fresh PyBullet DIRECT client per evaluation, with the
    physics of its settings (``[task.pybullet]``)."""

    name = "pybullet"
    batch_size = 1
    Settings = PhysicsSettings

    def __init__(self, physics: PhysicsSettings = PhysicsSettings()) -> None:
        self.physics = physics

    def evaluate(self, request: EvalRequest) -> EvalResult:
        plan = as_plan(request.body)
        client = p.connect(p.DIRECT)
        try:
            episode = run_episode(plan, request.params, request.seed, request.task, client, self.physics)
        finally:
            p.disconnect(physicsClientId=client)
        return score(episode, request.task, load_arena(request.task.arena))

    def evaluate_many(self, requests: list[EvalRequest]) -> list[EvalResult]:
        return [self.evaluate(r) for r in requests]
