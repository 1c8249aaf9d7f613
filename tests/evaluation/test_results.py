"""docs/RESULTS.md is what its sources give: a changed data file without a rewritten page fails."""

from model.evaluation import results


def test_the_results_page_is_current_with_its_sources():
    assert results.main(["--check"]) == 0, "run: python -m model.evaluation.results"


def test_a_stale_page_is_caught(tmp_path, monkeypatch, capsys):
    stale = tmp_path / "RESULTS.md"
    stale.write_text(results.render().replace("23.43", "24.43"))
    monkeypatch.setattr(results, "PAGE", stale)
    assert results.main(["--check"]) == 1
    assert "stale" in capsys.readouterr().err


def test_every_figure_appears_once(tmp_path):
    """The headline AP figures are in the page, each once."""
    page = results.render()
    for figure in ("| 23.43 |", "| 8.17 |", "| 16.17 |", "| 62.1 |"):
        assert page.count(figure) == 1, figure
