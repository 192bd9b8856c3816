"""The README a newcomer reads (issue 21): the two commands first, the paper by its title, a layout table
that lists every folder and renders, and version history kept in CHANGELOG.md."""
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
COMMANDS = ['pip install . && python -m harness build && python -m harness demo',
            'pip install ".[test]" && python -m pytest -q -n 2 --dist loadfile']
#: The file name the paper was once cited by (not in the repository), spelt so that this file does not hold it.
OLD_CITATION = "double-worm-gear" + "-paper"
PAPER_TITLE = "Nonlinear Dynamic Characteristics of a Double Worm Gear Anti-Backlash Drive Mechanism"
#: Folders that a build, a run or a tool makes, not part of the tree.
GENERATED = {"__pycache__", "results", "dist", "build", ".git", ".pytest_cache", ".hypothesis"}


def _text() -> str:
    if not README.is_file():
        pytest.skip("no README.md beside the tests (installed without the sources)")
    return README.read_text(encoding="utf-8")


def _layout_rows(text: str) -> list[str]:
    section = text.split("\n## Layout\n", 1)[1].split("\n## ", 1)[0]
    return [line for line in section.splitlines() if line.startswith("| `")]


def test_readme_starts_with_the_two_commands():
    blocks = re.findall(r"```bash\n(.*?)\n```", _text(), flags=re.S)
    assert blocks[:2] == COMMANDS
    head = _text().split("```bash", 1)[0].splitlines()
    assert head[0].startswith("# ") and [line for line in head[1:] if line.strip()], "title, then prerequisites"
    assert len([line for line in head[1:] if line.strip()]) == 1, "one compact prerequisites line"


def test_the_paper_is_cited_by_its_title_not_a_file_name():
    assert PAPER_TITLE in " ".join(_text().split())
    for path in [README, ROOT / "CHANGELOG.md", *sorted((ROOT / "docs").glob("*.md")),
                 *sorted(p for ext in ("py", "c", "h") for p in ROOT.glob(f"*/**/*.{ext}"))]:
        if GENERATED & set(path.relative_to(ROOT).parts):
            continue
        assert OLD_CITATION not in path.read_text(encoding="utf-8"), path


def test_layout_lists_every_folder_and_no_code_span_starts_with_a_blank():
    rows = _layout_rows(_text())
    firsts = {row: re.findall(r"`([^`]*)`", row.split(" | ")[0]) for row in rows}
    spans = [span for found in firsts.values() for span in found]
    assert spans and not [s for s in spans if s != s.strip()], "a code span with leading blanks renders badly"
    folders = sorted(p.relative_to(ROOT).as_posix() for p in ROOT.rglob("*") if p.is_dir()
                     and not GENERATED & set(p.relative_to(ROOT).parts)
                     and not any(part.endswith(".egg-info") for part in p.relative_to(ROOT).parts)
                     and any(f.is_file() for f in p.iterdir()))

    def listed(folder: str) -> bool:
        """Its own row, or named as ``name/`` in its parent folder's row."""
        if f"{folder}/" in spans:
            return True
        parent, name = folder.rpartition("/")[::2]
        return any(f"{parent}/" in found and f"`{name}/`" in row for row, found in firsts.items())

    assert folders and not [f for f in folders if not listed(f)], [f for f in folders if not listed(f)]


def test_version_history_is_in_the_changelog_not_the_readme():
    text = _text()
    changelog = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    for line in ("`ebias` is kept for one release as the 0.2 name of `ebias-b0`", "`double` used to mean today's `double-b0`"):
        assert line in changelog
        assert line.split("`")[1] + "` is kept for one release" not in text and "used to mean" not in text


def test_timings_are_quoted_once_with_the_load_and_the_reference_workload():
    text = _text()
    timings = text.split("\n## Timings\n", 1)[1]
    assert "python bench/timings.py" in timings
    assert re.search(r"load average \d", timings) and "Reference workload" in timings
    before = text.split("\n## Timings\n", 1)[0]
    assert not re.search(r"\b\d+ min \d+ s\b|about \d+ (s|minutes?)\b|\btook \d", before), "a timing outside Timings"
