"""Domain errors, named for what went wrong. Each carries the HTTP status it maps to."""

from typing import Any


class SafestepError(Exception):
    """Base of every error the teacher reports to a client."""

    status = 400
    code = "bad_request"


class InvalidInput(SafestepError):
    """The request is well-formed JSON but not a valid value."""

    status = 422
    code = "invalid_input"


class PayloadTooLarge(SafestepError):
    """The request body is over the size limit."""

    status = 413
    code = "payload_too_large"


class Unauthorized(SafestepError):
    """A mutating request without the configured API token."""

    status = 401
    code = "unauthorized"


class RunNotFound(SafestepError):
    """No run has this id."""

    status = 404
    code = "run_not_found"


class UnknownCurriculum(SafestepError):
    """No curriculum has this name."""

    status = 404
    code = "unknown_curriculum"


class UnknownTask(SafestepError):
    """The task id is not a task of the run's curriculum."""

    status = 404
    code = "unknown_task"


class UnknownPolicy(SafestepError):
    """No policy is registered under this id."""

    status = 404
    code = "unknown_policy"


class InvalidRunState(SafestepError):
    """The run's status does not allow this operation."""

    status = 409
    code = "invalid_run_state"


class EpochOutOfOrder(SafestepError):
    """A summary for an epoch that skips ahead of the run's next epoch."""

    status = 409
    code = "epoch_out_of_order"


class LeaseLost(SafestepError):
    """The run's lease is held by another worker (this one was presumed dead)."""

    status = 409
    code = "lease_lost"


class StaleSummary(SafestepError):
    """A summary for an already recorded epoch whose content differs from the stored one."""

    status = 409
    code = "stale_summary"


def describe_validation_error(errors: list[dict[str, Any]]) -> str:
    """'body.episodes.0.cost: Input should be greater than or equal to 0; ...'"""
    parts = []
    for error in errors[:10]:
        location = ".".join(str(part) for part in error.get("loc", ()))
        parts.append(f"{location}: {error.get('msg', 'invalid')}")
    more = f" (+{len(errors) - 10} more)" if len(errors) > 10 else ""
    return "; ".join(parts) + more
