"""The checkpoint of a run: the records of its finished evaluations.

Resuming reads every complete evaluation segment; a segment torn by a crash (a ``.tmp`` left
behind, or a file that is not a readable parquet) or changed afterwards (its bytes fail the sha256
its name carries) is detected and dropped, and the evaluations it held
are simply computed again. The other tables are derived: resume deletes their segments and the engine
writes them again, identically, while it replays.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import polars as pl

from asyncevo.evaluators.protocol import EvalResult
from asyncevo.record.schema import EVALUATIONS, unpack_descriptor
from asyncevo.record.store import SEGMENTS, segment_intact


@dataclass(frozen=True)
class RecordedEvaluation:
    """What the records keep of one finished evaluation (no trajectory: only robots' best are kept)."""

    eval_id: int
    robot_id: int
    seed: int
    result: EvalResult
    duration_s: float  # virtual seconds it held its core


@dataclass
class Checkpoint:
    evaluations: dict[int, RecordedEvaluation] = field(default_factory=dict)
    dropped: list[str] = field(default_factory=list)  # torn segments found and removed
    segments: list[Path] = field(default_factory=list)  # the complete evaluation segments kept


def _read_segment(path: Path) -> pl.DataFrame | None:
    if not segment_intact(path):
        return None  # a changed byte: dropped, its evaluations computed again
    try:
        frame = pl.read_parquet(path)
    except (KeyboardInterrupt, SystemExit):
        raise
    except BaseException:  # noqa: BLE001 -- damaged bytes can make the reader panic (not an Exception)
        return None
    if dict(frame.schema) != EVALUATIONS:
        return None
    return frame


def recorded_from_frame(frame: pl.DataFrame) -> dict[int, RecordedEvaluation]:
    """Recorded evaluations keyed by eval id, from rows of the evaluations schema."""
    out: dict[int, RecordedEvaluation] = {}
    for row in frame.iter_rows(named=True):
        result = EvalResult(
            fitness=row["fitness"],
            descriptor=unpack_descriptor(row["descriptor"]),
            trajectory=None,  # type: ignore[arg-type]
            moved=row["moved"],
            sim_time=row["sim_time"],
            steps=row["steps"],
        )
        out[row["eval_id"]] = RecordedEvaluation(
            row["eval_id"], row["robot_id"], row["seed"], result, row["t_end"] - row["t_start"]
        )
    return out


def load_checkpoint(run_dir: Path) -> Checkpoint:
    """Read (and clean up) the evaluation segments of ``run_dir``."""
    seg_dir = Path(run_dir) / SEGMENTS
    checkpoint = Checkpoint()
    for tmp in sorted(seg_dir.glob("*.tmp")):
        checkpoint.dropped.append(tmp.name)
        tmp.unlink()
    frames = []
    for path in sorted(seg_dir.glob("evaluations-*.parquet")):
        frame = _read_segment(path)
        if frame is None:
            checkpoint.dropped.append(path.name)
            path.unlink()
            continue
        frames.append(frame)
        checkpoint.segments.append(path)
    if frames:
        checkpoint.evaluations = recorded_from_frame(pl.concat(frames))
    return checkpoint
