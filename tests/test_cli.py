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
