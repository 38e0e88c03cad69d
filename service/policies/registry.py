"""Policies by id. Adding one = one module plus one line here."""

import difflib
import importlib
from typing import Any

from pydantic import BaseModel

from service.errors import UnknownPolicy
from service.policies.base import BasePolicy, CurriculumContext

POLICIES: dict[str, str] = {
    "baseline": "service.policies.baseline:BaselinePolicy",
    "static": "service.policies.static:StaticPolicy",
    "adaptive": "service.policies.adaptive:AdaptivePolicy",
    "distribution": "service.policies.distribution:DistributionPolicy",
    "threshold": "service.policies.threshold:ThresholdPolicy",
}
"""kind (as in `schemas.policy`) -> "module:Class"."""


def policy_class(kind: str) -> type[BasePolicy[Any, Any]]:
    """The class registered for `kind`; `UnknownPolicy` names the closest id."""
    try:
        module_name, class_name = POLICIES[kind].split(":")
    except KeyError:
        close = difflib.get_close_matches(kind, POLICIES, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise UnknownPolicy(f"no policy {kind!r}{hint} (known: {', '.join(POLICIES)})") from None
    return getattr(importlib.import_module(module_name), class_name)


def make_policy(spec: BaseModel, context: CurriculumContext) -> BasePolicy[Any, Any]:
    """Instantiate the policy a spec (with a `kind` field) describes."""
    return policy_class(spec.kind)(spec, context)  # type: ignore[attr-defined]
