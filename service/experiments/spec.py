"""The experiment spec: what `safestep experiment run FILE.yaml` reads.

An experiment is a grid: targets x algorithms x variants x seeds, one teacher run per cell.
A *variant* is a curriculum policy plus the learner's task-change flags (the thesis'
ablations, SPEC 7); a variant with a `grid` expands into one variant per parameter
combination (the beta/kappa grid, thesis 6.4.1). Reference algorithms (PPO, CPO) run the
baseline only, as in the thesis (6.3.1), and give the report's reference lines.
"""

import itertools
import re
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, field_validator, model_validator

from schemas.policy import PolicySpec, StaticPolicySpec
from schemas.run import TaskChangeSpec

NAME_PATTERN = r"^[A-Za-z0-9_.-]+$"
_policy = TypeAdapter(PolicySpec)


class SpecModel(BaseModel):
    """Strict: a typo in an experiment file fails before any run is created."""

    model_config = ConfigDict(extra="forbid")


class TargetSpec(SpecModel):
    """One target task and its epoch budget (thesis 6.3.2 trains each target for its own)."""

    task: int = Field(ge=0, description="Target task: the curriculum is cut here.")
    epochs: int = Field(ge=1, le=10_000_000, description="Epoch budget of every run on it.")


class VariantSpec(SpecModel):
    """A curriculum variant: a policy, the task-change flags, optionally a parameter grid."""

    name: str = Field(pattern=NAME_PATTERN, max_length=60)
    policy: dict[str, Any] = Field(description="A policy spec (`kind` plus its parameters).")
    on_task_change: TaskChangeSpec = Field(default_factory=TaskChangeSpec)
    switch_scale: float | None = Field(
        default=None,
        gt=0,
        description="static only: multiply the switch epochs (default: the thesis' "
        "10,20,40,100,300,700) by this and round, to fit a smaller budget.",
    )
    grid: dict[str, list[float | int]] | None = Field(
        default=None,
        description="Policy parameters to sweep; one variant per combination, named "
        "`<name>-<param><value>-...` (e.g. adaptive-beta0.5-kappa20).",
    )

    @model_validator(mode="after")
    def _check(self) -> "VariantSpec":
        for policy in self._policies():
            _policy.validate_python(policy)
        if self.switch_scale is not None and self.policy.get("kind") != "static":
            raise ValueError(f"variant {self.name}: switch_scale is for static policies only")
        return self

    def _policies(self) -> list[dict[str, Any]]:
        if not self.grid:
            return [self.policy]
        keys = list(self.grid)
        return [
            {**self.policy, **dict(zip(keys, values, strict=True))}
            for values in itertools.product(*(self.grid[k] for k in keys))
        ]

    def expand(self) -> list["Variant"]:
        """The concrete variants (one per grid point; just this one without a grid)."""
        variants = []
        for policy in self._policies():
            suffix = "".join(
                f"-{key}{_short(policy[key])}" for key in (self.grid or {}) if key in policy
            )
            variants.append(
                Variant(
                    name=self.name + suffix,
                    policy=policy,
                    on_task_change=self.on_task_change,
                    switch_scale=self.switch_scale,
                )
            )
        return variants


class Variant(SpecModel):
    """A concrete variant: no grid left."""

    name: str
    policy: dict[str, Any]
    on_task_change: TaskChangeSpec
    switch_scale: float | None = None

    @property
    def kind(self) -> str:
        return str(self.policy["kind"])

    def policy_spec(self) -> dict[str, Any]:
        """The policy spec as sent to the teacher (static switch epochs scaled if asked)."""
        spec = _policy.validate_python(self.policy)
        if isinstance(spec, StaticPolicySpec) and self.switch_scale is not None:
            scaled = scale_switch_epochs(spec.switch_epochs, self.switch_scale)
            spec = spec.model_copy(update={"switch_epochs": scaled})
        return spec.model_dump(mode="json")


def scale_switch_epochs(epochs: list[int], scale: float) -> list[int]:
    """Round `epoch * scale`, keeping the list positive and strictly increasing."""
    scaled: list[int] = []
    for epoch in epochs:
        value = max(1, round(epoch * scale))
        if scaled and value <= scaled[-1]:
            value = scaled[-1] + 1
        scaled.append(value)
    return scaled


def _short(value: float | int) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


class ExperimentSpec(SpecModel):
    """A whole experiment; see experiments/*.yaml for annotated examples."""

    name: str = Field(pattern=NAME_PATTERN, max_length=80, description="Label experiment=NAME.")
    description: str = ""
    curriculum: str = Field(default="main", min_length=1)
    targets: list[TargetSpec] = Field(min_length=1)
    algorithms: list[str] = Field(min_length=1, description="Run with every variant.")
    reference_algorithms: list[str] = Field(
        default_factory=list,
        description="Baseline only (thesis: PPO, CPO); PPO gives the report's reference lines.",
    )
    variants: list[VariantSpec] = Field(min_length=1)
    baseline_variant: str = Field(
        default="baseline", description="The variant curricula are compared against."
    )
    seeds: list[int] = Field(min_length=1)
    cost_limit: float = Field(default=5.0, ge=0)
    steps_per_epoch: int = Field(default=1000, ge=1)
    eval_every: int = Field(default=10, ge=0, description="0 turns evaluation off.")
    eval_episodes: int = Field(default=5, ge=0)
    parallel: int = Field(default=2, ge=1, description="Local workers at a time (`run`).")
    max_restarts: int = Field(default=3, ge=0, description="Restarts of a crashed worker.")

    @field_validator("seeds", mode="before")
    @classmethod
    def _seed_count(cls, seeds: Any) -> Any:
        """`seeds: 3` means seeds 0, 1, 2."""
        return list(range(seeds)) if isinstance(seeds, int) else seeds

    @model_validator(mode="after")
    def _check(self) -> "ExperimentSpec":
        names = [v.name for v in self.all_variants()]
        if len(set(names)) != len(names):
            raise ValueError(f"variant names must be unique, got {names}")
        if self.reference_algorithms and self.baseline_variant not in names:
            raise ValueError(
                f"reference algorithms run the {self.baseline_variant!r} variant, "
                "which the spec does not define"
            )
        for field in ("algorithms", "reference_algorithms", "seeds"):
            values = getattr(self, field)
            if len(set(values)) != len(values):
                raise ValueError(f"{field} has duplicates: {values}")
        tasks = [t.task for t in self.targets]
        if len(set(tasks)) != len(tasks):
            raise ValueError(f"target tasks must be unique, got {tasks}")
        return self

    def all_variants(self) -> list[Variant]:
        """Every concrete variant, grids expanded, in spec order."""
        return [variant for spec in self.variants for variant in spec.expand()]

    def variant(self, name: str) -> Variant:
        for variant in self.all_variants():
            if variant.name == name:
                return variant
        raise KeyError(name)


class SpecError(ValueError):
    """The experiment file cannot be read or is not a valid experiment."""


def load_spec(path: Path) -> ExperimentSpec:
    """Read and validate an experiment YAML file."""
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise SpecError(f"cannot read {path}: {exc}") from exc
    try:
        return ExperimentSpec.model_validate(data)
    except ValueError as exc:
        raise SpecError(f"{path} is not a valid experiment:\n{_indent(str(exc))}") from exc


def _indent(text: str) -> str:
    return re.sub(r"^", "  ", text, flags=re.MULTILINE)
