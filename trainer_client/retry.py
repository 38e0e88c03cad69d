"""Retry with exponential backoff on lost connections (never on a refusal)."""

import logging
import random
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

from trainer_client.teacher import TeacherUnavailable

log = logging.getLogger(__name__)
T = TypeVar("T")


@dataclass(frozen=True)
class RetryPolicy:
    """How long a trainer keeps trying to reach its teacher."""

    attempts: int = 30
    first_delay: float = 0.2
    max_delay: float = 10.0
    jitter: float = 0.1

    def delays(self) -> list[float]:
        delays, delay = [], self.first_delay
        for _ in range(self.attempts - 1):
            delays.append(delay * (1 + random.uniform(-self.jitter, self.jitter)))
            delay = min(delay * 2, self.max_delay)
        return delays


def with_retries(
    call: Callable[[], T],
    transient: tuple[type[BaseException], ...],
    policy: RetryPolicy,
    what: str,
) -> T:
    """Run `call`, retrying on `transient` errors; safe because reporting is idempotent."""
    for delay in [*policy.delays(), None]:
        try:
            return call()
        except transient as exc:
            if delay is None:
                raise TeacherUnavailable(f"{what}: teacher unreachable ({exc})") from exc
            log.warning("%s: %s; retrying in %.1fs", what, exc, delay)
            time.sleep(delay)
    raise AssertionError("unreachable")
