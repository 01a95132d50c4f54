"""The docs stand alone: every docs/ page the code and docs cite exists, and the README's
figures are those of docs/validation.md."""
import importlib.util
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CITED_PAGE = re.compile(r"\bdocs/([\w.-]+\.md)")


def _readme_figures():
    spec = importlib.util.spec_from_file_location("readme_figures",
                                                  ROOT / "benchmarks" / "readme_figures.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_cited_docs_page_exists_and_no_outside_note_is_cited():
    sources = [*ROOT.joinpath("src").rglob("*.py"), *ROOT.joinpath("tests").rglob("*.py"),
               *ROOT.joinpath("benchmarks").rglob("*.py"), *ROOT.joinpath("docs").glob("*.md"),
               ROOT / "README.md"]
    cited = {}
    for path in sources:
        text = path.read_text(errors="replace")
        for page in CITED_PAGE.findall(text):
            cited.setdefault(page, path)
        # the design notes outside the repository are cited by their copies in docs/
        assert not re.search(r"(?<![\w/])(MODEL|ANALYTIC|ARCHITECTURE)\.md", text), path
        assert not re.search(r"shared/(design|reference)", text) or path.name == "test_docs.py", path
    assert {"model.md", "paper_model.md", "analytic.md", "validation.md"} <= set(cited)
    missing = {page: str(path) for page, path in cited.items()
               if not (ROOT / "docs" / page).exists()}
    assert not missing


def test_the_readme_quotes_the_headline_figures_of_the_validation_page():
    assert _readme_figures().main(["--check"]) == 0


def test_a_figure_changed_in_the_validation_page_makes_the_readme_stale():
    module = _readme_figures()
    readme = (ROOT / "README.md").read_text()
    rows = module.headline_rows((ROOT / "docs" / "validation.md").read_text())
    assert module.readme_with_figures(readme, rows) == readme
    changed = [(rows[0][0], rows[0][1] + " (changed)")] + rows[1:]
    assert module.readme_with_figures(readme, changed) != readme
