"""How a body-plan meets the task, identically in every evaluator.

Controller I/O ordering (one Elman network per evaluation, shape ``plan.controller_shape``):

- inputs: one per proximity sensor, in organ order (the order of ``plan.organs``); each is the
  time-of-flight distance in metres, or 0 when nothing is within ``SENSOR_RANGE``;
- outputs: first one per wheel, in organ order; then two per leg, in organ order, ``(yaw, pitch)``
  for each leg. So output ``n_wheels + 2*k`` is leg k's yaw joint and ``n_wheels + 2*k + 1`` its pitch.

Actuation:

- wheel: target angular velocity ``out * WHEEL_MAX_SPEED`` rad/s about the face's outward normal
  (right-hand rule; mirror-mounted motors, so equal outputs on opposite faces turn the body);
- leg joint: an oscillator whose frequency the output sets, ``f = 1.5 * (out + 1)`` Hz (0..3 Hz); its
  phase integrates ``2 pi f`` over time (frequency held over each control period) from 0, and the
  target angle is ``LEG_MAX_ANGLE * sin(phase)`` (a cosine shifted a quarter period so each leg starts
  at its rest pose; the amplitude is the +-80 degree limit). The servo command follows that target at
  most ``LEG_MAX_VELOCITY`` (7 rad/s) fast (:func:`servo_command`, at every physics or model step).
  Yaw turns about the face's (rolled) up axis; positive pitch turns the leg tip down. A body at rest
  with zero outputs therefore still moves its legs (1.5 Hz): only wheel-only bodies stand still.
  With ``task.leg_rule = "reference"`` (``misc::get_next_joint_position`` and ``sinusoidal``,
  EAFramework/src/misc/utilities.cpp@4ef0f145, called at every control update by
  ``sim::sentCommandToJointsOscillatory``): at control step k (time ``t = k * control_period``) the
  target becomes ``clip(previous target + LEG_MAX_ANGLE * f * 0.1 * cos(f t), +-LEG_MAX_ANGLE)`` with
  ``f = 1.5 * (out + 1)`` in [0, 3] *radians per second* (the reference's ``cos(time * frequency)``), held
  over the period; the servo follows it as above (an increment is at most 0.42 rad per 0.1 s, within
  the 7 rad/s limit). The cosine is taken in float32, like the oscillator's sine.

Sensors: a ray from the front of the sensor board (``SENSOR_BOARD`` out of the face) along the outward
normal, ``SENSOR_RANGE`` long, against walls and obstacles (never the robot itself). A reading in
range is ``clip(distance + noise, 0, SENSOR_RANGE)`` with noise ~ N(0, ``task.sensor_noise``) drawn for
each control step and sensor from the request's seed by the stream ``task.noise_stream`` names
(:mod:`asyncevo.task.noise_stream`): both evaluators draw the same noise for the same request.

The robot's tracked point is its chassis centre (the body-frame origin, the grid centre). It starts at
``Arena.start_pose(footprint(plan))``: the arena's start, nudged clear of walls and blocks for big bodies.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from asyncevo.body.geometry import (
    HALF,
    HEAD_SIZE,
    LEG_MAX_ANGLE,
    ORGAN_SPECS,
    SENSOR_RANGE,
    VOXEL_SIZE,
)
from asyncevo.protocols import SENSOR_NOISE_SD
from asyncevo.body.plan import BodyPlan, Organ
from asyncevo.task import noise_stream

# Organ geometry used by every evaluator (metres), inside the envelopes of asyncevo.body.geometry:
WHEEL_RADIUS, WHEEL_WIDTH, WHEEL_OFFSET = 0.03, 0.01, 0.025  # OFFSET: disc centre out of the face
CASTER_RADIUS, CASTER_OUT, CASTER_DOWN = 0.012, 0.016, 0.018  # ball centre out of / below the face centre
LEG_SEG1, LEG_SEG2, LEG_HALF = 0.03, 0.04, 0.015  # yaw segment, pitch segment, half cross-section
SENSOR_BOARD = 0.01  # board thickness: rays start this far out of the face

LEG_BASE_FREQUENCY = 1.5  # Hz (rad/s with leg_rule = "reference"): f = LEG_BASE_FREQUENCY * (out + 1)
LEG_REFERENCE_GAIN = 0.1  # the reference's increment factor in misc::get_next_joint_position (seconds)
LEG_RULES = ("oscillator", "reference")
LEG_MAX_VELOCITY = 7.0  # rad/s: a hobby servo's ~0.15 s per 60 degrees; commands follow targets no faster


@dataclass(frozen=True)
class ControllerLayout:
    """Which organ feeds which controller input and takes which output (indices into ``plan.organs``)."""

    sensors: tuple[int, ...]
    wheels: tuple[int, ...]
    legs: tuple[int, ...]

    @classmethod
    def of(cls, plan: BodyPlan) -> "ControllerLayout":
        kinds = [o.kind for o in plan.organs]
        return cls(
            sensors=tuple(i for i, k in enumerate(kinds) if k == "sensor"),
            wheels=tuple(i for i, k in enumerate(kinds) if k == "wheel"),
            legs=tuple(i for i, k in enumerate(kinds) if k == "leg"),
        )

    @property
    def n_in(self) -> int:
        return len(self.sensors)

    @property
    def n_out(self) -> int:
        return len(self.wheels) + 2 * len(self.legs)

    @property
    def wheel_slice(self) -> slice:
        return slice(0, len(self.wheels))

    @property
    def leg_slice(self) -> slice:
        """Outputs of the leg joints, ``(yaw, pitch)`` per leg, legs in organ order."""
        return slice(len(self.wheels), self.n_out)


def leg_frequency(out: np.ndarray) -> np.ndarray:
    """Oscillator frequency (Hz) for leg outputs in (-1, 1)."""
    return LEG_BASE_FREQUENCY * (np.asarray(out, dtype=np.float64) + 1.0)


def leg_target(phase: np.ndarray) -> np.ndarray:
    """Target joint angle (radians, within +-LEG_MAX_ANGLE) for an oscillator phase (radians).

    The sine is taken in float32 (error ~1e-7 rad, far below any servo's resolution): numpy's float64
    sine costs ~10x more and this runs for every leg joint at every physics or model step."""
    return LEG_MAX_ANGLE * np.sin(np.asarray(phase, dtype=np.float32)).astype(np.float64)


def servo_command(previous: np.ndarray, target: np.ndarray, dt: float) -> np.ndarray:
    """The next servo command (radians): ``previous`` moved toward ``target`` by at most
    ``LEG_MAX_VELOCITY * dt`` (``dt`` in seconds)."""
    step = LEG_MAX_VELOCITY * dt
    return previous + np.clip(target - previous, -step, step)


def reference_leg_target(previous: np.ndarray, out: np.ndarray, time: float) -> np.ndarray:
    """The reference's next joint target (radians) from the previous one, the leg outputs and the
    control step's time (seconds): see the module docstring (``leg_rule = "reference"``)."""
    f = leg_frequency(out)
    cos = np.cos(np.asarray(f * time, dtype=np.float32)).astype(np.float64)
    return np.clip(previous + LEG_MAX_ANGLE * f * LEG_REFERENCE_GAIN * cos, -LEG_MAX_ANGLE, LEG_MAX_ANGLE)


def leg_commands(phase: np.ndarray, command: np.ndarray, out: np.ndarray, n_sub: int, dt: float,
                 rule: str = "oscillator", time: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Servo commands for the ``n_sub`` physics steps (``dt`` s each) of one control period.

    ``phase``, ``command`` (radians) and the leg outputs ``out`` have shape ``(..., J)``; returns the
    commands ``(..., n_sub, J)`` and the phase (wrapped to [0, 2 pi)) and command after the period.
    With ``rule = "reference"`` the phase slot holds the joint target instead, and ``time`` (seconds)
    is the control step's (:func:`reference_leg_target`). Element-wise only, so a batch gives
    bit-identical results to its members run alone.
    """
    if rule == "reference":
        target = reference_leg_target(phase, out, time)
        targets = np.repeat(target[..., None, :], n_sub, axis=-2)
    else:
        step = leg_frequency(out) * (2.0 * math.pi * dt)
        k = np.arange(1, n_sub + 1, dtype=np.float64)[:, None]
        phases = phase[..., None, :] + step[..., None, :] * k
        targets = leg_target(phases)
    commands = np.empty_like(targets)
    c = command
    for s in range(n_sub):
        c = servo_command(c, targets[..., s, :], dt)
        commands[..., s, :] = c
    if rule == "reference":
        return commands, target, c
    return commands, np.mod(phases[..., -1, :], 2.0 * math.pi), c


def sensor_noise(seed: int, n_steps: int, n_sensors: int, stream: str, sd: float = SENSOR_NOISE_SD) -> np.ndarray:
    """Noise (metres) ``(n_steps, n_sensors)`` of standard deviation ``sd`` (metres; the task's
    ``sensor_noise``) for one request from the ``task.noise_stream`` named ``stream``
    (:mod:`asyncevo.task.noise_stream`): the same in every evaluator."""
    return noise_stream.sensor_noise(seed, n_steps, n_sensors, stream, sd)


def sensor_reading(distance: np.ndarray, noise: np.ndarray) -> np.ndarray:
    """Readings (metres) from true distances (``inf`` or > range: nothing in range -> 0) and noise."""
    d = np.asarray(distance, dtype=np.float64)
    hit = d <= SENSOR_RANGE
    return np.where(hit, np.clip(np.where(hit, d, 0.0) + noise, 0.0, SENSOR_RANGE), 0.0)


def organ_axes(organ: Organ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit vectors (body frame) of an organ: outward normal ``n``, across ``a`` and up ``u``, the
    last two turned by the organ's roll about ``n`` (``Organ.axes``); ``(n, a, u)`` is right-handed."""
    n, a, u = organ.axes
    return np.asarray(n, dtype=np.float64), np.asarray(a, dtype=np.float64), np.asarray(u, dtype=np.float64)


def sensor_rays(plan: BodyPlan, layout: ControllerLayout) -> tuple[np.ndarray, np.ndarray]:
    """Body-frame ray origins ``(n_sensors, 3)`` (front of each board) and unit directions."""
    origins, dirs = [], []
    reach = SENSOR_BOARD
    for i in layout.sensors:
        organ = plan.organs[i]
        n = np.asarray(organ.normal, dtype=np.float64)
        origins.append(np.asarray(organ.position) + reach * n)
        dirs.append(n)
    return np.array(origins).reshape(-1, 3), np.array(dirs).reshape(-1, 3)


def footprint(plan: BodyPlan) -> tuple[float, float, float, float]:
    """Body-frame rectangle ``(xmin, xmax, ymin, ymax)`` (metres) holding the chassis, the head and
    every organ envelope at rest."""
    idx = np.argwhere(plan.voxels)
    lo_x, lo_y, hi_x, hi_y = -HEAD_SIZE[0] / 2, -HEAD_SIZE[1] / 2, HEAD_SIZE[0] / 2, HEAD_SIZE[1] / 2
    if idx.size:
        cells = idx[:, :2] - HALF
        c_lo_x, c_lo_y = ((cells.min(axis=0) - 0.5) * VOXEL_SIZE).tolist()  # plain floats: cheap to compare
        c_hi_x, c_hi_y = ((cells.max(axis=0) + 0.5) * VOXEL_SIZE).tolist()
        lo_x, lo_y, hi_x, hi_y = min(lo_x, c_lo_x), min(lo_y, c_lo_y), max(hi_x, c_hi_x), max(hi_y, c_hi_y)
    for organ in plan.organs:  # the four corners of the envelope's rest outline, in plain floats
        spec = ORGAN_SPECS[organ.kind]
        nx, ny = float(organ.normal[0]), float(organ.normal[1])
        side = abs(spec.half_width * math.cos(organ.roll)) + abs(spec.half_height * math.sin(organ.roll))
        px, py = float(organ.position[0]), float(organ.position[1])
        ax, ay = -ny, nx  # across
        fx, fy = px + spec.reach * nx, py + spec.reach * ny
        xs = (px - side * ax, px + side * ax, fx - side * ax, fx + side * ax)
        ys = (py - side * ay, py + side * ay, fy - side * ay, fy + side * ay)
        lo_x, lo_y, hi_x, hi_y = min(lo_x, *xs), min(lo_y, *ys), max(hi_x, *xs), max(hi_y, *ys)
    return float(lo_x), float(hi_x), float(lo_y), float(hi_y)


def as_plan(body: object) -> BodyPlan:
    """The request's body as a :class:`BodyPlan` (a genome is decoded by its body encoding, with today's
    default ``evolution.cppn_sums``; for a genome of a run recorded before it, pass the plan
    ``plan_from_json(text, name, run_config.evolution.cppn_sums)`` decodes instead, as ``verify`` does)."""
    if isinstance(body, BodyPlan):
        return body
    from asyncevo.body.encoding import decode_any  # the decoders are only needed for genome requests

    plan = decode_any(body)
    if not isinstance(plan, BodyPlan):
        raise TypeError(f"decode() returned {type(plan).__name__}, expected a BodyPlan")
    return plan
