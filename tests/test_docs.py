"""The repository explains itself: every file path README.md and docs/*.md name exists, and
nothing in the repository points outside it (the seed documents and design notes a user who
clones legsim does not have)."""

import glob
import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TOP = ("src/", "tests/", "benchmarks/", "tools/", "docs/", ".ci/", "examples/")
PATH = re.compile(r"(?<![\w./<-])((?:\.?[\w-]+/)*[\w*-]+\.(?:py|toml|png|sh))(?![\w/])")
EXAMPLES = {"config.toml", "best.toml", "weak_pid.toml", "my_scenario.toml", "spirit40.urdf"}  # a user's files
WRITTEN = ("runs/", "plots/", "RUN/", "DIR/", "path/")  # files a command writes, placeholders


def named_paths(doc: Path) -> list[tuple[int, str]]:
    """(line, path) of every repository file path the page names."""
    found = []
    for n, line in enumerate(doc.read_text(encoding="utf-8").splitlines(), 1):
        for match in PATH.finditer(line):
            path = match.group(1)
            if path in EXAMPLES or path.startswith(WRITTEN) or "…" in path:
                continue
            if path.endswith(".png") and not path.startswith(("docs/images/", "images/")):
                continue  # a plot a run writes (plots/zmp.png)
            found.append((n, "docs/" + path if doc.parent.name == "docs" and path.startswith("images/") else path))
    return found


def exists(path: str) -> bool:
    """Top-level paths from the root, module paths (physics/plant.py) from src/legsim/, a bare
    file name anywhere under src/, tests/ or benchmarks/."""
    if path.startswith(TOP):
        return bool(glob.glob(str(ROOT / path)))
    if "/" in path:
        return bool(glob.glob(str(ROOT / "src" / "legsim" / path)))
    return any(glob.glob(str(ROOT / d / "**" / path), recursive=True) for d in ("src", "tests", "benchmarks"))


def test_every_path_the_docs_name_exists():
    docs = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    missing = [f"{doc.relative_to(ROOT)}:{n}: {path}" for doc in docs for n, path in named_paths(doc)
               if not exists(path)]
    assert missing == []


def test_the_check_sees_a_missing_path(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("see sim/biped_loop.py and sim/loop.py\n", encoding="utf-8")
    assert [path for _, path in named_paths(page) if not exists(path)] == ["sim/biped_loop.py"]


def test_nothing_points_outside_the_repository():
    pattern = r"\.\./shared|shared/seeds|DESIGN\.md"
    out = subprocess.run(["git", "grep", "-n", "-E", pattern, "--", "README.md", "docs", "src", "tests", "benchmarks",
                          ":!tests/test_docs.py"], cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 1 and out.stdout == "", out.stdout or out.stderr  # 1: git grep found nothing
