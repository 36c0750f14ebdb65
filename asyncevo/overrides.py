"""Command-line style overrides of a config: ``--set key=value`` strings and dicts of dotted keys,
parsed (values are TOML; bare words are strings) and applied to the nested dict a TOML file reads as."""

from __future__ import annotations

import tomllib
from collections.abc import Mapping, Sequence
from typing import Any

from asyncevo.errors import UserError


def parse_set(assignment: str) -> tuple[list[str], Any]:
    """``"task.evaluator=kinematic"`` -> (["task", "evaluator"], "kinematic"); values are TOML values,
    bare words are strings."""
    if "=" not in assignment:
        raise UserError(f"--set {assignment!r}: expected key=value, e.g. --set cluster.cores=32")
    key, raw = assignment.split("=", 1)
    path = key.strip().split(".")  # an empty part (cluster..cores) is refused where every override goes, apply_sets
    if path == [""]:
        raise UserError(f"--set {assignment!r}: empty key")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except RecursionError:
        raise UserError(f"--set {key}=...: the value nests arrays or tables too deeply") from None
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return path, value


def plain(value: Any) -> Any:
    """A numpy scalar (``np.int64(6)``, ``np.float64(0.5)``, ``np.str_``) as the Python value it holds,
    as a TOML file would give it; lists are converted element-wise, anything else is kept."""
    if isinstance(value, list):
        return [plain(v) for v in value]
    if type(value).__module__ == "numpy" and getattr(value, "ndim", None) == 0 and hasattr(value, "item"):
        return value.item()
    return value


def overrides_dict(sets: "Mapping[str, Any] | Sequence[str] | None") -> dict[str, Any]:
    """The one override type: a dict of dotted keys to values (``{"learning.budget": 50}``). A list of
    ``key=value`` strings (what ``--set`` gives; values are TOML, bare words strings) is turned into one."""
    if sets is None:
        return {}
    if isinstance(sets, Mapping):
        pairs = [(str(k), plain(v)) for k, v in sets.items()]
    else:
        pairs = [(".".join(path), value) for path, value in map(parse_set, [sets] if isinstance(sets, str) else sets)]
    out: dict[str, Any] = {}
    for key, value in flat(pairs):
        if key in out:
            raise UserError(f"--set {key}: given twice ({out[key]!r} and {value!r}); give it once")
        out[key] = value
    return out


def flat(pairs: "list[tuple[str, Any]]") -> "list[tuple[str, Any]]":
    """Table values as dotted keys: ``("stop", {"evaluations": 100})`` -> ``("stop.evaluations", 100)``,
    so a table override sets the keys it names and keeps the table's others (replacing the whole
    table would silently drop the scenario's other keys, e.g. its ``stop.robots``). ``{}`` stays a value."""
    out: list[tuple[str, Any]] = []
    for key, value in pairs:
        if isinstance(value, Mapping) and value:
            out.extend(flat([(f"{key}.{k}", plain(v)) for k, v in value.items()]))
        else:
            out.append((key, value))
    return out


# keys that give one fact two ways (N as a count or as a share of P): an override of either replaces the
# other in the config it overrides (a scenario's n_sync does not block a sync_ratio from --set or a grid)
ALTERNATIVE_KEYS = {"evolution.n_sync": "evolution.sync_ratio", "evolution.sync_ratio": "evolution.n_sync"}


def apply_sets(data: dict[str, Any], sets: "Mapping[str, Any] | Sequence[str] | None") -> dict[str, Any]:
    """A copy of ``data`` with each override applied: a dict of dotted keys to values, or a list of
    ``key=value`` strings (see :func:`overrides_dict`). An override of one of :data:`ALTERNATIVE_KEYS`
    drops the other from ``data``; the two in one set of overrides are an error."""
    out = {k: (dict(v) if isinstance(v, dict) else v) for k, v in data.items()}
    given = overrides_dict(sets)
    for key, other in ALTERNATIVE_KEYS.items():
        if key in given and other in given:
            raise UserError(f"--set {key} and {other} both given; they set one thing (N) two ways: give only one")
        if key in given:
            section, name = other.split(".")
            if isinstance(out.get(section), dict):
                out[section].pop(name, None)
    for key, value in given.items():
        path = key.strip().split(".")
        if any(q in key for q in "\"'"):  # TOML's quoted keys are not taken: a quote is a shell-quoting slip
            raise UserError(f"--set {key}: quotes are not part of a key; give the dotted key bare, e.g. cluster.cores=3")
        if "" in path:  # cluster..cores is a typo, not cluster.cores; cluster.=3 is not the table cluster
            raise UserError(f"--set {key!r}: " + ("empty key" if path == [""] else "the key has an empty part; give section.key, e.g. cluster.cores"))
        node = out
        for part in path[:-1]:
            child = node.get(part)
            if child is None:
                child = node[part] = {}
            elif not isinstance(child, dict):
                raise UserError(f"--set {key}={value!r}: {part} is not a table")
            node = child
        node[path[-1]] = value
    return out
