"""The worked examples of docs/architecture.md run, in order, as the reader would run them."""


import re
from pathlib import Path

import pytest

DOC = Path(__file__).resolve().parents[1] / "docs" / "architecture.md"


def _examples():
    text = DOC.read_text(encoding="utf-8")
    out = []
    for section in re.split(r"^### ", text, flags=re.M)[1:]:
        title = section.splitlines()[0].strip()
        blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
        if blocks:
            out.append((title, "\n".join(blocks)))
    return out


EXAMPLES = _examples()


def test_the_doc_has_the_four_worked_examples():
    assert [t for t, _ in EXAMPLES] == ["Add a model", "Add a friction law", "Add a parameter set",
                                        "Add a report item"]


@pytest.mark.parametrize("title,code", EXAMPLES, ids=[t for t, _ in EXAMPLES])
def test_worked_example_runs(title, code, tmp_path, monkeypatch):
    import runpy

    monkeypatch.chdir(tmp_path)
    script = tmp_path / f"example_{title.lower().replace(' ', '_')}.py"
    script.write_text(code, encoding="utf-8")   # saved and run as a script (numba caches beside it)
    runpy.run_path(str(script), run_name="__main__")   # every example asserts its result


def test_the_doc_names_every_layer_package():
    text = DOC.read_text(encoding="utf-8")
    src = Path(__file__).resolve().parents[1] / "src" / "synchrosim"
    packages = sorted(p.name for p in src.iterdir() if p.is_dir() and (p / "__init__.py").exists())
    for name in packages:
        assert f"synchrosim/{name}/" in text, name

