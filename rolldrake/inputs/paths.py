"""Where the shipped models are: `models/` of the source tree, installed as the
package `rolldrake.models` (so a wheel carries them), and `package://rolldrake/`
URLs that name files in it."""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

MODELS = Path(str(files("rolldrake.models")))
PACKAGE_XML = MODELS / "package.xml"
PACKAGE_PREFIX = "package://rolldrake/"


def resolve(url: str | Path) -> Path:
    """package://rolldrake/x -> the shipped models/x; any other string is a path."""
    url = str(url)
    return MODELS / url[len(PACKAGE_PREFIX) :] if url.startswith(PACKAGE_PREFIX) else Path(url)
