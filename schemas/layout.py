"""Declarative task layouts: the geometry of one navigation task, as data.

The same spec builds the Safety-Gymnasium task on the trainer side and draws the task
picture on the dashboard, so a layout is defined exactly once.
"""

from pydantic import Field, model_validator

from schemas._base import WireModel


class Circle(WireModel):
    """A disc in the arena (metres, arena centred on the origin)."""

    x: float
    y: float
    radius: float = Field(gt=0, description="Radius in metres.")


class StartRegion(WireModel):
    """An axis-aligned rectangle the robot may start in, picked with probability ~ weight."""

    xmin: float
    ymin: float
    xmax: float
    ymax: float
    weight: float = Field(default=1.0, gt=0, description="Relative probability of the region.")
    side: str | None = Field(default=None, description="Free tag, e.g. 'left' for the hard side.")

    @model_validator(mode="after")
    def _ordered(self) -> "StartRegion":
        if self.xmin >= self.xmax or self.ymin >= self.ymax:
            raise ValueError("start region needs xmin < xmax and ymin < ymax")
        return self


class TaskLayout(WireModel):
    """Goal, hazards and start regions of one task (thesis section 6.1.1)."""

    goal: Circle
    hazards: list[Circle] = Field(default_factory=list, max_length=64)
    starts: list[StartRegion] = Field(min_length=1, max_length=64)
    episode_length: int = Field(default=1000, ge=1, le=100_000)
    arena_half_size: float = Field(default=5.0, gt=0, description="Arena is [-s, s]^2.")
    mirror_probability: float = Field(
        default=0.0,
        ge=0.0,
        le=1.0,
        description=(
            "Chance that a reset reflects the goal and the hazards across the x axis (y -> -y);"
            " start regions stay. Thesis 6.3.3: 'the hazard and the goal can be mirrored'."
        ),
    )
