"""The Zenoh `Teacher`: queries on the teacher's key expressions (see `schemas.zenoh`)."""

from collections.abc import Callable
from typing import Any, TypeVar

import zenoh
from pydantic import BaseModel

from schemas import (
    Assignment,
    CurriculumSpec,
    EpochSummary,
    EvaluationAck,
    EvaluationSummary,
    RunEvent,
    RunPublic,
)
from schemas.errors import ErrorReply
from schemas.lease import ClaimReply, ClaimRequest, Heartbeat, LeaseGrant
from schemas.zenoh import DEFAULT_PREFIX, claim_key, events_key, run_key, session_config
from trainer_client.retry import RetryPolicy, with_retries
from trainer_client.teacher import TeacherError

M = TypeVar("M", bound=BaseModel)


class NoReply(Exception):
    """No queryable answered (teacher down or link lost): transient."""


class ZenohTeacher:
    """A client session connected to the teacher's (or a router's) endpoints."""

    def __init__(
        self,
        connect: list[str] | str = "tcp/127.0.0.1:7447",
        token: str | None = None,
        prefix: str = DEFAULT_PREFIX,
        retry: RetryPolicy | None = None,
        timeout: float = 10.0,
        mode: str = "client",
    ) -> None:
        endpoints = [connect] if isinstance(connect, str) else list(connect)
        self._retry = retry or RetryPolicy()
        config = session_config(mode, connect=endpoints)
        # a client session refuses to open while no endpoint answers: a trainer started
        # before its teacher waits for it; once open, Zenoh reconnects by itself
        self._session = with_retries(
            lambda: zenoh.open(config), (zenoh.ZError,), self._retry, f"zenoh {endpoints}"
        )
        self._token = token.encode() if token else None
        self._prefix = prefix
        self._timeout = timeout

    def _query(self, run_id: str, op: str, model: type[M], body: BaseModel | None = None) -> M:
        return self._get(run_key(run_id, op, self._prefix), model, body)

    def _get(self, key: str, model: type[M], body: BaseModel | None = None) -> M:
        payload = body.model_dump_json() if body is not None else None

        def attempt() -> zenoh.Reply:
            replies = self._session.get(
                key,
                payload=payload,
                attachment=self._token if body is not None else None,
                timeout=self._timeout,
            )
            for reply in replies:
                if reply.ok is None:
                    raise _error(reply.err.payload.to_bytes())
                return reply
            raise NoReply(f"no reply on {key}")

        reply = with_retries(attempt, (NoReply,), self._retry, f"zenoh {key}")
        return model.model_validate_json(reply.ok.payload.to_bytes())

    def run(self, run_id: str) -> RunPublic:
        return self._query(run_id, "info", RunPublic)

    def curriculum(self, run_id: str) -> CurriculumSpec:
        return self._query(run_id, "curriculum", CurriculumSpec)

    def assignment(self, run_id: str) -> Assignment:
        return self._query(run_id, "assignment", Assignment)

    def report(self, summary: EpochSummary) -> Assignment:
        return self._query(summary.run_id, "report", Assignment, summary)

    def evaluate(self, summary: EvaluationSummary) -> EvaluationAck:
        return self._query(summary.run_id, "evaluation", EvaluationAck, summary)

    def subscribe(self, on_event: Callable[[RunEvent], None], run_id: str = "*") -> Any:
        """Call `on_event` for every run event (keep it short: it runs on Zenoh's thread)."""

        def deliver(sample: zenoh.Sample) -> None:
            on_event(RunEvent.model_validate_json(sample.payload.to_bytes()))

        return self._session.declare_subscriber(events_key(run_id, self._prefix), deliver)

    def claim(self, request: ClaimRequest) -> ClaimReply:
        return self._get(claim_key(self._prefix), ClaimReply, request)

    def heartbeat(self, beat: Heartbeat) -> LeaseGrant:
        return self._query(beat.run_id, "heartbeat", LeaseGrant, beat)

    def release(self, beat: Heartbeat) -> RunPublic:
        return self._query(beat.run_id, "release", RunPublic, beat)

    def __enter__(self) -> "ZenohTeacher":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._session.close()


def _error(payload: bytes) -> TeacherError | NoReply:
    """The teacher's `ErrorReply` as a refusal; anything else (Zenoh's own "Timeout" reply
    when the link or the teacher stalls) is transient."""
    try:
        body = ErrorReply.model_validate_json(payload)
    except ValueError:
        return NoReply(f"zenoh error reply: {payload[:200].decode(errors='replace')}")
    return TeacherError(body.status, body.code, body.detail)
