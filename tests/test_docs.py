"""The docs stay in step with the code."""

from pathlib import Path

from synchrosim.params.describe import nomenclature_markdown

ROOT = Path(__file__).resolve().parents[1]


def test_nomenclature_table_matches_schema():
    # docs/nomenclature.md embeds the table generated from synchrosim.params.schema
    text = (ROOT / "docs" / "nomenclature.md").read_text(encoding="utf-8")
    assert nomenclature_markdown() in text


def test_readme_shows_the_two_commands():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "make demo" in text and "make test" in text
