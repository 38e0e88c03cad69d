"""Where `experiment report NAME` reads from: a given teacher, the experiment's own teacher
while `experiment run` is running it, or a REST-only teacher started on its database."""

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from service.experiments.client import TeacherApi
from service.experiments.local_teacher import read_address
from service.process import TeacherProcess


@contextmanager
def open_teacher(
    workdir: Path, url: str | None = None, db: Path | None = None, token: str | None = None
) -> Iterator[TeacherApi]:
    """A `TeacherApi` for the experiment, starting a temporary teacher if need be."""
    if url is None and db is None:
        address = read_address(workdir / "teacher.json")
        if address and address.get("url"):
            api = TeacherApi(str(address["url"]), token)
            if api.healthy():
                with api:
                    yield api
                return
            api.close()
        db = workdir / "teacher.db"
    if url is not None:
        with TeacherApi(url, token) as api:
            yield api
        return
    assert db is not None
    if not db.exists():
        raise LookupError(f"no teacher given and no database at {db}")
    with (
        TeacherProcess(db, log_path=workdir / "report-teacher.log", zenoh=False) as local,
        TeacherApi(local.url) as api,
    ):
        yield api
