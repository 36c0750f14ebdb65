"""The report's figures written one HTML file each."""

import pytest

from asyncevo.errors import UserError
from asyncevo.report.figure_files import write_figure_files
from asyncevo.report.figures import empty_figure
from asyncevo.report.html import Html, Section


def test_each_figure_is_one_file_sharing_one_plotly_js(tmp_path):
    sections = [Section("a", "A", [empty_figure("one", "One", "nothing", "x", "y"), Html("<p>not a figure</p>")]),
                Section("b", "B", [empty_figure("two", "Two", "nothing", "x", "y")])]
    paths = write_figure_files(sections, tmp_path / "figs")
    assert [p.name for p in paths] == ["one.html", "two.html"]
    assert (tmp_path / "figs" / "plotly.min.js").is_file()
    assert "plotly.min.js" in paths[0].read_text()


def test_a_file_in_the_way_is_a_user_error(tmp_path):
    (tmp_path / "f").write_text("x")
    with pytest.raises(UserError, match="not a directory"):
        write_figure_files([], tmp_path / "f")
