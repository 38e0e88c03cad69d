"""Curriculum policies: one module per policy on the contract in `base`.

Policies are looked up by kind through `registry` ("module:Class", imported lazily);
the classes are also re-exported here for direct use.
"""

from service.policies.adaptive import AdaptivePolicy
from service.policies.base import (
    BasePolicy,
    CurriculumContext,
    Decision,
    EpochOutcome,
    PolicyState,
)
from service.policies.baseline import BaselinePolicy
from service.policies.distribution import DistributionPolicy
from service.policies.registry import POLICIES, make_policy, policy_class
from service.policies.static import StaticPolicy
from service.policies.threshold import ThresholdPolicy

__all__ = [
    "POLICIES",
    "AdaptivePolicy",
    "BasePolicy",
    "BaselinePolicy",
    "CurriculumContext",
    "Decision",
    "DistributionPolicy",
    "EpochOutcome",
    "PolicyState",
    "StaticPolicy",
    "ThresholdPolicy",
    "make_policy",
    "policy_class",
]
