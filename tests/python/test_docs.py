"""The documentation: the README is a front door of at most 250 lines, every relative link of
the project's Markdown resolves, and no page narrates the project's own development."""
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SKIP = {".git", ".venv", "target", "out", "dist", "node_modules"}


def markdown_files():
    return sorted(p for p in ROOT.rglob("*.md")
                  if not SKIP.intersection(p.relative_to(ROOT).parts))


LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")


def test_readme_is_a_front_door():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= 250, f"README.md has {len(lines)} lines"
    text = "\n".join(lines)
    assert "scripts/run-examples" in lines[3] and "scripts/test" in lines[4], \
        "the README starts with the main job and the test command"
    for licence in ("LICENSE-MIT", "LICENSE-APACHE"):
        assert (ROOT / licence).is_file() and licence in text


@pytest.mark.parametrize("path", markdown_files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_resolve(path):
    broken = []
    for target in LINK.findall(path.read_text()):
        if re.match(r"[a-z]+:", target) or target.startswith("#"):
            continue
        file = target.split("#", 1)[0]
        if not (path.parent / file).exists():
            broken.append(target)
    assert not broken, f"{path.relative_to(ROOT)}: broken links {broken}"


NARRATION = re.compile(r"\b(this session|earlier session|previous session|helpers?\b(?! function)|"
                       r"teammates?|the VM|this VM|older VM)", re.IGNORECASE)


@pytest.mark.parametrize("path", markdown_files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_page_narrates_development(path):
    hits = [line for line in path.read_text().splitlines() if NARRATION.search(line)]
    assert not hits, f"{path.relative_to(ROOT)} narrates its own development: {hits[:3]}"
