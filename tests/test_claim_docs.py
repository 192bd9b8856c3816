"""The Python snippets of README.md and docs/*.md: each parses, and every name it imports exists.

A newcomer pastes them first.  A snippet once imported names from a package that did not export
them (``from harness.campaigns import Case``), and nothing ran it.  Running every snippet whole
would cost minutes of co-simulation; the imports are where a refactor breaks a snippet.
"""
import ast
import importlib
import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^```python\n(.*?)^```", re.M | re.S)


def _snippets():
    for path in DOCS:
        if path.is_file():
            text = path.read_text(encoding="utf-8")
            for match in FENCE.finditer(text):
                line = text.count("\n", 0, match.start()) + 1
                yield pytest.param(match.group(1), id=f"{path.name}:{line}")


SNIPPETS = list(_snippets())


def test_the_docs_have_python_snippets():
    if not (ROOT / "docs").is_dir():
        pytest.skip("no docs/ beside the tests (installed without the sources)")
    assert SNIPPETS


@pytest.mark.parametrize("code", SNIPPETS)
def test_a_snippet_parses_and_its_imports_resolve(code):
    tree = ast.parse(code)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                importlib.import_module(alias.name)
        elif isinstance(node, ast.ImportFrom):
            module = importlib.import_module(node.module)
            for alias in node.names:
                assert hasattr(module, alias.name) or importlib.util.find_spec(f"{node.module}.{alias.name}"), \
                    f"{node.module} has no {alias.name}"
