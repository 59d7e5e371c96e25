"""The tutorial notebook (docs/tutorials/notebook.py, a jupytext text file)
runs from top to bottom in a Jupyter kernel, as nbmake would run it, and shows
what it says it shows."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("run_notebook", ROOT / "scripts" / "run_notebook.py")
run_notebook = importlib.util.module_from_spec(spec)
spec.loader.exec_module(run_notebook)


def test_notebook_runs_and_shows_its_results():
    import rolldrake

    nb = run_notebook.execute()  # a failing cell raises nbclient's CellExecutionError
    text = "".join(
        o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.outputs if o["output_type"] == "stream"
    )
    report = rolldrake.analyze(rolldrake.load_grasp(ROOT / "models" / "grasps" / "fig3c.yaml"))
    assert f"I_M = {report.I_M} (motion), I_I = {report.I_I}" in text
    n, of = map(int, re.search(r"(\d+) of (\d+) angles satisfy Condition 3", text).groups())
    assert of == 31 and 0 < n < of  # at friction 0.1 some of the angles fail (a map that says something)
    errors = [float(x) for x in re.findall(r"[+-]\d\.\de[+-]\d\d", text.split("final error")[1].splitlines()[0])]
    assert len(errors) == 4 and max(map(abs, errors)) < 1e-5  # Fig. 6 settles well inside 10 um in 1.5 s
    assert len(run_notebook.images(nb)) == 1
    html = [o["data"]["text/html"] for c in nb.cells for o in c.get("outputs", []) if "text/html" in o.get("data", {})]
    assert any("srcdoc" in h and "meshcat" in h.lower() for h in html)
    assert "Traceback" not in text
