"""The user guides' Python examples (docs/friction.md, docs/assist.md, docs/robust.md, docs/optimize.md) run in order, as a reader would run
them, and give the values the guide quotes beside them (a comment after an expression: a number, a tuple
or a dict, to the digits shown)."""

from __future__ import annotations

import ast
import re
import runpy
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"
GUIDES = ("friction.md", "assist.md", "robust.md", "optimize.md")


def _blocks(name):
    return re.findall(r"```python\n(.*?)```", (DOCS / name).read_text(encoding="utf-8"), flags=re.S)


def _quoted(comment):
    """The literal a comment starts with (a number, a tuple or a dict), or None."""
    text = comment.lstrip("#").strip()
    for end in range(len(text), 0, -1):
        head = text[:end].strip().rstrip(":,")
        if not head or head[0] not in "({[-0123456789'\"":
            return None
        try:
            return ast.literal_eval(head)
        except (ValueError, SyntaxError):
            continue
    return None


def _digits(x):
    """The tolerance of a number as written: half a unit of its last digit."""
    text = repr(x)
    if "e" in text:
        mant, exp = text.split("e")
        dec = len(mant.split(".")[1]) if "." in mant else 0
        return 0.5 * 10.0 ** (int(exp) - dec)
    dec = len(text.split(".")[1]) if "." in text else 0
    return 0.5 * 10.0 ** (-dec)


def _match(got, want):
    if isinstance(want, bool) or isinstance(want, str):
        return got == want
    if isinstance(want, (int, float)):
        return abs(float(got) - want) <= _digits(want) * 1.0000001
    if isinstance(want, tuple):
        return len(got) == len(want) and all(_match(g, w) for g, w in zip(got, want))
    if isinstance(want, dict):
        return all(k in got and _match(got[k], v) for k, v in want.items())
    return False


@pytest.mark.parametrize("name", GUIDES)
def test_the_guide_has_examples(name):
    assert len(_blocks(name)) >= 1


@pytest.mark.parametrize("name, n_checks", [("friction.md", 8), ("assist.md", 3), ("robust.md", 3),
                                            ("optimize.md", 5)])
def test_the_examples_run_and_give_the_quoted_values(name, n_checks, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    code = []
    for b in _blocks(name):
        m = re.match(r"# file: (\S+)\n", b)
        if m:
            (tmp_path / m.group(1)).write_text(b, encoding="utf-8")
        else:
            code.append(b)
    src = "\n".join(code)
    lines = src.splitlines()
    tree = ast.parse(src)
    checks = []
    body = []
    for node in tree.body:
        if isinstance(node, ast.Expr) and not isinstance(node.value, ast.Constant):
            line = lines[node.end_lineno - 1]
            want = _quoted(line[line.index("#"):]) if "#" in line else None
            if want is not None:
                k = len(checks)
                checks.append((ast.get_source_segment(src, node), want))
                body.extend(ast.parse(f"_results[{k}] = ({ast.get_source_segment(src, node)})").body)
                continue
        body.append(node)
    tree.body = body
    ast.fix_missing_locations(tree)
    script = tmp_path / "friction_doc_examples.py"
    script.write_text("_results = {}\n" + ast.unparse(tree), encoding="utf-8")
    ns = runpy.run_path(str(script), run_name="__main__")
    assert len(checks) >= n_checks
    wrong = [(expr, want, ns["_results"][k]) for k, (expr, want) in enumerate(checks)
             if not _match(ns["_results"][k], want)]
    assert not wrong, wrong
