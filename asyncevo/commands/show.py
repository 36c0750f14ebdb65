"""``asyncevo show body|robot ...``: pictures a person can look at."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from asyncevo.errors import UserError
from asyncevo.seeding import seed_problem


def add_arguments(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="what", metavar="WHAT", required=True)
    body = sub.add_parser("body", help="interactive 3D picture (HTML) of a decoded random body")
    body.add_argument("--seed", type=int, default=0, help="seed of the random genome (default 0)")
    body.add_argument("--out", type=Path, required=True, metavar="FILE.html", help="HTML file to write")
    body.add_argument(
        "--viable",
        action="store_true",
        help="draw genomes from the seed until one decodes into a viable body",
    )
    body.add_argument("--encoding", default="asyncevo", metavar="NAME",
                      help="body encoding of the random genome (evolution.body_encoding; default asyncevo)")
    robot = sub.add_parser(
        "robot",
        help="PNG of a random viable robot with a random controller in the arena, and its trajectory",
        description="Evaluate a random viable body with a random controller (both from --seed) in PyBullet "
        "and render the robot at its final pose, the tiles it visited and its trajectory with PyBullet's "
        "own renderer (DIRECT mode). --gui also runs the evaluation again, live, in a window.",
    )
    robot.add_argument("--seed", type=int, default=0, help="seed of the random body and controller (default 0)")
    robot.add_argument("--out", type=Path, required=True, metavar="FILE.png", help="PNG file to write")
    robot.add_argument("--arena", default="side_obstacles", help="arena name or TOML path (default side_obstacles)")
    robot.add_argument("--size", type=int, default=800, metavar="PX", help="image width and height in pixels (default 800)")
    robot.add_argument("--gui", action="store_true", help="also run the evaluation again, live, in a PyBullet window (needs a display)")
    robot.add_argument("--moving", action="store_true",
                       help="draw robots from the seed until one moves (many random robots stand still)")
    robot.add_argument("--run", type=Path, metavar="RUN_DIR",
                       help="show a recorded robot of this finished run (with --robot) instead of a random one; "
                       "it is re-evaluated in PyBullet with --seed for the sensor noise")
    robot.add_argument("--robot", type=int, metavar="ID", help="robot_id in RUN_DIR/robots.parquet (its best controller)")


def _check_out(path: Path, suffixes: tuple[str, ...]) -> None:
    if path.suffix.lower() not in suffixes:
        raise UserError(f"--out {path}: expected a file ending in {' or '.join(suffixes)}")
    if not path.parent.exists():
        raise UserError(f"--out {path}: directory {path.parent} does not exist")
    from asyncevo.record.rundir import check_file_beside_records
    from asyncevo.report.build import check_not_anothers

    check_file_beside_records(path)  # not among a run's records,
    check_not_anothers(path)  # nor over a run's or a sweep's own files


def run(args: argparse.Namespace) -> int:
    if args.what == "body":
        return _show_body(args)
    if args.what == "robot":
        return _show_robot(args)
    raise UserError(f"unknown thing to show: {args.what}")


def _show_body(args: argparse.Namespace) -> int:
    from asyncevo.body.encoding import BODY_ENCODINGS, encoding
    from asyncevo.body.figure import body_figure
    from asyncevo.seeding import SeedTree

    _check_out(args.out, (".html", ".htm"))
    if (problem := seed_problem(args.seed)) is not None:
        raise UserError(f"--seed {args.seed}: {problem}")
    if args.encoding not in BODY_ENCODINGS:
        raise UserError(f"--encoding {args.encoding}: choose from {', '.join(BODY_ENCODINGS)}")
    enc = encoding(args.encoding)
    rng = SeedTree(args.seed).rng("show", "body")
    if args.viable:
        genome, plan, tries = _random_viable(rng, args.seed, enc=enc)
    else:
        genome, tries = enc.random(rng), 1
        plan = enc.decode(genome)
    fig = body_figure(plan, title=f"random body, seed {args.seed}" + (f" (genome {tries})" if tries > 1 else ""))
    fig.write_html(args.out, include_plotlyjs=True, full_html=True)
    counts = ", ".join(f"{plan.count(k)} {k}{'' if plan.count(k) == 1 else 's'}" for k in ("wheel", "sensor", "leg", "caster"))
    print(
        f"{args.out}: {plan.n_voxels} voxels, {counts}, mass {plan.mass:.3f} kg, "
        f"{'viable' if plan.viable else 'not viable'}"
    )
    return 0


def _random_viable(rng: Any, seed: int, max_tries: int = 1000, enc: Any = None) -> tuple[Any, Any, int]:
    """A random viable body from ``rng`` (genome, plan, tries) of ``enc`` (default asyncevo's), or a
    UserError naming the seed."""
    from asyncevo.body.encoding import NoViableBody, encoding, random_viable_with

    try:
        return random_viable_with(enc or encoding("asyncevo"), rng, max_tries)
    except NoViableBody:
        raise UserError(f"no viable body in {max_tries} genomes from seed {seed}; try another seed") from None


def _show_robot(args: argparse.Namespace) -> int:
    import os
    import sys

    from asyncevo.task.arena import load_arena

    _check_out(args.out, (".png",))
    if (problem := seed_problem(args.seed)) is not None:
        raise UserError(f"--seed {args.seed}: {problem}")
    if not 64 <= args.size <= 4096:
        raise UserError(f"--size {args.size}: choose between 64 and 4096 pixels")
    try:
        load_arena(args.arena)
    except ValueError as exc:
        raise UserError(f"--arena: {exc}") from exc
    if args.gui and sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise UserError("--gui needs a display, and DISPLAY is not set here; drop --gui to write the PNG only")
    if (args.run is None) != (args.robot is None):
        raise UserError("--run and --robot go together: --run RUN_DIR --robot ID")
    recorded = _recorded_robot(args.run, args.robot) if args.run is not None else None
    # PyBullet only now: importing it prints a banner, which must not come before a one-line error above
    from asyncevo.evaluators.pybullet.render import gui_rerun, robot_picture, write_png
    from asyncevo.evaluators.pybullet_settings import PhysicsSettings

    physics = PhysicsSettings()
    if recorded is not None:
        plan, params, task, caption, physics = recorded
        img, res = robot_picture(plan, params, args.seed, task, size=args.size, caption=caption, physics=physics)
        counts = ", ".join(f"{plan.count(k)} {k}s" for k in ("wheel", "sensor", "leg", "caster"))
    else:
        plan, params, task, img, res, counts = _random_robot(args)
    write_png(args.out, img)
    state = "moved" if res.moved else f"did not move (stopped after {res.sim_time:.0f} s)"
    print(f"{args.out}: {counts}; fitness {res.fitness:.3f} ({int(res.descriptor.sum())} tiles), {state}")
    if args.gui:
        import pybullet as p

        try:
            gui_rerun(plan, params, args.seed, task, physics)
        except (RuntimeError, p.error) as exc:
            raise UserError(f"--gui: {exc}; the PNG was written") from exc
    return 0


def _random_robot(args: argparse.Namespace) -> tuple[Any, Any, Any, Any, Any, str]:
    """(plan, params, task, image, result, organ counts) of the first random robot (that moves, with --moving)."""
    from asyncevo.control.elman import n_params
    from asyncevo.evaluators.protocol import TaskSettings
    from asyncevo.evaluators.pybullet.render import robot_picture
    from asyncevo.seeding import SeedTree

    rng = SeedTree(args.seed).rng("show", "robot")
    task = TaskSettings(arena=args.arena)
    for attempt in range(1, 51):
        _, plan, _ = _random_viable(rng, args.seed)
        params = rng.uniform(-1.0, 1.0, n_params(*plan.controller_shape))
        counts = ", ".join(f"{plan.count(k)} {k}s" for k in ("wheel", "sensor", "leg", "caster"))
        caption = f"seed {args.seed}" + (f" (robot {attempt})" if attempt > 1 else "") + f": {counts}"
        img, res = robot_picture(plan, params, args.seed, task, size=args.size, caption=caption)
        if res.moved or not args.moving:
            return plan, params, task, img, res, counts
    raise UserError(f"--moving: none of 50 random robots from seed {args.seed} moved; try another seed")


def _recorded_robot(run: Path, robot_id: int) -> tuple[Any, Any, Any, str, Any]:
    """(plan, best controller parameters, the run's task settings, caption, the run's PyBullet physics
    settings: its [task.pybullet], or the defaults for a run of another evaluator) of a recorded robot."""
    from asyncevo.evaluators.pybullet_settings import PhysicsSettings

    import numpy as np

    from asyncevo.record.rundir import RunDir

    recorded = RunDir(run)
    row = recorded.robot(robot_id, "--robot")
    if row.get("best_params") is None:
        raise UserError(f"--robot {robot_id}: it has no learned controller recorded (it never finished an evaluation)")
    task = recorded.config.task.settings()
    plan = recorded.body(robot_id, "--robot")
    fit = row.get("fitness")
    caption = f"run {run.name} robot {robot_id}" + ("" if fit is None else f": recorded fitness {fit:.3f}")
    physics = recorded.config.task.evaluator_settings
    physics = physics if isinstance(physics, PhysicsSettings) else PhysicsSettings()
    return plan, np.asarray(row["best_params"], dtype=np.float64), task, caption, physics
