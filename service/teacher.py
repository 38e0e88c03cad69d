"""The application core: every transport (REST, Zenoh, CLI, dashboard) calls this class.

The path is always transport -> `TeacherService` -> curriculum policy -> storage. Each
mutating call runs in one storage transaction, so it either happens entirely or not at all,
and events are published only after the commit.
"""

import logging
import secrets
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import asdict
from datetime import UTC, datetime, timedelta
from typing import Any

from pydantic import TypeAdapter

from schemas import (
    Assignment,
    CurriculumSpec,
    CurriculumSummary,
    EpochSummary,
    EvaluationAck,
    EvaluationPoint,
    EvaluationSummary,
    PolicySpec,
    Progression,
    ProgressionPoint,
    RunCreate,
    RunEvent,
    RunPublic,
    RunsPublic,
    RunStatus,
    RunUpdate,
    Transition,
)
from schemas._base import SCHEMA_VERSION
from schemas.lease import ClaimReply, ClaimRequest, Heartbeat, LeaseGrant, WorkerPublic
from service import leases
from service.errors import (
    EpochOutOfOrder,
    InvalidInput,
    InvalidRunState,
    RunNotFound,
    StaleSummary,
    UnknownCurriculum,
    UnknownTask,
)
from service.metrics import RunningMetrics, StoredEpochMetrics
from service.policies.base import BasePolicy, CurriculumContext, EpochOutcome
from service.policies.registry import make_policy
from service.storage import (
    EpochRecord,
    EvaluationRecord,
    RunRecord,
    RunTransaction,
    Storage,
    TransitionRecord,
)

log = logging.getLogger(__name__)

EventListener = Callable[[RunEvent], None]

_policy_spec = TypeAdapter(PolicySpec)

# Which status changes a user may ask for.
_STARTABLE = {RunStatus.CREATED, RunStatus.STOPPED}
_STOPPABLE = {RunStatus.CREATED, RunStatus.RUNNING}
_REPORTABLE = {RunStatus.RUNNING, RunStatus.STOPPED}
_STOPPED_STATES = {RunStatus.STOPPED, RunStatus.FINISHED, RunStatus.FAILED}


def _now() -> datetime:
    return datetime.now(UTC)


def _without_worker(summary: dict[str, Any]) -> dict[str, Any]:
    return {key: value for key, value in summary.items() if key != "worker"}


def check_same_run(addressed: str, reported: str) -> None:
    """A summary must be sent to the run it is about (the path or key names the run)."""
    if addressed != reported:
        raise InvalidInput(f"summary is for run {reported!r} but was sent to run {addressed!r}")


class TeacherService:
    """Runs, their curriculum policies and their metrics, on top of a `Storage`."""

    def __init__(
        self,
        storage: Storage,
        curricula: dict[str, CurriculumSpec],
        lease_seconds: float = 60.0,
    ) -> None:
        self.storage = storage
        self.curricula = curricula
        self.lease = timedelta(seconds=lease_seconds)
        self._listeners: list[EventListener] = []

    # -- events ----------------------------------------------------------------------

    def subscribe(self, listener: EventListener) -> None:
        """Call `listener` with every event after its change was committed."""
        self._listeners.append(listener)

    def unsubscribe(self, listener: EventListener) -> None:
        self._listeners.remove(listener)

    def _publish(self, kind: str, run: RunRecord, **data: Any) -> None:
        event = RunEvent(kind=kind, run_id=run.id, epoch=run.next_epoch, at=_now(), data=data)
        for listener in list(self._listeners):
            try:
                listener(event)
            except Exception:  # a broken subscriber must not break the teacher
                log.exception("event listener failed on %s", kind)

    # -- curricula -------------------------------------------------------------------

    def list_curricula(self) -> list[CurriculumSummary]:
        return [
            CurriculumSummary(
                name=spec.name,
                description=spec.description,
                num_tasks=len(spec.tasks),
                target_task=spec.target,
                task_names=[task.name for task in spec.tasks],
            )
            for spec in self.curricula.values()
        ]

    def curriculum(self, name: str) -> CurriculumSpec:
        try:
            return self.curricula[name]
        except KeyError:
            known = ", ".join(sorted(self.curricula))
            raise UnknownCurriculum(f"no curriculum {name!r} (known: {known})") from None

    # -- runs ------------------------------------------------------------------------

    def create_run(self, spec: RunCreate) -> RunPublic:
        curriculum = self.curriculum(spec.curriculum)
        if spec.target_task is not None:
            if spec.target_task >= len(curriculum.tasks):
                raise UnknownTask(
                    f"target_task {spec.target_task} is not a task of {curriculum.name!r} "
                    f"(0..{len(curriculum.tasks) - 1})"
                )
            curriculum = curriculum.up_to(spec.target_task)
        now = _now()
        run = RunRecord(
            id=secrets.token_hex(6),
            name=spec.name,
            status=RunStatus.CREATED,
            status_reason="created",
            spec=spec.model_dump(mode="json"),
            curriculum=curriculum.model_dump(mode="json"),
            policy_state={},
            metrics_state=RunningMetrics(spec.cost_limit).to_json(),
            next_epoch=0,
            current_task=0,
            last_trained_task=None,
            created_at=now,
            updated_at=now,
        )
        policy = self._policy(run)
        state = policy.initial_state(0, 0)
        run.policy_state = state.model_dump(mode="json")
        run.current_task = state.task_id
        self.storage.create_run(
            run, TransitionRecord(run.id, "status", 0, "", RunStatus.CREATED, "created", now)
        )
        self._publish("created", run, status=run.status)
        return self._public(run)

    def get_run(self, run_id: str) -> RunPublic:
        return self._public(self._load(run_id))

    def list_runs(
        self, status: RunStatus | None = None, labels: dict[str, str] | None = None
    ) -> RunsPublic:
        records = self.storage.list_runs(RunStatus(status) if status else None)
        if labels:
            records = [
                r for r in records if all(r.spec["labels"].get(k) == v for k, v in labels.items())
            ]
        public = [self._public(record) for record in records]
        return RunsPublic(runs=public, count=len(public))

    def run_curriculum(self, run_id: str) -> CurriculumSpec:
        """The run's own curriculum (cut at its target), as a trainer builds its tasks from."""
        return CurriculumSpec.model_validate(self._load(run_id).curriculum)

    def update_run(self, run_id: str, update: RunUpdate) -> RunPublic:
        with self._transaction(run_id) as tx:
            if "name" in update.model_fields_set:
                tx.run.name = update.name
                tx.run.spec["name"] = update.name
            if update.labels is not None:
                tx.run.spec["labels"] = dict(update.labels)
            tx.run.updated_at = _now()
            tx.save_run()
            run = tx.run
        return self._public(run)

    def delete_run(self, run_id: str) -> None:
        with self._transaction(run_id) as tx:
            if tx.run.status == RunStatus.RUNNING:
                raise InvalidRunState(f"run {run_id} is running: stop it before deleting it")
            tx.delete_run()
            run = tx.run
        self._publish("deleted", run)

    def start_run(self, run_id: str) -> RunPublic:
        return self._set_status(run_id, RunStatus.RUNNING, _STARTABLE, "started")

    def stop_run(self, run_id: str, reason: str = "stopped by user") -> RunPublic:
        return self._set_status(run_id, RunStatus.STOPPED, _STOPPABLE, reason)

    def fail_run(self, run_id: str, reason: str) -> RunPublic:
        """A trainer gave up on the run (crash it cannot recover from)."""
        return self._set_status(run_id, RunStatus.FAILED, {RunStatus.RUNNING}, reason)

    def _set_status(
        self, run_id: str, status: RunStatus, allowed: set[RunStatus], reason: str
    ) -> RunPublic:
        with self._transaction(run_id) as tx:
            run = tx.run
            if run.status not in allowed:
                raise InvalidRunState(
                    f"run {run_id} is {run.status}; cannot become {status} "
                    f"(allowed from: {', '.join(sorted(allowed))})"
                )
            before = run.status
            now = _now()
            run.status, run.status_reason, run.updated_at = status, reason, now
            if status != RunStatus.RUNNING:
                leases.release(run)  # back to nobody; claimable on start
            tx.add_transition(
                TransitionRecord(run_id, "status", run.next_epoch, before, status, reason, now)
            )
            tx.save_run()
        self._publish("status", run, before=before, status=status, reason=reason)
        return self._public(run)

    def swap_policy(self, run_id: str, spec: PolicySpec) -> RunPublic:
        """Replace the run's policy; it takes over at the run's current task and epoch."""
        spec = _policy_spec.validate_python(spec)
        with self._transaction(run_id) as tx:
            run = tx.run
            if run.status in {RunStatus.FINISHED, RunStatus.FAILED}:
                raise InvalidRunState(f"run {run_id} is {run.status}: its policy is final")
            before_kind = run.spec["policy"]["kind"]
            run.spec["policy"] = spec.model_dump(mode="json")
            policy = self._policy(run)
            state = policy.initial_state(run.current_task, run.next_epoch)
            now = _now()
            reason = f"policy {before_kind} -> {spec.kind}"
            tx.add_transition(
                TransitionRecord(
                    run_id, "policy", run.next_epoch, before_kind, spec.kind, reason, now
                )
            )
            if state.task_id != run.current_task:
                tx.add_transition(
                    TransitionRecord(
                        run_id,
                        "task",
                        run.next_epoch,
                        str(run.current_task),
                        str(state.task_id),
                        f"{reason} moved the task",
                        now,
                    )
                )
            run.policy_state = state.model_dump(mode="json")
            run.current_task = state.task_id
            run.updated_at = now
            tx.save_run()
        self._publish("policy", run, policy=spec.model_dump(mode="json"), task_id=run.current_task)
        return self._public(run)

    # -- worker leases (the rules are in service/leases.py) ----------------------------

    def claim_run(self, request: ClaimRequest) -> ClaimReply:
        """Give the oldest started run nobody (alive) holds to `request.worker`."""
        now = _now()
        for candidate in self.storage.list_runs(RunStatus.RUNNING):
            if not leases.claimable(candidate, request, now):
                continue
            with self._transaction(candidate.id) as tx:
                run = tx.run
                if not leases.claimable(run, request, now):
                    continue  # another worker was faster
                before = run.holder
                reason = leases.take(run, request.worker, now, self.lease)
                tx.add_transition(
                    TransitionRecord(
                        run.id, "lease", run.next_epoch, before or "", request.worker, reason, now
                    )
                )
                tx.save_run()
            self._publish("lease", run, worker=request.worker, before=before, reason=reason)
            return ClaimReply(grant=self._grant(run))
        return ClaimReply(grant=None)

    def heartbeat(self, beat: Heartbeat) -> LeaseGrant:
        """Renew the holder's lease (and note where its checkpoint lives)."""
        with self._transaction(beat.run_id) as tx:
            run = tx.run
            leases.require_holder(run, beat.worker)
            leases.renew(run, _now(), self.lease)
            if beat.checkpoint_uri is not None:
                run.checkpoint_uri = beat.checkpoint_uri
            tx.save_run()
        return self._grant(run)

    def release_run(self, beat: Heartbeat) -> RunPublic:
        """The holder gives the run back (it stops, or shuts down cleanly)."""
        with self._transaction(beat.run_id) as tx:
            run = tx.run
            if run.holder == beat.worker:
                leases.release(run)
                if beat.checkpoint_uri is not None:
                    run.checkpoint_uri = beat.checkpoint_uri
                tx.add_transition(
                    TransitionRecord(
                        run.id, "lease", run.next_epoch, beat.worker, "", "released", _now()
                    )
                )
                tx.save_run()
        return self._public(run)

    def workers(self) -> list[WorkerPublic]:
        """Every worker holding a run, with its last heartbeat."""
        return leases.workers(self.storage.list_runs(), _now())

    def _grant(self, run: RunRecord) -> LeaseGrant:
        assert run.holder is not None and run.lease_expires_at is not None
        return LeaseGrant(
            run=self._public(run),
            worker=run.holder,
            expires_at=run.lease_expires_at,
            lease_seconds=self.lease.total_seconds(),
            checkpoint_uri=run.checkpoint_uri,
        )

    # -- reporting -------------------------------------------------------------------

    def record_epoch(self, summary: EpochSummary) -> Assignment:
        """Record one epoch and decide the next task. Idempotent per (run, epoch)."""
        with self._transaction(summary.run_id) as tx:
            run = tx.run
            self._check_task(run, summary.task_id)
            leases.check_reporter(run, summary.worker)
            if summary.epoch < run.next_epoch:
                return self._duplicate_epoch(tx.epoch(summary.epoch), summary)
            if summary.epoch > run.next_epoch:
                raise EpochOutOfOrder(
                    f"run {run.id} expects epoch {run.next_epoch}, got {summary.epoch}"
                )
            if run.status not in _REPORTABLE:
                hint = " (start it first)" if run.status == RunStatus.CREATED else ""
                raise InvalidRunState(f"run {run.id} is {run.status}{hint}")

            metrics = RunningMetrics.from_json(run.spec["cost_limit"], run.metrics_state)
            epoch_metrics = metrics.add_epoch(summary.episodes)
            outcome = EpochOutcome(
                epoch=summary.epoch,
                task_id=summary.task_id,
                episodes=epoch_metrics.episodes,
                goals=epoch_metrics.goals,
                mean_cost=epoch_metrics.mean_cost,
                mean_return=epoch_metrics.mean_return,
                ma_return=epoch_metrics.ma_return,
                ma_cost=epoch_metrics.ma_cost,
                regret=epoch_metrics.regret,
                learner=summary.learner,
            )
            policy = self._policy(run)
            decision = policy.decide(policy.load_state(run.policy_state), outcome)
            next_task = decision.state.task_id
            target = run.curriculum["target_task"]
            if not 0 <= next_task <= target:
                raise RuntimeError(f"policy chose task {next_task} outside 0..{target}")

            now = _now()
            before_status = run.status
            run.next_epoch = summary.epoch + 1
            reason = decision.reason
            if run.status == RunStatus.RUNNING and run.next_epoch >= run.spec["epoch_budget"]:
                run.status = RunStatus.FINISHED
                run.status_reason = f"epoch budget of {run.spec['epoch_budget']} reached"
                tx.add_transition(
                    TransitionRecord(
                        run.id,
                        "status",
                        run.next_epoch,
                        before_status,
                        run.status,
                        run.status_reason,
                        now,
                    )
                )
            if next_task != summary.task_id:
                tx.add_transition(
                    TransitionRecord(
                        run.id,
                        "task",
                        run.next_epoch,
                        str(summary.task_id),
                        str(next_task),
                        reason,
                        now,
                    )
                )
            if run.holder is not None:  # the report is the holder's heartbeat
                if run.status == RunStatus.RUNNING:
                    leases.renew(run, now, self.lease)
                else:
                    leases.release(run)
            run.policy_state = decision.state.model_dump(mode="json")
            run.metrics_state = metrics.to_json()
            run.current_task = next_task
            run.last_trained_task = summary.task_id
            run.updated_at = run.last_report_at = now
            if run.status == RunStatus.RUNNING:
                run.status_reason = reason
            assignment = self._assignment(run, evaluate=self._evaluation_due(run, summary.epoch))
            tx.add_epoch(
                EpochRecord(
                    run_id=run.id,
                    epoch=summary.epoch,
                    task_id=summary.task_id,
                    summary=summary.model_dump(mode="json"),
                    metrics={
                        "episodes": epoch_metrics.episodes,
                        "goals": epoch_metrics.goals,
                        "epoch_cost": epoch_metrics.mean_cost,
                        "epoch_return": epoch_metrics.mean_return,
                        "ma_return": epoch_metrics.ma_return,
                        "ma_cost": epoch_metrics.ma_cost,
                        "regret": epoch_metrics.regret,
                        "reason": reason,
                    },
                    policy_state=policy.describe(decision.state),
                    assignment=assignment.model_dump(mode="json"),
                    recorded_at=now,
                )
            )
            tx.save_run()

        self._publish(
            "epoch",
            run,
            task_id=summary.task_id,
            next_task=next_task,
            ma_return=epoch_metrics.ma_return,
            ma_cost=epoch_metrics.ma_cost,
            regret=epoch_metrics.regret,
        )
        if next_task != summary.task_id:
            self._publish("task", run, before=summary.task_id, task_id=next_task, reason=reason)
        if run.status != before_status:
            self._publish(
                "status", run, before=before_status, status=run.status, reason=run.status_reason
            )
        return assignment

    @staticmethod
    def _duplicate_epoch(stored: EpochRecord | None, summary: EpochSummary) -> Assignment:
        if stored is None:  # cannot happen while history is append-only
            raise RuntimeError(f"epoch {summary.epoch} of run {summary.run_id} is missing")
        # the same epoch re-sent by the worker that took the run over is the same data
        if _without_worker(stored.summary) != _without_worker(summary.model_dump(mode="json")):
            raise StaleSummary(
                f"epoch {summary.epoch} of run {summary.run_id} was already recorded with "
                "different content"
            )
        return Assignment.model_validate(stored.assignment)

    def record_evaluation(self, summary: EvaluationSummary) -> EvaluationAck:
        """Record deterministic episodes on the target task. Idempotent per (run, epoch)."""
        with self._transaction(summary.run_id) as tx:
            run = tx.run
            self._check_task(run, summary.task_id)
            target = run.curriculum["target_task"]
            if summary.task_id != target:
                raise InvalidInput(
                    f"evaluations are on the target task {target}, not {summary.task_id}"
                )
            if summary.epoch >= run.next_epoch:
                raise EpochOutOfOrder(
                    f"evaluation after epoch {summary.epoch}, but run {run.id} has recorded "
                    f"{run.next_epoch} epochs"
                )
            if run.status == RunStatus.CREATED:
                raise InvalidRunState(f"run {run.id} is created (start it first)")
            count = len(summary.episodes)
            mean_return = sum(e.ret for e in summary.episodes) / count
            mean_cost = sum(e.cost for e in summary.episodes) / count
            stored = tx.evaluation(summary.epoch)
            if stored is not None and stored.summary != summary.model_dump(mode="json"):
                raise StaleSummary(
                    f"evaluation after epoch {summary.epoch} of run {run.id} was already "
                    "recorded with different content"
                )
            ack = EvaluationAck(
                run_id=run.id,
                epoch=summary.epoch,
                mean_return=mean_return,
                mean_cost=mean_cost,
                duplicate=stored is not None,
            )
            if ack.duplicate:
                return ack
            tx.add_evaluation(
                EvaluationRecord(
                    run.id,
                    summary.epoch,
                    summary.task_id,
                    summary.model_dump(mode="json"),
                    mean_return,
                    mean_cost,
                    _now(),
                )
            )
        self._publish(
            "evaluation",
            run,
            after_epoch=summary.epoch,
            mean_return=mean_return,
            mean_cost=mean_cost,
        )
        return ack

    def current_assignment(self, run_id: str) -> Assignment:
        """What a (re)starting trainer should train next."""
        run = self._load(run_id)
        if run.status == RunStatus.CREATED:
            raise InvalidRunState(f"run {run_id} is created (start it first)")
        last = run.next_epoch - 1
        evaluate = last >= 0 and self._evaluation_due(run, last)
        if evaluate:
            evaluate = all(e.epoch != last for e in self.storage.evaluations(run_id))
        return self._assignment(run, evaluate=evaluate)

    def progression(self, run_id: str) -> Progression:
        run = self._load(run_id)
        points = []
        for record in self.storage.epochs(run_id):
            stored = StoredEpochMetrics.from_stored(record.epoch, record.task_id, record.metrics)
            learner = record.summary.get("learner") or {}
            points.append(
                ProgressionPoint(
                    **asdict(stored),
                    next_task=record.assignment["task_id"],
                    lagrange_multiplier=learner.get("lagrange_multiplier"),
                    learning_rate=learner.get("learning_rate"),
                    policy_state=record.policy_state,
                    recorded_at=record.recorded_at,
                )
            )
        transitions = [
            Transition(
                kind=t.kind, epoch=t.epoch, before=t.before, after=t.after, reason=t.reason, at=t.at
            )
            for t in self.storage.transitions(run_id)
        ]
        return Progression(
            run_id=run.id,
            cost_limit=run.spec["cost_limit"],
            target_task=run.curriculum["target_task"],
            points=points,
            evaluations=self._evaluation_points(run_id),
            transitions=transitions,
        )

    def evaluations(self, run_id: str) -> list[EvaluationPoint]:
        """The run's evaluations on its target task, in order."""
        self._load(run_id)
        return self._evaluation_points(run_id)

    def _evaluation_points(self, run_id: str) -> list[EvaluationPoint]:
        return [
            EvaluationPoint(
                epoch=e.epoch,
                task_id=e.task_id,
                mean_return=e.mean_return,
                mean_cost=e.mean_cost,
                goal_rate=sum(ep["goal_reached"] for ep in e.summary["episodes"])
                / len(e.summary["episodes"]),
                episodes=len(e.summary["episodes"]),
                recorded_at=e.recorded_at,
            )
            for e in self.storage.evaluations(run_id)
        ]

    def metric_columns(self, run_id: str, since_epoch: int = 0) -> list[StoredEpochMetrics]:
        """The stored per-epoch metrics from `since_epoch` on (dashboards; no summaries)."""
        self._load(run_id)
        return [
            StoredEpochMetrics.from_stored(epoch, task_id, metrics)
            for epoch, task_id, metrics in self.storage.epoch_metrics(run_id, since_epoch)
        ]

    def competence(self, run_id: str) -> dict[str, Any]:
        """The policy's description of its current state (e.g. successes vs kappa, probs)."""
        run = self._load(run_id)
        policy = self._policy(run)
        return policy.describe(policy.load_state(run.policy_state))

    def health(self) -> dict[str, str]:
        self.storage.ping()
        return {"storage": "ok"}

    # -- helpers ---------------------------------------------------------------------

    def _load(self, run_id: str) -> RunRecord:
        run = self.storage.get_run(run_id)
        if run is None:
            raise RunNotFound(f"no run {run_id!r}")
        return run

    @contextmanager
    def _transaction(self, run_id: str) -> Iterator[RunTransaction]:
        with self.storage.transaction(run_id) as tx:
            if tx is None:
                raise RunNotFound(f"no run {run_id!r}")
            yield tx

    @staticmethod
    def _check_task(run: RunRecord, task_id: int) -> None:
        num_tasks = len(run.curriculum["tasks"])
        if task_id >= num_tasks:
            raise UnknownTask(f"task {task_id} is not a task of run {run.id} (0..{num_tasks - 1})")

    @staticmethod
    def _policy(run: RunRecord) -> BasePolicy[Any, Any]:
        spec = _policy_spec.validate_python(run.spec["policy"])
        context = CurriculumContext(
            num_tasks=len(run.curriculum["tasks"]),
            target_task=run.curriculum["target_task"],
            cost_limit=run.spec["cost_limit"],
            seed=run.spec["seed"],
        )
        return make_policy(spec, context)

    @staticmethod
    def _evaluation_due(run: RunRecord, epoch: int) -> bool:
        every = run.spec["eval_every"]
        return every > 0 and run.spec["eval_episodes"] > 0 and (epoch + 1) % every == 0

    @staticmethod
    def _assignment(run: RunRecord, evaluate: bool) -> Assignment:
        changed = run.last_trained_task is not None and run.current_task != run.last_trained_task
        on_change = run.spec["on_task_change"]
        return Assignment(
            run_id=run.id,
            epoch=run.next_epoch,
            task_id=run.current_task,
            task_changed=changed,
            reset_lr=changed and on_change["reset_lr"],
            keep_multiplier=(not changed) or on_change["keep_multiplier"],
            stop=run.status in _STOPPED_STATES,
            status=run.status,
            reason=run.status_reason,
            evaluate=evaluate,
        )

    def _public(self, run: RunRecord) -> RunPublic:
        metrics = RunningMetrics.from_json(run.spec["cost_limit"], run.metrics_state)
        return RunPublic(
            schema_version=SCHEMA_VERSION,
            id=run.id,
            name=run.name,
            status=run.status,
            spec=RunCreate.model_validate(run.spec),
            curriculum_tasks=[task["name"] for task in run.curriculum["tasks"]],
            target_task=run.curriculum["target_task"],
            current_task=run.current_task,
            next_epoch=run.next_epoch,
            ma_return=metrics.ma_return,
            ma_cost=metrics.ma_cost,
            regret=metrics.regret,
            episodes=metrics.episodes,
            status_reason=run.status_reason,
            created_at=run.created_at,
            updated_at=run.updated_at,
            last_report_at=run.last_report_at,
            holder=run.holder,
            lease_expires_at=run.lease_expires_at,
            heartbeat_at=run.heartbeat_at,
            checkpoint_uri=run.checkpoint_uri,
        )
