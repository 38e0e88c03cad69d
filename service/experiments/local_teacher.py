"""Where the teacher an experiment started itself (a `service.process.TeacherProcess`) is.

Its address is written to `teacher.json` in the experiment directory while it runs, so
`safestep experiment report NAME` reaches the same teacher (or, once it is gone, starts a
REST-only one on the same database).
"""

import json
from pathlib import Path


def write_address(path: Path, url: str, zenoh: str | None) -> None:
    path.write_text(json.dumps({"url": url, "zenoh": zenoh}) + "\n")


def read_address(path: Path) -> dict[str, str | None] | None:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None
