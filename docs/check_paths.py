"""Every file path in README.md and docs/*.md exists in the repository (run: python3 docs/check_paths.py): paths starting with a
top-level folder are taken from the root, others (module paths such as physics/contact/layer.py)
from src/legsim/; a bare file name must exist somewhere under src/, tests/ or benchmarks/."""
import glob, re, sys
from pathlib import Path

root = Path(__file__).resolve().parents[1]
TOP = ("src/", "tests/", "benchmarks/", "tools/", "docs/", ".ci/")
PATH = re.compile(r"(?<![\w./<-])((?:\.?[\w-]+/)*[\w*-]+\.(?:py|toml|png|sh))(?![\w/])")
SKIP = {"config.toml", "best.toml", "weak_pid.toml", "my_scenario.toml", "spirit40.urdf"}
bad = []
for doc in [root / "README.md", *sorted((root / "docs").glob("*.md"))]:
    text = doc.read_text()
    for n, line in enumerate(text.splitlines(), 1):
        for m in PATH.finditer(line):
            p = m.group(1)
            if p in SKIP or p.startswith(("runs/", "plots/", "RUN/", "DIR/", "path/")) or "…" in p:
                continue
            if p.endswith(".png") and not p.startswith(("docs/images/", "images/")):
                continue  # a file a command writes (plots/zmp.png), not one of the repository
            if doc.parent.name == "docs" and p.startswith("images/"):
                p = "docs/" + p
            if p.startswith(TOP):
                hits = glob.glob(str(root / p))
            elif "/" in p:
                hits = glob.glob(str(root / "src/legsim" / p))
            else:
                hits = [h for d in ("src", "tests", "benchmarks") for h in glob.glob(str(root / d / "**" / p), recursive=True)]
            if not hits:
                bad.append(f"{doc.relative_to(root)}:{n}: {p}")
print("\n".join(bad) or "all paths exist")
sys.exit(1 if bad else 0)
