"""Issue 20's hostile cases as one table, run in real processes against any checkout of asyncevo.

Each case is an argv (``{ws}`` is the workspace, prepared by :func:`workspace`), the exit code and
the one-line message it should end with. :func:`verdict` runs a case with ``python -m asyncevo`` (on
the ``PYTHONPATH`` given, so the same table measures an older commit) and classifies what happened:
``handled`` or one of the ways of mishandling it (``traceback``, ``silent success``, ``hang``,
``left behind``, ``run changed``, ``wrong message``, ``wrong result``). Scenario cases (a second writer,
signals, damaged records) are functions with the same verdicts. Used by ``tests/test_hostile_inputs.py``
(every case must be handled) and ``analysis/hostile_cases.py`` (counts by verdict for two commits).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Callable

from asyncevo.evaluators.faults import WAIT_LIMIT_S
from engine_helpers import trivial_toml

TIMEOUT_S = 90.0  # a case's own command still going after this is a hang (the runs here take seconds)
BOUND_S = 300.0  # a bound against a hung step that is not what a case judges (a held run reaching its hold
# point, a rerun or resume that must complete, a held run finishing once released): on a busy machine such
# a step takes a multiple of its usual seconds, and it is judged by its result, never by its time
STOP_BOUND_S = 0.8 * WAIT_LIMIT_S  # a held run or sweep still going this long after its signal went on after it
# (its held evaluation waits WAIT_LIMIT_S for a release that never comes): a "hang", told apart from a
# clean stop however busy the machine is
HOLD_AT = 30  # the evaluation a held run waits at (the fault injector's wait fault)
TABLES = ("evaluations", "robots", "pool", "trajectories", "unfinished")
RUN = ["run", "{ws}/good.toml", "--quiet", "--no-report", "--executor", "inline"]
NEW = ["--out", "{ws}/new"]


@dataclass
class Case:
    name: str
    argv: list = field(default_factory=list)  # str or bytes items; bytes are passed as raw bytes
    message: str = ""  # a fragment of the one stderr line
    code: int = 2
    env: dict = field(default_factory=dict)
    scenario: Callable | None = None  # (ws, cli) -> verdict, instead of argv


def _sets(*sets: str) -> list:
    return [*RUN, *NEW, *[x for s in sets for x in ("--set", s)]]


def _arena(body: str) -> str:
    return 'name = "x"\n[start]\nx = 0.6\ny = -0.6\n' + body


ARENAS = {
    "tiles6": _arena("").replace('name = "x"\n', 'name = "x"\ntiles = 6\n'),
    "tiles15": _arena("").replace('name = "x"\n', 'name = "x"\ntiles = 1.5\n'),
    "tiles_huge": _arena("").replace('name = "x"\n', 'name = "x"\ntiles = 100000\n'),
    "size_inf": _arena("").replace('name = "x"\n', 'name = "x"\nsize = inf\n'),
    "three_coords": _arena("[[obstacles]]\nx = [-0.5, 0.0, 0.3]\ny = [0.0, 0.5]\nheight = 0.1\n"),
    "many": _arena("[[obstacles]]\nx = [-0.9, -0.8]\ny = [0.8, 0.9]\nheight = 0.1\n" * 100_000),
}


CASES: list[Case] = [
    # names and paths (issue 20 item 2 and 5)
    Case("name with a newline", _sets('name="a\\nb"'), "a name is one line"),
    Case("name with a NUL", _sets('name="a\\u0000b"'), "a name is one line"),
    Case("out not valid UTF-8", [*RUN, "--out", b"{ws}/bad\xff"], "is not valid UTF-8"),
    Case("out with a newline", [*RUN, "--out", "{ws}/a\nb"], "holds control characters"),
    Case("out at the filesystem root", [*RUN, "--out", "/"], "is a filesystem root"),
    Case("out inside a run's segments", [*RUN, "--out", "{ws}/existing/segments/x"], "is inside the run directory"),
    Case("out inside a run", [*RUN, "--out", "{ws}/existing/x"], "is inside the run directory"),
    Case("sweep out inside a run", ["sweep", "{ws}/sweep_ok.toml", "--out", "{ws}/existing/sw"], "is inside the run directory"),
    Case("sweep variant escaping --out", ["sweep", "{ws}/sweep_escape.toml", "--out", "{ws}/sw"], "must be a plain name"),
    # arena files, checked fully
    Case("arena with 6 tiles", _sets("task.arena={ws}/tiles6.toml"), "tiles = 6; the evaluators and records support tiles = 8"),
    Case("arena with 1.5 tiles", _sets("task.arena={ws}/tiles15.toml"), "tiles = 1.5"),
    Case("arena with 100000 tiles", _sets("task.arena={ws}/tiles_huge.toml"), "tiles = 100000"),
    Case("arena of infinite size", _sets("task.arena={ws}/size_inf.toml"), "size = inf must be finite"),
    Case("obstacle with three coordinates", _sets("task.arena={ws}/three_coords.toml"), "must be exactly two numbers"),
    Case("arena of 100000 obstacles", _sets("task.arena={ws}/many.toml"), "100000 obstacles; an arena of 8 x 8 tiles holds at most 64"),
    # sizes that cannot fit in memory
    Case("pool of a million", _sets("evolution.pool_size=1000000", "stop.robots=1000000"), "at most pool_size ="),
    Case("population of a million", _sets("learning.pop_size=1000000", "learning.pop_max=1000000"), "learning.pop_max = 1000000 candidates"),
    Case("a million workers", [*RUN, *NEW, "--executor", "process", "--workers", "1000000"], "--workers 1000000: each worker process needs"),
    Case("deeply nested config", ["run", "{ws}/nested.toml", *NEW], "nests tables or arrays too deeply"),
    Case("deeply nested --set", [*RUN, *NEW, "--set", "task.evaluator=" + "[" * 5000 + "]" * 5000], "nests arrays or tables too deeply"),
    Case("deeply nested arena", _sets("task.arena={ws}/nested.toml"), "nests tables or arrays too deeply"),
]


def _scenario(fn: Callable) -> Callable:
    CASES.append(Case(fn.__name__.replace("_", " "), scenario=fn))
    return fn


# -- running ------------------------------------------------------------------------------------
def _argv(argv: list, ws: Path) -> list:
    return [a.replace(b"{ws}", os.fsencode(ws)) if isinstance(a, bytes) else a.format(ws=ws) for a in argv]


def runner(pythonpath: str | None) -> Callable:
    """``cli(argv, env=None, **popen)``: ``python -m asyncevo ARGV`` with this PYTHONPATH."""
    def cli(argv: list, env: dict | None = None, popen: bool = False, bound: float = TIMEOUT_S, **kw):
        full = dict(os.environ, **(env or {}))
        if pythonpath:
            full["PYTHONPATH"] = pythonpath
        cmd = [sys.executable, "-m", "asyncevo", *argv]
        kw.setdefault("cwd", "/tmp")  # not a checkout: ``-m`` puts the cwd before PYTHONPATH
        proc = subprocess.Popen(cmd, env=full, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True, **kw)
        if popen:
            return proc
        try:
            out, err = proc.communicate(timeout=bound)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)  # the whole group: an older commit's orphaned workers too
            proc.communicate()
            raise
        return subprocess.CompletedProcess(cmd, proc.returncode, out, err)
    cli.env = dict(os.environ, **({"PYTHONPATH": pythonpath} if pythonpath else {}))  # type: ignore[attr-defined]
    cli.pythonpath = pythonpath  # type: ignore[attr-defined]
    return cli


def _tree(root: Path) -> dict[str, str]:
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(root.rglob("*")) if p.is_file()}


def _listing(ws: Path) -> set[Path]:
    """Every path under the workspace, and at the filesystem root (where ``--out /`` put its lock and an
escaping sweep variant its run)."""
    return set(ws.rglob("*")) | set(Path("/").iterdir())


WARNING = re.compile(r"^asyncevo \w+: warning: ")  # a design warning (asyncevo/design.py): advice, not an error


def _errors(err: str) -> list[str]:
    """The stderr lines that are not design warnings."""
    return [line for line in err.strip().splitlines() if not WARNING.match(line)]


def _judge(proc_code: int, err: str, code: int, message: str) -> str:
    if "Traceback" in err:
        return "traceback"
    if proc_code == 0 and code != 0:
        return "silent success"
    lines = _errors(err)
    if proc_code != code or len(lines) != 1 or message not in lines[0]:
        return "wrong message"
    return "handled"


def verdict(case: Case, ws: Path, pythonpath: str | None = None) -> tuple[str, str]:
    """(verdict, detail) of one case."""
    cli = runner(pythonpath)
    if case.scenario is not None:
        try:
            return case.scenario(ws, cli)
        except subprocess.TimeoutExpired as exc:  # which step hung, for the test's message
            return "hang", f"{_step(exc.cmd)} still going after {exc.timeout:g} s"
    before, existing = _listing(ws), _tree(ws / "existing")
    try:
        proc = cli(_argv(case.argv, ws), env=case.env, cwd=ws)
    except subprocess.TimeoutExpired:
        _cleanup(ws, before)
        return "hang", f"still going after {TIMEOUT_S:g} s"
    err = proc.stderr.decode("utf-8", "replace")
    result = _judge(proc.returncode, err, case.code, case.message)
    left = [str(p) for p in _listing(ws) - before]
    _cleanup(ws, before)
    if result in ("handled", "wrong message") and left:
        result = "left behind"
    if result == "handled" and _tree(ws / "existing") != existing:
        result = "run changed"
    return result, (err.strip().splitlines() or [""])[-1][:200] + (f" left: {sorted(left)[:3]}" if left else "")


def _step(cmd: "list | str") -> str:
    """The asyncevo command and its first argument out of a command line (a shell's line as it is)."""
    return cmd if isinstance(cmd, str) else " ".join(os.fsdecode(a) for a in cmd[3:5])


def _cleanup(ws: Path, before: set[Path]) -> None:
    for path in sorted(_listing(ws) - before, key=lambda p: len(str(p)), reverse=True):
        if path.parent == Path("/") and not (path.name.startswith(".") or "__s" in path.name):
            continue  # at the root, only what a case makes (a lock, a sweep point escaping --out)
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)


# -- the workspace --------------------------------------------------------------------------------
def workspace(ws: Path, pythonpath: str | None = None) -> Path:
    cli = runner(pythonpath)
    good = trivial_toml(14)
    (ws / "good.toml").write_text(good)
    for name, body in ARENAS.items():
        (ws / f"{name}.toml").write_text(body)
    (ws / "nested.toml").write_text("a = " + "[" * 5000 + "]" * 5000 + "\n")
    (ws / "sweep_ok.toml").write_text('base = "good.toml"\nreplicates = 2\n')
    (ws / "sweep_escape.toml").write_text('base = "good.toml"\n[variants."../../../x"]\n"cluster.cores" = 2\n')
    _reference_run(cli, ws / "good.toml", ws / "existing")
    return ws


def _reference_run(cli: Callable, config: Path, out: Path, *options: str) -> None:
    """A complete run of ``config`` into ``out`` to compare against (``options``: ``--seed``, ``--flush-rows``).
    On this checkout (no PYTHONPATH given) it runs in this process: a run's records do not depend on how
    it is started (tests/test_executors.py), and a case judges its own command, not this run. On another
    checkout, that checkout's ``asyncevo run`` makes it, in that checkout's record format."""
    if cli.pythonpath:
        proc = cli(["run", str(config), "--out", str(out), "--quiet", "--no-report", "--executor", "inline", *options], bound=BOUND_S)
        assert proc.returncode == 0, proc.stderr
        return
    from asyncevo.config import load_config
    from asyncevo.record.store import FLUSH_ROWS
    from asyncevo.runner import run

    given = dict(zip(options[::2], options[1::2]))
    seed = int(given["--seed"]) if "--seed" in given else None
    run(load_config(config, seed=seed), out, executor="inline", flush_rows=int(given.get("--flush-rows", FLUSH_ROWS)))


def _complete_copy(ws: Path, name: str) -> Path:
    out = ws / name
    shutil.rmtree(out, ignore_errors=True)
    shutil.copytree(ws / "existing", out)
    return out


def _same_tables(a: Path, b: Path) -> bool:
    import polars as pl

    try:
        return all(pl.read_parquet(a / f"{t}.parquet").equals(pl.read_parquet(b / f"{t}.parquet")) for t in TABLES)
    except Exception:
        return False


def _held(ws: Path, cli: Callable, argv: list, tag: str):
    faults = ws / f"faults-{tag}"
    shutil.rmtree(faults, ignore_errors=True)
    faults.mkdir()
    proc = cli(argv, env={"ASYNCEVO_INJECT_FAULTS": f"{HOLD_AT}:wait", "ASYNCEVO_FAULT_DIR": str(faults)}, popen=True)
    deadline = time.monotonic() + BOUND_S
    while not (faults / f"waiting-{HOLD_AT}").exists():
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            raise RuntimeError(f"the held run never reached its wait point: {proc.communicate()[1][-300:]!r}")
        time.sleep(0.05)
    return proc, faults


def _group_alive(pgid: int) -> bool:
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            text = stat.read_text()
        except OSError:
            continue
        fields = text[text.rindex(")") + 2:].split()
        if int(fields[2]) == pgid and fields[0] != "Z":
            return True
    return False


def _second_writer(ws: Path, cli: Callable, tag: str, prepare: Callable[[Path], Path]) -> tuple[str, str]:
    out = ws / f"held-{tag}"
    shutil.rmtree(out, ignore_errors=True)
    first, faults = _held(ws, cli, [*_argv(RUN, ws), "--out", str(out)], tag)
    try:
        target = prepare(out)
        second = cli(["resume", str(target), "--quiet", "--executor", "inline"], env={"ASYNCEVO_FAULT_DIR": str(faults)})
    finally:
        (faults / "release").touch()
        first.communicate(timeout=BOUND_S)
    err = second.stderr.decode()
    if second.returncode == 0:
        return "silent success", "a second writer got in"
    return _judge(second.returncode, err, 2, "is being written by process"), err.strip()[-200:]


@_scenario
def second_writer_through_a_symlink(ws: Path, cli: Callable) -> tuple[str, str]:
    def link(out: Path) -> Path:
        (ws / "link").unlink(missing_ok=True)
        (ws / "link").symlink_to(out)
        return ws / "link"
    return _second_writer(ws, cli, "symlink", link)


@_scenario
def second_writer_after_the_lock_file_is_deleted(ws: Path, cli: Callable) -> tuple[str, str]:
    def delete(out: Path) -> Path:
        for stray in out.parent.glob(f".{out.name}*"):
            stray.unlink()
        return out
    return _second_writer(ws, cli, "deleted", delete)


def _signalled_run(ws: Path, cli: Callable, signum: int, executor: str) -> tuple[str, str]:
    tag = f"{executor}-{signum}"
    out = ws / f"sig-{tag}"
    shutil.rmtree(out, ignore_errors=True)
    proc, _ = _held(ws, cli, [*_argv(RUN[:-1], ws), executor, "--workers", "2", "--flush-rows", "5", "--out", str(out)], tag)
    os.killpg(proc.pid, signum) if signum == signal.SIGINT else proc.send_signal(signum)
    try:
        _, err = proc.communicate(timeout=STOP_BOUND_S)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        return "hang", f"the run went on after the signal (still going after {STOP_BOUND_S:g} s)"
    result = _judge(proc.returncode, err.decode(), 128 + signum, "interrupted")
    if result != "handled":
        return result, err.decode().strip()[-200:]
    if _group_alive(proc.pid):
        return "left behind", "a worker process outlived the run"
    status = json.loads((out / "manifest.json").read_text()).get("status")
    if status != "interrupted":
        return "wrong result", f"manifest status {status!r}"
    resumed = cli(["resume", str(out), "--quiet", "--executor", "inline"], bound=BOUND_S)
    ref = ws / "existing"
    return ("handled", "") if resumed.returncode == 0 and _same_tables(out, ref) else ("wrong result", "resume differs")


@_scenario
def sigint_on_a_run_with_the_process_executor(ws: Path, cli: Callable) -> tuple[str, str]:
    return _signalled_run(ws, cli, signal.SIGINT, "process")


@_scenario
def sigterm_on_a_run_with_the_process_executor(ws: Path, cli: Callable) -> tuple[str, str]:
    return _signalled_run(ws, cli, signal.SIGTERM, "process")


def _signalled_sweep(ws: Path, cli: Callable, signum: int) -> tuple[str, str]:
    out = ws / f"sweep-{signum}"
    shutil.rmtree(out, ignore_errors=True)
    (ws / "sweep3.toml").write_text('base = "good.toml"\nreplicates = 3\n')
    proc, _ = _held(ws, cli, ["sweep", str(ws / "sweep3.toml"), "--out", str(out), "--jobs", "2"], f"sweep{signum}")
    os.killpg(proc.pid, signum) if signum == signal.SIGINT else proc.send_signal(signum)
    try:
        _, err = proc.communicate(timeout=STOP_BOUND_S)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        return "hang", f"the sweep went on after the signal (still going after {STOP_BOUND_S:g} s)"
    result = _judge(proc.returncode, err.decode(), 128 + signum, "interrupted")
    alive = _group_alive(proc.pid)
    if alive:
        os.killpg(proc.pid, signal.SIGKILL)
        return "left behind", "a sweep worker outlived the sweep"
    if result != "handled":
        return result, err.decode().strip()[-200:]
    if (out / "s3").exists():
        return "wrong result", "a queued point was started"
    again = cli(["sweep", str(ws / "sweep3.toml"), "--out", str(out), "--jobs", "2"], bound=BOUND_S)  # three points to finish
    return ("handled", "") if again.returncode == 0 else ("wrong result", again.stderr.decode().strip()[-200:])


@_scenario
def sigint_on_a_sweep_with_two_jobs(ws: Path, cli: Callable) -> tuple[str, str]:
    return _signalled_sweep(ws, cli, signal.SIGINT)


@_scenario
def sigterm_on_a_sweep_with_two_jobs(ws: Path, cli: Callable) -> tuple[str, str]:
    return _signalled_sweep(ws, cli, signal.SIGTERM)


@_scenario
def two_sweeps_into_one_out(ws: Path, cli: Callable) -> tuple[str, str]:
    out = ws / "sweep-two"
    shutil.rmtree(out, ignore_errors=True)
    proc, faults = _held(ws, cli, ["sweep", str(ws / "sweep_ok.toml"), "--out", str(out), "--jobs", "2"], "two")
    try:
        second = cli(["sweep", str(ws / "sweep_ok.toml"), "--out", str(out), "--jobs", "2"])
    finally:
        (faults / "release").touch()
        proc.communicate(timeout=BOUND_S)
    return _judge(second.returncode, second.stderr.decode(), 2, "is being written by process"), second.stderr.decode().strip()[-200:]


@_scenario
def sweep_into_a_closed_pipe(ws: Path, cli: Callable) -> tuple[str, str]:
    out = ws / "sweep-pipe"
    shutil.rmtree(out, ignore_errors=True)
    shell = subprocess.run(f"{sys.executable} -m asyncevo sweep {ws / 'sweep_ok.toml'} --out {out} | head -1", shell=True,
                           capture_output=True, env=cli.env, timeout=TIMEOUT_S, cwd="/tmp")
    err = shell.stderr.decode()
    return ("traceback" if "Traceback" in err else "handled" if not _errors(err) else "wrong message"), err.strip()[-200:]


def _damaged_complete(ws: Path, cli: Callable, table: str, damage: str) -> tuple[str, str]:
    out = _complete_copy(ws, f"damaged-{table}-{damage}")
    path = out / f"{table}.parquet"
    if damage == "truncated":
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    else:  # another run's table
        other = ws / "other"
        if not other.exists():
            _reference_run(cli, ws / "good.toml", other, "--seed", "9")
        shutil.copy(other / f"{table}.parquet", path)
    report = cli(["report", str(out)])
    if report.returncode == 0:
        return "silent success", "report drew the damaged table"
    result = _judge(report.returncode, report.stderr.decode(), 2, table)
    if result != "handled":
        return result, report.stderr.decode().strip()[-200:]
    resumed = cli(["resume", str(out), "--quiet"])
    return ("handled", "") if resumed.returncode == 0 and _same_tables(out, ws / "existing") else ("wrong result", "not restored")


for _table in ("pool", "trajectories"):
    for _damage in ("truncated", "foreign"):
        CASES.append(Case(f"{_damage} {_table}.parquet", scenario=lambda ws, cli, t=_table, d=_damage: _damaged_complete(ws, cli, t, d)))


@_scenario
def truncated_config_of_a_complete_run(ws: Path, cli: Callable) -> tuple[str, str]:
    out = _complete_copy(ws, "truncated-config")
    (out / "config.toml").write_text((out / "config.toml").read_text()[:30])
    proc = cli(["resume", str(out), "--quiet"])
    return _judge(proc.returncode, proc.stderr.decode(), 2, "config.toml was changed after the run started"), proc.stderr.decode().strip()[-200:]


def _crashed(ws: Path, name: str, keep: int, source: Path) -> Path:
    out = ws / name
    shutil.rmtree(out, ignore_errors=True)
    shutil.copytree(source, out)
    for table in TABLES:
        (out / f"{table}.parquet").unlink()
    for seg in sorted((out / "segments").glob("evaluations-*.parquet"))[keep:]:
        seg.unlink()
    manifest = json.loads((out / "manifest.json").read_text())
    manifest.update(status="running", counts={})
    manifest.pop("tables", None)
    (out / "manifest.json").write_text(json.dumps(manifest))
    return out


@_scenario
def flipped_byte_in_a_checkpoint_segment(ws: Path, cli: Callable) -> tuple[str, str]:
    segmented = ws / "segmented"
    if not segmented.exists():
        _reference_run(cli, ws / "good.toml", segmented, "--flush-rows", "10")
    out = _crashed(ws, "flipped", keep=3, source=segmented)
    segments = sorted((out / "segments").glob("evaluations-*.parquet"))
    if len(segments) < 2:
        return "wrong result", "too few segments to damage"
    data = bytearray(segments[1].read_bytes())
    data[len(data) // 3] ^= 0x10  # in the column data, past the header
    segments[1].write_bytes(bytes(data))
    proc = cli(["resume", str(out), "--quiet", "--executor", "inline"])
    if proc.returncode == 0:
        return ("handled", "") if _same_tables(out, ws / "existing") else ("silent success", "resumed to other tables")
    return _judge(proc.returncode, proc.stderr.decode(), 2, "segment"), proc.stderr.decode().strip()[-200:]


@_scenario
def arena_file_edited_after_the_run(ws: Path, cli: Callable) -> tuple[str, str]:
    arena = ws / "my_arena.toml"
    arena.write_text((resources.files("asyncevo.task") / "arenas" / "side_obstacles.toml").read_text())
    out = ws / "arena-run"
    shutil.rmtree(out, ignore_errors=True)
    made = cli([*_argv(RUN, ws), "--out", str(out), "--set", f"task.arena={arena}", "--set", "task.evaluator=kinematic",
                "--set", "stop.robots=4", "--set", "learning.budget=8"])
    assert made.returncode == 0, made.stderr
    arena.write_text(arena.read_text().replace("size = 2.0", "size = 3.0"))
    proc = cli(["verify", str(out), "--recompute", "4"])
    if proc.returncode == 1 or proc.returncode == 0:
        return "wrong result" if proc.returncode == 1 else "silent success", "verify judged the run on the edited arena"
    return _judge(proc.returncode, proc.stderr.decode(), 2, "was changed after"), proc.stderr.decode().strip()[-200:]


def _tmpfs(path: Path, options: str) -> bool:
    path.mkdir(exist_ok=True)
    return subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(path)], capture_output=True).returncode == 0


def _remount(path: Path, options: str) -> None:
    subprocess.run(["mount", "-o", f"remount,{options}", str(path)], check=True, capture_output=True)


@_scenario
def full_disk_mid_run(ws: Path, cli: Callable) -> tuple[str, str]:
    """A 600 KiB tmpfs fills up mid-run; the run stops with one line, leaves no .tmp, and resumes (once
    space is freed) to the tables of an uninterrupted run. Needs root (mount); else ``skipped``."""
    (ws / "big.toml").write_text(trivial_toml(60))
    mnt = ws / "small"
    if not _tmpfs(mnt, "size=600k"):
        return "skipped", "cannot mount a tmpfs (not root?)"
    try:
        out = mnt / "run"
        proc = cli(["run", str(ws / "big.toml"), "--out", str(out), "--quiet", "--no-report", "--flush-rows", "20"])
        err = proc.stderr.decode()
        result = _judge(proc.returncode, err, 2, "no space left on")
        if result != "handled":
            return result, err.strip()[-200:]
        if list(mnt.rglob("*.tmp")):
            return "left behind", "a .tmp file keeps the disk full"
        _remount(mnt, "size=50m")
        ref = ws / "big-ref"
        if not ref.exists():
            _reference_run(cli, ws / "big.toml", ref)
        resumed = cli(["resume", str(out), "--quiet"])
        ok = resumed.returncode == 0 and _same_tables(out, ref)
        return ("handled", "") if ok else ("wrong result", resumed.stderr.decode().strip()[-200:])
    finally:
        subprocess.run(["umount", "-l", str(mnt)], capture_output=True)


@_scenario
def read_only_directory_mid_run(ws: Path, cli: Callable) -> tuple[str, str]:
    """The run's file system turns read-only while the run is held at a known evaluation; the run
    stops with one line, and resumes to identical tables once it is writable again. Needs root."""
    mnt = ws / "ro"
    if not _tmpfs(mnt, "size=50m"):
        return "skipped", "cannot mount a tmpfs (not root?)"
    try:
        out = mnt / "run"
        proc, faults = _held(ws, cli, [*_argv(RUN, ws), "--out", str(out), "--flush-rows", "5"], "ro")
        try:
            _remount(mnt, "ro")
        except subprocess.CalledProcessError:  # a file open for writing (a lock file) keeps the mount busy
            (faults / "release").touch()
            proc.communicate(timeout=BOUND_S)
            return "not set up", "the file system cannot turn read-only while the run holds a file open for writing"
        (faults / "release").touch()
        _, err = proc.communicate(timeout=BOUND_S)  # released, it runs on to its next write
        result = _judge(proc.returncode, err.decode(), 2, "read-only file system")
        if result != "handled":
            return result, err.decode().strip()[-200:]
        _remount(mnt, "rw")
        resumed = cli(["resume", str(out), "--quiet"])
        ok = resumed.returncode == 0 and _same_tables(out, ws / "existing")
        return ("handled", "") if ok else ("wrong result", resumed.stderr.decode().strip()[-200:])
    finally:
        subprocess.run(["umount", "-l", str(mnt)], capture_output=True)
