"""Size and load time of a 10 s run's replay.html in headless Chromium (issue 5: < 15 MB, < 5 s).

    python benchmarks/bench_replay.py [RUN_FOLDER]

Without a folder it runs the default scenario for 10 s first. Load time: navigation start to
``window.legsimReplay.ready`` (set once the first frame is painted), measured by the page itself
(performance.now), for a cold first load and three more in the same browser."""

import subprocess
import sys
import tempfile
from pathlib import Path

from playwright.sync_api import sync_playwright

CHROMIUM = "/usr/bin/chromium"
SIZE_LIMIT_MB, LOAD_LIMIT_S = 15.0, 5.0


def main() -> None:
    if len(sys.argv) > 1:
        run = Path(sys.argv[1])
    else:
        out = Path(tempfile.mkdtemp(prefix="bench_replay_"))
        done = subprocess.run([sys.executable, "-m", "legsim", "run", "--out", str(out)], capture_output=True,
                              text=True, check=True)  # fmt: skip
        run = Path(done.stdout.strip().splitlines()[-1])
    page_file = run / (sys.argv[2] if len(sys.argv) > 2 else "replay.html")
    size_mb = page_file.stat().st_size / 1e6
    print(f"replay.html: {size_mb:.2f} MB ({size_mb / SIZE_LIMIT_MB:.2f} of the {SIZE_LIMIT_MB:g} MB limit)")
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM)
        page = browser.new_page(viewport={"width": 1280, "height": 760})
        for attempt in ("cold", "warm", "warm", "warm"):
            page.goto(page_file.resolve().as_uri(), wait_until="commit")
            page.wait_for_function("window.legsimReplay && window.legsimReplay.ready", timeout=60_000, polling=50)
            ready_s = page.evaluate("window.legsimReplay.timing.ready_ms") / 1000
            print(f"{attempt} load to first painted frame: {ready_s:.2f} s ({ready_s / LOAD_LIMIT_S:.2f} of the limit)")
            print(page.evaluate("window.legsimReplay.timing"))
        browser.close()


if __name__ == "__main__":
    main()
