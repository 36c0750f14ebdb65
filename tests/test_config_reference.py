"""docs/config.md is written from the config classes and must be current."""

from pathlib import Path

from asyncevo.config import SECTIONS
from asyncevo.config_reference import markdown
from asyncevo.learning import NIPESConfig

DOC = Path(__file__).resolve().parents[1] / "docs" / "config.md"


def test_docs_config_md_is_current():
    assert DOC.read_text(encoding="utf-8") == markdown(), "regenerate: python -m asyncevo.config_reference > docs/config.md"


def test_every_key_is_in_the_reference_with_a_meaning():
    import dataclasses

    from asyncevo.config_tables import plugin_tables
    from asyncevo.settings import keys

    text = markdown()
    for name, cls in SECTIONS.items():
        for f in keys(cls).values():
            assert f"| {f.name} |" in text
            assert f.name == "sync_ratio" or f.metadata.get("doc"), f"{name}.{f.name} has no doc"
        for table, plugin in plugin_tables(cls).items():  # every plug-in's own table, key by key
            settings = dataclasses.fields(plugin.settings(table))
            assert not settings or f"### [{name}.{table}]" in text
            for f in settings:
                assert f"| {f.name} |" in text and f.metadata.get("doc"), f"{name}.{table}.{f.name} has no doc"
    for f in dataclasses.fields(NIPESConfig):
        assert f"| {f.name} |" in text
