"""``asyncevo show body|robot ...``: pictures a person can look at."""

from __future__ import annotations

import argparse
from pathlib import Path

from asyncevo.errors import UserError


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


def _check_out(path: Path, suffixes: tuple[str, ...]) -> None:
    if path.suffix.lower() not in suffixes:
        raise UserError(f"--out {path}: expected a file ending in {' or '.join(suffixes)}")
    if not path.parent.exists():
        raise UserError(f"--out {path}: directory {path.parent} does not exist")


def run(args: argparse.Namespace) -> int:
    if args.what == "body":
        return _show_body(args)
    raise UserError(f"unknown thing to show: {args.what}")


def _show_body(args: argparse.Namespace) -> int:
    from asyncevo.body import decode, random_genome
    from asyncevo.body.figure import body_figure
    from asyncevo.seeding import SeedTree

    _check_out(args.out, (".html", ".htm"))
    if args.seed < 0:
        raise UserError(f"--seed {args.seed}: a seed must be a non-negative integer")
    rng = SeedTree(args.seed).rng("show", "body")
    genome = random_genome(rng)
    plan = decode(genome)
    tries = 1
    while args.viable and not plan.viable:
        if tries >= 1000:
            raise UserError(f"no viable body in 1000 genomes from seed {args.seed}; try another seed")
        genome = random_genome(rng)
        plan = decode(genome)
        tries += 1
    fig = body_figure(plan, title=f"random body, seed {args.seed}" + (f" (genome {tries})" if tries > 1 else ""))
    fig.write_html(args.out, include_plotlyjs=True, full_html=True)
    counts = ", ".join(f"{plan.count(k)} {k}{'' if plan.count(k) == 1 else 's'}" for k in ("wheel", "sensor", "leg", "caster"))
    print(
        f"{args.out}: {plan.n_voxels} voxels, {counts}, mass {plan.mass:.3f} kg, "
        f"{'viable' if plan.viable else 'not viable'}"
    )
    return 0
