"""Typed, validated run configuration read from TOML.

A config file has the sections below; every key has a default, unknown keys and bad values are
rejected with a one-line :class:`~asyncevo.errors.UserError` naming the key and what would fix it.
The resolved config (every default filled in) is what a run directory's ``config.toml`` holds.

```toml
seed = 1
name = "my study"
profile = "paper"   # or "reference": a consistent set of the keys below (asyncevo.profiles)
[evolution]   pool_size, n_sync | sync_ratio, removal, objective, novelty_k, novelty_archive, novelty_archive_probability,
              morph_distance, tournament_size, nonviable, warmup, body_encoding, morph_extent
[learning]    the fields of asyncevo.learning.NIPESConfig, plus use_archive
[task]        evaluator (pybullet | kinematic), arena, duration, control_period, stop_if_still_after, ...
[task.pybullet]  the PyBullet evaluator's physics: time_step, solver_iterations
[cluster]     cores, dispatch (fifo | lifo | random | shortest_first: the DISPATCH_ORDERS registry), update_s
[cost]        model (body | sim_time | lognormal | fixed | measured | trace); its settings in [cost.<model>]
[stop]        robots, evaluations, virtual_time (0 = no limit; at least one must be set)
```

A plug-in's table is read only when it is chosen; others' are checked, ignored, never written (:mod:`asyncevo.config_tables`).
"""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path
from collections.abc import Mapping, Sequence
from typing import Any

from asyncevo.config_tables import build_with_plugins, moved_hint, nest_plugins
from asyncevo.costs import CostConfig
from asyncevo.errors import UserError, bom_note
from asyncevo.evolution.config import EvolutionConfig
from asyncevo.evaluators.protocol import TaskSettings
from asyncevo.overrides import apply_sets, overrides_dict, parse_set  # noqa: F401  (the config API names them)
from asyncevo.profiles import DEFAULT_PROFILE, PROFILES, apply_profile
from asyncevo.seeding import INT64_MAX, seed_problem
from asyncevo.settings import MAX_VIRTUAL_S, Plugins, at_least, between, keys, registered, section
from asyncevo.settings import setting as _f  # short: every field below uses it


def _task_settings(self: Any) -> TaskSettings:
    """The evaluators' :class:`~asyncevo.evaluators.protocol.TaskSettings` of this ``[task]`` section."""
    return TaskSettings(**{f.name: getattr(self, f.name) for f in fields(TaskSettings)})


TaskConfig = section(
    "TaskConfig",
    [("evaluator", "str", _f("pybullet", registered("asyncevo.evaluators", "EVALUATORS"), "which evaluator computes fitness (trivial: a synthetic one for testing the engine)"))],
    [TaskSettings],
    namespace={"settings": _task_settings},
    module=__name__,
    doc="The [task] section: the evaluator, then the task settings every evaluator reads; [task.<evaluator>] its own settings.",
    plugins=[Plugins("evaluator", "asyncevo.evaluators", "EVALUATORS")],
)


@dataclass(frozen=True)
class ClusterConfig:
    cores: int = _f(8, between(1, 10**7), "M: virtual cores")
    dispatch: str = _f("fifo", registered("asyncevo.engine.queue", "DISPATCH_ORDERS"), "order in which ready evaluations take free cores")
    update_s: float = _f(0.0, between(0.0, MAX_VIRTUAL_S), "virtual seconds the master spends on one pool update, one update at a time; the update's children start learning after it (0 = instantaneous)")


@dataclass(frozen=True)
class StopConfig:
    robots: int = _f(100, at_least(0), "stop when this many robots entered the parents' pool (0 = no limit)")
    evaluations: int = _f(0, at_least(0), "stop after this many evaluations (0 = no limit)")
    virtual_time: float = _f(0.0, between(0.0, MAX_VIRTUAL_S), "stop at this virtual time in seconds (0 = no limit)")


def _learning_fields() -> dict[str, Any]:
    from asyncevo.learning import NIPESConfig

    return {f.name: f for f in fields(NIPESConfig)}


@dataclass(frozen=True)
class RunConfig:
    seed: int = 0
    name: str = ""
    profile: str = DEFAULT_PROFILE
    evolution: EvolutionConfig = field(default_factory=EvolutionConfig)
    learning: dict[str, Any] = field(default_factory=dict)  # NIPESConfig fields + use_archive
    task: TaskConfig = field(default_factory=TaskConfig)
    cluster: ClusterConfig = field(default_factory=ClusterConfig)
    cost: CostConfig = field(default_factory=CostConfig)
    stop: StopConfig = field(default_factory=StopConfig)

    @property
    def n_sync(self) -> int:
        """The resolved N (ratio already turned into an integer)."""
        return self.evolution.n_sync

    def nipes(self):
        """The learner's config (asyncevo.learning.NIPESConfig)."""
        from asyncevo.learning import NIPESConfig

        return NIPESConfig(**{k: v for k, v in self.learning.items() if k not in LEARNING_EXTRA})

    @property
    def learner(self) -> str:
        """The ``learning.learner`` name (the LEARNERS registry)."""
        return str(self.learning.get("learner", DEFAULT_LEARNER))

    @property
    def use_archive(self) -> bool:
        return bool(self.learning.get("use_archive", True))

    def to_dict(self) -> dict[str, Any]:
        """The resolved config as nested dicts, as ``config.toml`` holds it (each chosen plug-in's
        settings in its own table)."""
        out = dataclasses.asdict(self)
        out["evolution"].pop("sync_ratio")
        for name in SECTIONS:
            nest_plugins(getattr(self, name), out[name])
        return out


SECTIONS = {
    "evolution": EvolutionConfig,
    "task": TaskConfig,
    "cluster": ClusterConfig,
    "cost": CostConfig,
    "stop": StopConfig,
}


_KIND_NAMES = {bool: "true or false", int: "an integer", float: "a number", str: "a string"}


def _type_problem(value: Any, expected: type, finite: bool = True) -> str | None:
    """What is wrong with ``value`` as a value of type ``expected`` (None if nothing): the kind of
    value, an integer past 64 bits, or (``finite``) an infinite or NaN number."""
    if expected is bool:
        ok = isinstance(value, bool)
    elif expected is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
        if ok and abs(value) > INT64_MAX:
            return "is past the 64-bit integer range"
    elif expected is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        if ok and finite and not math.isfinite(value):
            return "must be finite"
    elif expected is str:
        ok = isinstance(value, str)
    else:
        ok = isinstance(value, expected)
    return None if ok else f"must be {_KIND_NAMES.get(expected, getattr(expected, '__name__', str(expected)))}"


def _type_ok(value: Any, expected: type) -> bool:
    return _type_problem(value, expected) is None


_TYPES = {"int": int, "float": float, "str": str, "bool": bool}


def _build_section(name: str, cls: type, data: dict[str, Any]) -> Any:
    known = keys(cls)
    values = {}
    for key, value in data.items():
        if key not in known:
            hint = moved_hint(f"{name}.{key}") or f"; known keys in [{name}]: {', '.join(known) or 'none (this plug-in has no settings)'}"
            raise UserError(f"unknown config key {name}.{key}{hint}")
        f = known[key]
        expected = _TYPES.get(f.type, f.type) if isinstance(f.type, str) else f.type
        problem = _type_problem(value, expected)
        if problem:
            raise UserError(f"config key {name}.{key} = {value!r} {problem}")
        if expected is float:
            value = float(value)
        check = f.metadata.get("check")
        problem = check(value) if check else None
        if problem:
            raise UserError(f"config key {name}.{key} = {value!r} {problem}")
        values[key] = getattr(check, "canonical", lambda v: v)(value)  # a renamed plug-in's old name reads as its new one
    return cls(**values)


DEFAULT_LEARNER = "nipes"
LEARNING_EXTRA = ("learner", "use_archive")  # the [learning] keys besides NIPESConfig's fields
_check_learner = registered("asyncevo.learning.learners", "LEARNERS")


def _build_learning(data: dict[str, Any]) -> dict[str, Any]:
    from asyncevo.learning import NIPESConfig

    known = _learning_fields()
    out: dict[str, Any] = {}
    for key, value in data.items():
        if key == "use_archive":
            if not isinstance(value, bool):
                raise UserError(f"config key learning.use_archive = {value!r} must be true or false")
            continue
        if key == "learner":
            problem = "must be a string" if not isinstance(value, str) else _check_learner(value)
            if problem:
                raise UserError(f"config key learning.learner = {value!r} {problem}")
            data = {**data, "learner": _check_learner.canonical(value)}  # type: ignore[attr-defined]
            continue
        if key not in known:
            raise UserError(
                f"unknown config key learning.{key}; known keys in [learning]: {', '.join([*known, *LEARNING_EXTRA])}"
            )
        default = getattr(NIPESConfig(), key)
        expected = float if default is None or isinstance(default, float) else type(default)
        problem = _type_problem(value, expected, finite=False)  # NIPESConfig says which may be infinite
        if problem:
            raise UserError(f"config key learning.{key} = {value!r} {problem}")
        out[key] = float(value) if expected is float else value
    try:
        resolved = NIPESConfig(**out)
    except (ValueError, TypeError) as exc:
        raise UserError(f"config [learning]: {exc}") from None
    full = dataclasses.asdict(resolved)
    if data.get("learner", DEFAULT_LEARNER) != DEFAULT_LEARNER:  # written only when chosen: old config.toml stay as they were
        full["learner"] = data["learner"]
    full["use_archive"] = data.get("use_archive", True)
    return full


MAX_NAME = 255  # characters: the longest file name most file systems allow, as a run's name may become one


def config_from_dict(data: dict[str, Any]) -> RunConfig:
    """Validate a nested dict (as read from TOML) into a :class:`RunConfig`; raises UserError."""
    top_known = {"seed", "name", "profile", "learning", *SECTIONS}
    for key in data:
        if key not in top_known:
            raise UserError(f"unknown config key {key}; known top-level keys: {', '.join(sorted(top_known))}")
    profile = data.get("profile", DEFAULT_PROFILE)
    if profile not in PROFILES:
        raise UserError(f"config key profile = {profile!r} must be one of {', '.join(PROFILES)}")
    data = apply_profile(data, profile)
    for key in ("learning", *SECTIONS):
        if key in data and not isinstance(data[key], dict):
            raise UserError(f"config key {key} must be a [{key}] table")
    seed = data.get("seed", 0)
    if (problem := seed_problem(seed)) is not None:
        raise UserError(f"config key seed = {seed!r}: {problem}")
    name = data.get("name", "")
    if not isinstance(name, str):
        raise UserError(f"config key name = {name!r} must be a string")
    if any(_is_control(ch) for ch in name) or len(name) > MAX_NAME:
        raise UserError(f"config key name = {name[:40]!r}: a name is one line of at most {MAX_NAME} printable characters")
    sections = {k: build_with_plugins(k, cls, data.get(k, {}), _build_section) for k, cls in SECTIONS.items()}
    evo_data = data.get("evolution", {})
    evo: EvolutionConfig = sections["evolution"]
    if "sync_ratio" in evo_data:
        if "n_sync" in evo_data:
            raise UserError("config keys evolution.n_sync and evolution.sync_ratio both set; give only one")
        if not 0.0 <= evo.sync_ratio <= 1.0:
            raise UserError(f"config key evolution.sync_ratio = {evo.sync_ratio} must be between 0 and 1")
        evo = dataclasses.replace(evo, n_sync=max(1, int(evo.pool_size * evo.sync_ratio)), sync_ratio=-1.0)
    if evo.n_sync > evo.pool_size:
        raise UserError(
            f"config key evolution.n_sync = {evo.n_sync} must be <= evolution.pool_size = {evo.pool_size} (N is at most P)"
        )
    if evo.update_sequence == "reference" and evo.warmup != "fill":
        raise UserError("config key evolution.update_sequence = 'reference' needs evolution.warmup = 'fill' (the reference's start-up)")
    sections["evolution"] = evo
    task = sections["task"]
    if task.control_period > task.duration:
        raise UserError(f"config key task.control_period = {task.control_period} must be <= task.duration = {task.duration}")
    stop: StopConfig = sections["stop"]
    if stop.robots == 0 and stop.evaluations == 0 and stop.virtual_time == 0:
        raise UserError("config [stop] sets no limit; set stop.robots, stop.evaluations or stop.virtual_time")
    learning = _build_learning(data.get("learning", {}))
    return RunConfig(seed=seed, name=name, profile=profile, learning=learning, **sections)


def read_toml(path: Path) -> dict[str, Any]:
    """Read a TOML file; a missing or malformed file is a UserError naming it."""
    path = Path(path)
    if not path.exists():
        raise UserError(f"config file {path} does not exist")
    if path.is_dir():
        raise UserError(f"config file {path} is a directory; give a .toml file")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise UserError(f"config file {path} is not a text file") from None
    return parse_toml(text, path)


# the config keys that name a file the run reads (record.inputs hashes them into the manifest)
INPUT_FILE_KEYS = ("task.arena", "cost.trace.path")


def read_scenario(path: Path) -> dict[str, Any]:
    """A scenario TOML (:func:`read_toml`) whose relative input files (:data:`INPUT_FILE_KEYS`) are found
    next to it, as a sweep's ``base`` is: such a path becomes absolute where the file is there, so the
    scenario runs, resumes and verifies from any directory; one not there is left to the current directory."""
    path = Path(path)
    return scenario_from(read_toml(path), f"config file {path}", path.parent)


def scenario_from(data: dict[str, Any], what: str, folder: Path, empty_ok: bool = False) -> dict[str, Any]:
    """:func:`read_scenario`'s rules for a scenario's settings ``data`` read from ``what`` (a file, or a
    sweep file's ``[base]`` table, where ``empty_ok``: every default, said by the table itself): refused
    when empty; relative input files found in ``folder``."""
    if not data and not empty_ok:  # every default from no setting at all: a truncated or wrong file, not a study
        raise UserError(f"{what} holds no settings (empty, or truncated?); give at least one, "
                        "e.g. [stop] robots = 100, or start from scenarios/quickstart.toml")
    from asyncevo.task.arena import known_arenas

    for key in INPUT_FILE_KEYS:
        *tables, name = key.split(".")
        node: Any = data
        for table in tables:
            node = node.get(table) if isinstance(node, dict) else None
        value = node.get(name) if isinstance(node, dict) else None
        if not isinstance(value, str) or not value or Path(value).is_absolute() or value in known_arenas():
            continue
        beside = folder / value
        if beside.is_file():
            node[name] = str(beside.resolve())
    return data


def parse_toml(text: str, path: Path) -> dict[str, Any]:
    """The TOML ``text`` read from ``path``; malformed TOML is a UserError naming the file."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:  # the one text editors make unseen: a BOM (TOML has none)
        raise UserError(f"config file {path} is not valid TOML: {exc}" + bom_note(text)) from None
    except RecursionError:
        raise UserError(f"config file {path} nests tables or arrays too deeply to be a config") from None


def load_config(path: str | Path, sets: "Mapping[str, Any] | Sequence[str] | None" = None, seed: int | None = None) -> RunConfig:
    """Read, override (``sets``: ``{"cluster.cores": 32}`` or ``--set`` strings; ``seed``) and validate a run config."""
    data = apply_sets(read_scenario(Path(path)), sets)
    if seed is not None:
        data["seed"] = seed
    return config_from_dict(data)


_TOML_ESCAPES = {"\\": "\\\\", '"': '\\"', "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"}


def _is_control(ch: str) -> bool:
    """A character TOML forbids unescaped in a basic string (C0 controls and DEL)."""
    return ord(ch) < 0x20 or ord(ch) == 0x7F


_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def toml_value(v: Any) -> str:
    """One TOML value; strings escaped so that any text (newlines, NUL, quotes) reads back the same."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, str):
        return '"' + "".join(_TOML_ESCAPES.get(ch) or (f"\\u{ord(ch):04x}" if _is_control(ch) else ch) for ch in v) + '"'
    if isinstance(v, (list, tuple, range)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):  # an inline table
        return "{" + ", ".join(f"{toml_key(str(k))} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def toml_key(key: str) -> str:
    """A TOML key: bare where TOML allows it (a config's keys), else quoted (a dotted override key stays one key)."""
    return key if _BARE_KEY.fullmatch(key) else toml_value(key)


def to_toml(data: dict[str, Any]) -> str:
    """A TOML text for a dict of scalars and tables (what configs are: sections, and plug-in tables
    within them, each table after its parent's keys); None values (TOML has no null) are left out, so
    they read back as their defaults."""
    return "\n".join(toml_pairs(data) + toml_tables(data, "")) + "\n"


def toml_pairs(data: dict[str, Any]) -> list[str]:
    """The ``key = value`` lines of ``data``'s values that are not tables (None left out: TOML has no null)."""
    return [f"{toml_key(k)} = {toml_value(v)}" for k, v in data.items() if not isinstance(v, dict) and v is not None]


def toml_tables(data: dict[str, Any], prefix: str) -> list[str]:
    """The TOML lines of ``data``'s tables (each after a blank line, its keys, then its own tables), under
    the dotted table name ``prefix`` (``""`` at the top, else ending in a dot)."""
    lines = []
    for k, v in data.items():
        if isinstance(v, dict):
            lines.append(f"\n[{prefix}{toml_key(k)}]")
            lines.extend(toml_pairs(v))
            lines.extend(toml_tables(v, f"{prefix}{toml_key(k)}."))
    return lines
