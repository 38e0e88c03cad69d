"""Make the teacher hold exactly the experiment's runs: reuse what exists, create the rest.

Re-running a spec therefore never duplicates runs; it picks up where the last invocation
stopped. A run that exists under the same grid cell but with another spec (the YAML was
edited) is refused rather than silently mixed into the results.
"""

from schemas import RunPublic
from service.experiments.client import TeacherApi
from service.experiments.plan import PlannedRun, key_of


class SpecMismatch(ValueError):
    """A stored run of the experiment differs from what the spec now asks for."""


def bind_runs(
    api: TeacherApi, experiment: str, planned: list[PlannedRun], create: bool = True
) -> list[tuple[PlannedRun, RunPublic | None]]:
    """Each planned run with its teacher run (created if missing and `create`)."""
    existing = {key_of(run.spec.labels): run for run in api.experiment_runs(experiment)}
    bound: list[tuple[PlannedRun, RunPublic | None]] = []
    for plan in planned:
        run = existing.get(plan.key)
        if run is not None:
            _check_same(plan, run)
        elif create:
            run = api.create(plan.create)
        bound.append((plan, run))
    return bound


def _check_same(plan: PlannedRun, run: RunPublic) -> None:
    wanted = plan.create.model_dump(mode="json", exclude={"name"})
    stored = run.spec.model_dump(mode="json", exclude={"name"})
    changed = sorted(key for key in wanted if wanted[key] != stored.get(key))
    if changed:
        raise SpecMismatch(
            f"run {run.id} ({plan.name}) exists with other {', '.join(changed)} "
            f"than the spec asks for: rename the experiment or delete its runs"
        )
