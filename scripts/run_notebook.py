"""Execute the tutorial notebook (docs/tutorials/notebook.py, a jupytext text
file) with nbclient and write the executed notebook and its figures:
out/notebook/notebook.ipynb and docs/img/notebook_*.png (the images the docs
page shows). `tests/test_notebook.py` executes it the same way (`execute`)."""

from __future__ import annotations

import base64
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK = ROOT / "docs" / "tutorials" / "notebook.py"


def execute(path: Path = NOTEBOOK, timeout: int = 900):
    """The notebook read by jupytext and run by nbclient in the repository root (errors raise)."""
    import jupytext
    from nbclient import NotebookClient

    nb = jupytext.read(path)
    NotebookClient(nb, timeout=timeout, kernel_name="python3", resources={"metadata": {"path": str(ROOT)}}).execute()
    return nb


def images(nb) -> list[bytes]:
    """The PNG outputs of the executed notebook, in order."""
    return [
        base64.b64decode(out["data"]["image/png"])
        for cell in nb.cells
        if cell.cell_type == "code"
        for out in cell.get("outputs", [])
        if "data" in out and "image/png" in out["data"]
    ]


def main() -> int:
    import nbformat

    nb = execute()
    out = ROOT / "out" / "notebook"
    out.mkdir(parents=True, exist_ok=True)
    nbformat.write(nb, out / "notebook.ipynb")
    for i, png in enumerate(images(nb)):
        (ROOT / "docs" / "img" / f"notebook_{i}.png").write_bytes(png)
    print(f"wrote {out / 'notebook.ipynb'} and {len(images(nb))} figure(s) to docs/img/notebook_*.png", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
