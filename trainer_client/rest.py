"""The REST `Teacher` (httpx)."""

from typing import Any, TypeVar

import httpx
from pydantic import BaseModel

from schemas import (
    Assignment,
    CurriculumSpec,
    EpochSummary,
    EvaluationAck,
    EvaluationSummary,
    RunPublic,
)
from schemas.lease import ClaimReply, ClaimRequest, Heartbeat, LeaseGrant
from trainer_client.retry import RetryPolicy, with_retries
from trainer_client.teacher import TeacherError

M = TypeVar("M", bound=BaseModel)

_TRANSIENT = (httpx.TransportError,)
_RETRY_STATUS = {502, 503, 504}


class _Retryable(Exception):
    pass


class RestTeacher:
    """Talks to a teacher at `base_url`, e.g. http://127.0.0.1:8000."""

    def __init__(
        self,
        base_url: str,
        token: str | None = None,
        retry: RetryPolicy | None = None,
        timeout: float = 30.0,
    ) -> None:
        headers = {"Authorization": f"Bearer {token}"} if token else {}
        self._client = httpx.Client(base_url=base_url, headers=headers, timeout=timeout)
        self._retry = retry or RetryPolicy()

    def _call(self, method: str, path: str, model: type[M], body: BaseModel | None = None) -> M:
        content = body.model_dump_json() if body is not None else None
        headers = {"content-type": "application/json"} if content else {}

        def attempt() -> httpx.Response:
            response = self._client.request(method, path, content=content, headers=headers)
            if response.status_code in _RETRY_STATUS:
                raise _Retryable(f"HTTP {response.status_code}")
            return response

        response = with_retries(attempt, (*_TRANSIENT, _Retryable), self._retry, f"{method} {path}")
        if response.is_error:
            raise _error(response)
        return model.model_validate_json(response.content)

    def run(self, run_id: str) -> RunPublic:
        return self._call("GET", f"/runs/{run_id}", RunPublic)

    def curriculum(self, run_id: str) -> CurriculumSpec:
        return self._call("GET", f"/runs/{run_id}/curriculum", CurriculumSpec)

    def assignment(self, run_id: str) -> Assignment:
        return self._call("GET", f"/runs/{run_id}/assignment", Assignment)

    def report(self, summary: EpochSummary) -> Assignment:
        return self._call("POST", f"/runs/{summary.run_id}/epochs", Assignment, summary)

    def evaluate(self, summary: EvaluationSummary) -> EvaluationAck:
        return self._call("POST", f"/runs/{summary.run_id}/evaluations", EvaluationAck, summary)

    def claim(self, request: ClaimRequest) -> ClaimReply:
        return self._call("POST", "/workers/claim", ClaimReply, request)

    def heartbeat(self, beat: Heartbeat) -> LeaseGrant:
        return self._call("POST", f"/runs/{beat.run_id}/heartbeat", LeaseGrant, beat)

    def release(self, beat: Heartbeat) -> RunPublic:
        return self._call("POST", f"/runs/{beat.run_id}/release", RunPublic, beat)

    def __enter__(self) -> "RestTeacher":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._client.close()


def _error(response: httpx.Response) -> TeacherError:
    try:
        body: dict[str, Any] = response.json()
        return TeacherError(response.status_code, body["code"], body["detail"])
    except (ValueError, KeyError, TypeError):
        return TeacherError(response.status_code, "http_error", response.text[:500])
