"""The run directory: append-only parquet segments, consolidated tables, manifest."""

from asyncevo.record.store import RunStore, read_manifest, read_segments

__all__ = ["RunStore", "read_manifest", "read_segments"]
