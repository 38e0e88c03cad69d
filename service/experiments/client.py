"""The REST calls an experiment needs, with a retry for a teacher that is briefly busy."""

import time
from typing import Any

import httpx

from schemas import Progression, RunCreate, RunPublic, RunsPublic


class TeacherError(RuntimeError):
    """A call to the teacher failed."""


class TeacherUnavailable(TeacherError):
    """The teacher did not answer (down, restarting, wrong address)."""


class TeacherRefused(TeacherError):
    """The teacher answered with an error (bad request, unknown run, wrong state)."""


class TeacherApi:
    """A teacher's REST API at `url`, e.g. http://127.0.0.1:8000."""

    def __init__(
        self,
        url: str,
        token: str | None = None,
        timeout: float = 30,
        client: httpx.Client | None = None,
    ) -> None:
        """`client` replaces the HTTP client (e.g. FastAPI's in-process TestClient)."""
        headers = {"Authorization": f"Bearer {token}"} if token else {}
        self.url = url.rstrip("/")
        self._client = client or httpx.Client(base_url=self.url, headers=headers, timeout=timeout)

    def _call(self, method: str, path: str, body: Any = None, tries: int = 4) -> Any:
        for attempt in range(tries):
            try:
                response = self._client.request(method, path, json=body)
            except httpx.TransportError as exc:
                if attempt == tries - 1:
                    raise TeacherUnavailable(
                        f"cannot reach the teacher at {self.url}: {exc}"
                    ) from exc
                time.sleep(0.5 * 2**attempt)
                continue
            if response.status_code in {502, 503, 504} and attempt < tries - 1:
                time.sleep(0.5 * 2**attempt)
                continue
            if response.status_code >= 500:
                raise TeacherUnavailable(f"{method} {path}: {response.status_code}")
            if response.is_error:
                raise TeacherRefused(
                    f"{method} {path}: {response.status_code} {response.text[:500]}"
                )
            return response.json() if response.content else None
        raise AssertionError("unreachable")

    def experiment_runs(self, experiment: str) -> list[RunPublic]:
        """The runs labelled experiment=NAME."""
        params = httpx.QueryParams({"label": f"experiment={experiment}"})
        data = self._call("GET", f"/runs?{params}")
        return RunsPublic.model_validate(data).runs

    def create(self, spec: RunCreate) -> RunPublic:
        return RunPublic.model_validate(self._call("POST", "/runs", spec.model_dump(mode="json")))

    def start(self, run_id: str) -> RunPublic:
        return RunPublic.model_validate(self._call("POST", f"/runs/{run_id}/start"))

    def run(self, run_id: str) -> RunPublic:
        return RunPublic.model_validate(self._call("GET", f"/runs/{run_id}"))

    def progression(self, run_id: str) -> Progression:
        return Progression.model_validate(self._call("GET", f"/runs/{run_id}/progression"))

    def healthy(self) -> bool:
        try:
            return self._client.get("/health", timeout=2).status_code == 200
        except httpx.TransportError:
            return False

    def close(self) -> None:
        self._client.close()

    def __enter__(self) -> "TeacherApi":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
