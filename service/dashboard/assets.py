"""Where the pages, scripts and styles come from: the package itself, never a CDN.

plotly.js is the copy the installed `plotly` Python package ships, so the dashboard works
on a machine without internet and its charts match the installed version.
"""

from pathlib import Path

import plotly

HERE = Path(__file__).parent
STATIC = HERE / "static"
TEMPLATES = HERE / "templates"
PLOTLY_JS = Path(plotly.__file__).parent / "package_data" / "plotly.min.js"
PLOTLY_VERSION = plotly.__version__

PAGES = {"runs": "runs.html", "run": "run.html", "compare": "compare.html"}

_TYPES = {".js": "text/javascript", ".css": "text/css", ".svg": "image/svg+xml"}


def static_file(name: str) -> tuple[Path, str] | None:
    """The file behind /dashboard/static/NAME and its media type; None if there is none.

    Only plain names of files in the static folder (and plotly.min.js) resolve, so no path
    can reach outside it.
    """
    if name == "plotly.min.js":
        return PLOTLY_JS, _TYPES[".js"]
    path = STATIC / name
    if "/" in name or "\\" in name or name.startswith(".") or not path.is_file():
        return None
    media = _TYPES.get(path.suffix)
    return (path, media) if media else None


def page(name: str) -> str:
    """A page's HTML, with asset URLs versioned so a new release is not served stale."""
    html = (TEMPLATES / PAGES[name]).read_text()
    return html.replace("{{plotly_version}}", PLOTLY_VERSION)
