"""docs/RESULTS.md is what its sources give: a changed data file without a rewritten page fails;
README and the model card point to it rather than restate it."""

import json

from model.evaluation import results
from model.net.checkpoint import BUNDLED_WEIGHTS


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
    bench = json.loads((results.ROOT / "docs/evaluation/bench/pipeline.json").read_text())
    total = bench["sizes"]["1280x720"]["total"]["median_ms"]
    # the last but one: best 50 and background of the weights before
    for figure in ("| 23.43 | 28.00 |", "| 8.17 |", "| 16.17 |", "| 27.0 | 62.1 |", f"| {total:.1f} |"):
        assert page.count(figure) == 1, figure


def test_readme_and_the_model_card_link_to_the_page_instead_of_restating_it():
    validation = json.loads((BUNDLED_WEIGHTS.parent / "validation.json").read_text())["20000"]
    # the held-out table's rows, and the headline AP on the classic and wild views
    restated = [
        f"| {name} | {validation[name]:.3f}" for name in ("instance_ari", "approach_error_nearest_median_deg", "collision_accuracy")
    ]
    restated += ["23.43", "16.17"]
    for document in (results.ROOT / "README.md", BUNDLED_WEIGHTS.parent / "MODEL_CARD.md"):
        text = document.read_text()
        assert "docs/RESULTS.md" in text, document
        assert not [figure for figure in restated if figure in text], document


def test_no_two_committed_evaluation_reports_share_a_title():
    titles = [path.read_text().splitlines()[0] for path in (results.ROOT / "docs/evaluation").rglob("report.md")]
    assert len(titles) > 1 and len(set(titles)) == len(titles), titles
