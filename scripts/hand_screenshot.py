"""Screenshot of `rolldrake hand models/grasps/fig3c.yaml`'s hand.html as
headless Chromium (software WebGL) shows it in a 1000 x 750 window:
docs/img/hand_meshcat_fig3c.png."""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from rolldrake.cli import main as rolldrake

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        print("error: chromium not found (scripts/setup installs it)", file=sys.stderr)
        return 2
    shot = ROOT / "docs" / "img" / "hand_meshcat_fig3c.png"
    with tempfile.TemporaryDirectory() as tmp:
        assert rolldrake(["hand", str(ROOT / "models/grasps/fig3c.yaml"), "--out", f"{tmp}/hand"]) == 0
        subprocess.run(
            [chromium, "--headless=new", "--no-sandbox", "--use-gl=swiftshader", "--enable-unsafe-swiftshader",
             "--no-first-run", f"--user-data-dir={tmp}/profile", "--window-size=1000,750",
             "--virtual-time-budget=15000", f"--screenshot={shot}", Path(f"{tmp}/hand/hand.html").as_uri()],
            capture_output=True, check=True, timeout=180,
        )  # fmt: skip
    print(f"wrote {shot.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
