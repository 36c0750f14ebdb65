"""Refused writes into a run directory: one RecordsNotWritten line, the half-written file removed."""

import errno

import pytest

from asyncevo.record.disk import RecordsNotWritten, writing


def test_a_full_disk_is_one_line_naming_the_run_and_the_half_written_file_is_removed(tmp_path):
    tmp = tmp_path / "table.parquet.tmp"
    tmp.write_bytes(b"half")
    with pytest.raises(RecordsNotWritten, match="no space left on") as caught:
        with writing(tmp_path, tmp):
            raise OSError(errno.ENOSPC, "No space left on device")
    assert str(tmp_path) in str(caught.value) and "asyncevo resume" in str(caught.value)
    assert not tmp.exists()


def test_the_errno_in_a_polars_message_counts_and_other_errors_pass_unchanged(tmp_path):
    import polars as pl

    with pytest.raises(RecordsNotWritten, match="read-only file system"):
        with writing(tmp_path):
            raise pl.exceptions.ComputeError(f"failed to write (os error {errno.EROFS}): {tmp_path}")
    with pytest.raises(OSError, match="other"):
        with writing(tmp_path):
            raise OSError(errno.EIO, "other")
    with pytest.raises(ValueError):
        with writing(tmp_path):
            raise ValueError("not a write")
