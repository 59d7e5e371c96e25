"""Screenshots of the committed compact diagrams (diagrams/<run>.svg), as
headless Chromium shows them in a 1600 px wide window at their own size:
docs/img/diagram_<run>.png. Run after `rolldrake diagram --run RUN`."""

from __future__ import annotations

import math
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from rolldrake.simulation.diagrams import RUNS
from rolldrake.simulation.outputs.block_diagram import svg_page

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        print("error: chromium not found (scripts/setup installs it)", file=sys.stderr)
        return 2
    for run in sorted(RUNS):
        svg = (ROOT / "diagrams" / f"{run}.svg").read_text(encoding="utf-8")
        height = math.ceil(float(re.search(r'<svg width="[\d.]+pt" height="([\d.]+)pt"', svg).group(1)) * 4 / 3) + 4
        shot = ROOT / "docs" / "img" / f"diagram_{run}.png"
        with tempfile.TemporaryDirectory() as tmp:
            page = Path(tmp) / "page.html"
            page.write_text(svg_page(svg), encoding="utf-8")
            subprocess.run(
                [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--hide-scrollbars",
                 f"--user-data-dir={tmp}/profile", f"--window-size=1600,{height}", "--virtual-time-budget=2000",
                 f"--screenshot={shot}", page.as_uri()],
                capture_output=True, check=True, timeout=120,
            )  # fmt: skip
        print(f"wrote {shot.relative_to(ROOT)} (1600 x {height})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
