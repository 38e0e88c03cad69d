"""The base every wire model shares: strict, finite, versioned."""

from pydantic import BaseModel, ConfigDict

SCHEMA_VERSION = 1
"""Bumped on any incompatible change of a wire model."""


class WireModel(BaseModel):
    """Rejects unknown fields and NaN/inf so bad input fails loudly at the edge."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=False)
