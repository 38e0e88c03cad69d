"""Zenoh key expressions of the teacher, and the session config both sides use.

Keys (prefix `safestep` by default):

- `{prefix}/run/{run_id}/report`      query, payload `EpochSummary` -> `Assignment`
- `{prefix}/run/{run_id}/evaluation`  query, payload `EvaluationSummary` -> `EvaluationAck`
- `{prefix}/run/{run_id}/assignment`  query, no payload -> `Assignment`
- `{prefix}/run/{run_id}/info`        query, no payload -> `RunPublic`
- `{prefix}/run/{run_id}/curriculum`  query, no payload -> `CurriculumSpec` (the run's own)
- `{prefix}/run/{run_id}/heartbeat`   query, payload `Heartbeat` -> `LeaseGrant`
- `{prefix}/run/{run_id}/release`     query, payload `Heartbeat` -> `RunPublic`
- `{prefix}/workers/claim`            query, payload `ClaimRequest` -> `ClaimReply`
- `{prefix}/run/{run_id}/events`      publications of `RunEvent` (subscribe to
  `{prefix}/run/*/events` for all runs)

Errors come back as `reply_err` with an `ErrorReply` JSON payload. With an API token set
at the teacher, mutating queries (report, evaluation, heartbeat, release, claim) carry the
token as their attachment.
"""

import json
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import zenoh

DEFAULT_PREFIX = "safestep"
QUERY_OPS = ("report", "evaluation", "assignment", "info", "curriculum", "heartbeat", "release")
"""The per-run query operations (the last chunk of a run key)."""


def run_key(run_id: str, op: str, prefix: str = DEFAULT_PREFIX) -> str:
    return f"{prefix}/run/{run_id}/{op}"


def claim_key(prefix: str = DEFAULT_PREFIX) -> str:
    return f"{prefix}/workers/claim"


def events_key(run_id: str = "*", prefix: str = DEFAULT_PREFIX) -> str:
    return f"{prefix}/run/{run_id}/events"


def session_config(
    mode: str, listen: list[str] | None = None, connect: list[str] | None = None
) -> "zenoh.Config":
    """A config that reaches only the given endpoints: no multicast scouting, no gossip."""
    import zenoh

    config = zenoh.Config()
    config.insert_json5("mode", json.dumps(mode))
    config.insert_json5("listen/endpoints", json.dumps(listen or []))
    config.insert_json5("connect/endpoints", json.dumps(connect or []))
    config.insert_json5("scouting/multicast/enabled", "false")
    config.insert_json5("scouting/gossip/enabled", "false")
    return config
