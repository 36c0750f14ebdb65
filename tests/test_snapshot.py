"""The live snapshot reads the tables in the reverse of the order the writer flushes them."""

import pytest

from asyncevo.errors import UserError
from asyncevo.record import snapshot, store
from asyncevo.record.schema import TABLES


def test_the_writer_flushes_in_table_order_and_the_reader_reads_in_reverse(tmp_path, monkeypatch):
    written = []
    writer = store.RunStore(tmp_path)
    monkeypatch.setattr(writer, "_flush_table", written.append)
    writer.flush()
    assert written == list(TABLES)
    read = []
    real = store.read_segments
    monkeypatch.setattr(snapshot, "read_segments", lambda d, t: (read.append(t), real(d, t))[1])
    frames = snapshot.snapshot_frames(tmp_path)
    assert read == list(reversed(TABLES))
    assert snapshot.robots_entered(frames) == 0 and frames["evaluations"].height == 0


def test_segments_vanishing_under_every_read_is_a_user_error(tmp_path, monkeypatch):
    def gone(run_dir, table):
        raise FileNotFoundError(table)

    monkeypatch.setattr(snapshot, "read_segments", gone)
    with pytest.raises(UserError, match="changed under every one"):
        snapshot.snapshot_frames(tmp_path)
