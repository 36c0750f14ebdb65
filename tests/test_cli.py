import json
import subprocess
import sys

import pytest

from asyncevo import __version__
from asyncevo.cli import main


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert __version__ in capsys.readouterr().out


def test_help_lists_subcommands(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    for cmd in ("show", "bench"):
        assert cmd in out


def test_console_script_runs_in_a_fresh_process():
    proc = subprocess.run([sys.executable, "-m", "asyncevo", "--version"], capture_output=True, text=True, check=True)
    assert proc.stdout.strip() == f"asyncevo {__version__}"


def test_unknown_benchmark_is_a_one_line_error(capsys):
    assert main(["bench", "no_such_bench"]) == 2
    err = capsys.readouterr().err.strip()
    assert "unknown benchmark no_such_bench" in err and "\n" not in err


def test_bench_writes_json(tmp_path, capsys):
    out = tmp_path / "bench.json"
    assert main(["bench", "decode", "--quick", "--json", str(out)]) == 0
    figures = json.loads(out.read_text())
    assert figures["decode"]["median_ms"] > 0
    assert figures["machine"]["cores"] >= 1 and figures["machine"]["commit"]
    assert "decode.median_ms" in capsys.readouterr().out


def test_bench_json_into_missing_directory_fails_cleanly(tmp_path, capsys):
    assert main(["bench", "decode", "--json", str(tmp_path / "nope" / "b.json")]) == 2
    assert "does not exist" in capsys.readouterr().err


# -- hostile use at the shell: each a one-line error (exit 2), no traceback, the run untouched ---------
@pytest.fixture(scope="module")
def complete_run(tmp_path_factory):
    from engine_helpers import trivial_toml

    ws = tmp_path_factory.mktemp("cli_hostile")
    (ws / "good.toml").write_text(trivial_toml(10))
    assert main(["run", str(ws / "good.toml"), "--out", str(ws / "run"), "--quiet", "--no-report", "--executor", "inline"]) == 0
    (ws / "afile").write_text("a file")
    return ws


def _tree(root):
    import hashlib

    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(root.rglob("*")) if p.is_file()}


def _one_line_error(capsys, argv, message, ws):
    before = _tree(ws / "run")
    code = main([a.format(ws=ws) for a in argv])
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert message.format(ws=ws) in err, err
    assert _tree(ws / "run") == before


@pytest.mark.parametrize("argv, message", [
    (["report", "{ws}/run", "--out", "{ws}/afile/r.html"], "{ws}/afile is a file, not a directory"),
    (["retime", "{ws}/run", "--cores", "2", "--out", "{ws}/afile/rt"], "Not a directory ({ws}/afile/rt)"),
    (["bench", "decode", "--quick", "--json", "{ws}"], "Is a directory ({ws})"),
    (["report", "{ws}/run", "--out", "{ws}/" + "a" * 300 + ".html"], "File name too long"),
], ids=["report out under a file", "retime out under a file", "bench json is a directory", "report name too long"])
def test_a_path_the_system_refuses_is_a_one_line_error(complete_run, capsys, argv, message):
    _one_line_error(capsys, argv, message, complete_run)


@pytest.mark.parametrize("argv, message", [
    (["retime", "{ws}/run", "--cores", "2", "--out", "{ws}/run"], "--out {ws}/run is a run directory"),
    (["retime", "{ws}/run", "--cores", "2", "--out", "{ws}/run/segments"], "is inside the run directory {ws}/run"),
    (["figures", "{ws}/run", "--out", "{ws}/run", "--format", "svg"], "--out {ws}/run is a run directory"),
    (["figures", "{ws}/run", "--out", "{ws}/run/figs", "--format", "svg"], "is inside the run directory {ws}/run"),
], ids=["retime into the run", "retime inside the run", "figures into the run", "figures inside the run"])
def test_files_of_no_run_are_not_written_into_a_run_directory(complete_run, capsys, argv, message):
    _one_line_error(capsys, argv, message, complete_run)


def test_resume_of_a_run_whose_table_is_a_directory_names_it_and_keeps_the_run(complete_run, capsys):
    import shutil

    ws = complete_run
    damaged = ws / "table_is_dir"
    shutil.copytree(ws / "run", damaged)
    (damaged / "pool.parquet").unlink()
    (damaged / "pool.parquet").mkdir()
    (damaged / "pool.parquet" / "mine.txt").write_text("the user's")
    before = _tree(damaged)
    code = main(["resume", str(damaged), "--quiet", "--executor", "inline"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert f"Is a directory ({damaged}/pool.parquet)" in err and "move it away" in err, err
    assert _tree(damaged) == before and not list(damaged.glob("*.tmp"))


@pytest.mark.parametrize("argv, message", [
    (["run", "{ws}/good.toml", "--workers", "x"], "asyncevo run: error: argument --workers: invalid int value: 'x'"),
    (["run", "{ws}/good.toml", "--seed", "1.5"], "asyncevo run: error: argument --seed: invalid int value: '1.5'"),
    (["retime", "{ws}/run", "--dispatch", "sideways"], "asyncevo retime: error: argument --dispatch: invalid choice: 'sideways'"),
    (["sweep", "{ws}/s.toml", "--jobs", "two"], "asyncevo sweep: error: argument --jobs: invalid int value: 'two'"),
    (["show", "robot", "--size", "big", "--out", "x.png"], "asyncevo show robot: error: argument --size: invalid int value: 'big'"),
    (["report"], "asyncevo report: error: the following arguments are required: DIR"),
    (["nosuch"], "asyncevo: error: argument COMMAND: invalid choice: 'nosuch'"),
    (["run", "{ws}/good.toml", "--bogus"], "asyncevo: error: unrecognized arguments: --bogus"),
], ids=["word workers", "fractional seed", "unknown dispatch", "word jobs", "word size", "missing DIR", "unknown command", "unknown flag"])
def test_a_wrong_flag_is_one_line_naming_it_and_the_help(complete_run, capsys, argv, message):
    ws = complete_run
    with pytest.raises(SystemExit) as exc:
        main([a.format(ws=ws) for a in argv])
    err = capsys.readouterr().err.strip()
    assert exc.value.code == 2 and len(err.splitlines()) == 1, err
    assert err.startswith(message) and "--help" in err, err


def test_an_interrupt_before_the_command_starts_is_one_line(monkeypatch, capsys):
    import asyncevo.cli as cli

    def interrupted():
        raise KeyboardInterrupt
    monkeypatch.setattr(cli, "build_parser", interrupted)
    assert cli.main(["run", "x.toml"]) == 130
    err = capsys.readouterr().err
    assert err.strip() == "asyncevo: interrupted by SIGINT before the command started; nothing was written"


def test_a_refused_read_is_told_to_make_the_file_readable_not_to_free_space(tmp_path, monkeypatch):
    import errno
    import os

    from asyncevo.cli import os_error_line

    secret = tmp_path / "config.toml"
    secret.write_text("")
    monkeypatch.setattr(os, "access", lambda path, mode: not (mode == os.R_OK and str(path) == str(secret)))
    line = os_error_line(PermissionError(errno.EACCES, "Permission denied", str(secret)))
    assert "make it readable" in line and "free space" not in line and str(secret) in line
    other = tmp_path / "out"
    line = os_error_line(PermissionError(errno.EACCES, "Permission denied", str(other)))  # a refused write
    assert "free space or choose a writable place" in line
