"""The application core on a real SQLite file: lifecycle, reporting rules, restart."""

import time
from pathlib import Path

import pytest
from pydantic import ValidationError

from schemas import (
    AdaptivePolicySpec,
    BaselinePolicySpec,
    CurriculumSpec,
    EpisodeStats,
    EpochSummary,
    EvaluationSummary,
    RunCreate,
    StaticPolicySpec,
    TaskSpec,
)
from schemas.lease import ClaimRequest, Heartbeat
from service.errors import (
    EpochOutOfOrder,
    InvalidInput,
    InvalidRunState,
    LeaseLost,
    RunNotFound,
    StaleSummary,
    UnknownCurriculum,
    UnknownTask,
)
from service.storage import SqlStorage
from service.teacher import TeacherService

SEVEN = CurriculumSpec(name="seven", tasks=[TaskSpec(id=i, name=f"task{i}") for i in range(7)])


def open_teacher(path: Path) -> TeacherService:
    return TeacherService(SqlStorage(f"sqlite:///{path}"), {"seven": SEVEN})


@pytest.fixture
def teacher(tmp_path: Path) -> TeacherService:
    service = open_teacher(tmp_path / "teacher.db")
    yield service
    service.storage.close()


def good_epoch(run_id: str, epoch: int, task: int, cost: float = 1.0) -> EpochSummary:
    episodes = [EpisodeStats(ret=5.0, cost=cost, length=400, goal_reached=True)] * 2
    return EpochSummary(run_id=run_id, epoch=epoch, task_id=task, env_steps=1000, episodes=episodes)


def started(teacher: TeacherService, **spec: object) -> str:
    run = teacher.create_run(RunCreate(curriculum="seven", **spec))
    teacher.start_run(run.id)
    return run.id


def test_lifecycle_and_its_refusals(teacher: TeacherService) -> None:
    run = teacher.create_run(RunCreate(curriculum="seven"))
    assert run.status == "created" and run.current_task == 0 and run.target_task == 6
    with pytest.raises(InvalidRunState, match="start it first"):
        teacher.record_epoch(good_epoch(run.id, 0, 0))
    with pytest.raises(InvalidRunState):
        teacher.current_assignment(run.id)
    assert teacher.start_run(run.id).status == "running"
    with pytest.raises(InvalidRunState, match="cannot become running"):
        teacher.start_run(run.id)
    assert teacher.stop_run(run.id).status == "stopped"
    assert teacher.current_assignment(run.id).stop
    assert teacher.start_run(run.id).status == "running"
    with pytest.raises(InvalidRunState, match="stop it before deleting"):
        teacher.delete_run(run.id)
    teacher.stop_run(run.id)
    teacher.delete_run(run.id)
    with pytest.raises(RunNotFound):
        teacher.get_run(run.id)


def test_unknown_things_are_named(teacher: TeacherService) -> None:
    with pytest.raises(UnknownCurriculum, match="known: seven"):
        teacher.create_run(RunCreate(curriculum="nope"))
    with pytest.raises(UnknownTask):
        teacher.create_run(RunCreate(curriculum="seven", target_task=7))
    run_id = started(teacher)
    with pytest.raises(UnknownTask, match=r"0\.\.6"):
        teacher.record_epoch(good_epoch(run_id, 0, 7))
    with pytest.raises(RunNotFound):
        teacher.record_epoch(good_epoch("missing", 0, 0))


def test_duplicate_report_is_counted_once_with_the_same_answer(teacher: TeacherService) -> None:
    run_id = started(teacher, policy=AdaptivePolicySpec(kappa=2))
    first = teacher.record_epoch(good_epoch(run_id, 0, 0))
    again = teacher.record_epoch(good_epoch(run_id, 0, 0))
    assert again == first
    teacher.record_epoch(good_epoch(run_id, 1, 0))
    assert teacher.record_epoch(good_epoch(run_id, 0, 0)) == first  # still, later on
    run = teacher.get_run(run_id)
    assert run.next_epoch == 2 and run.episodes == 4
    assert len(teacher.progression(run_id).points) == 2


def test_out_of_order_and_conflicting_reports_change_nothing(teacher: TeacherService) -> None:
    run_id = started(teacher)
    teacher.record_epoch(good_epoch(run_id, 0, 0))
    before = teacher.progression(run_id)
    with pytest.raises(EpochOutOfOrder, match="expects epoch 1, got 3"):
        teacher.record_epoch(good_epoch(run_id, 3, 0))
    with pytest.raises(StaleSummary):
        teacher.record_epoch(good_epoch(run_id, 0, 0, cost=2.0))
    assert teacher.progression(run_id) == before
    assert teacher.get_run(run_id).next_epoch == 1


def test_bad_values_never_reach_the_core() -> None:
    for bad in ({"cost": float("nan")}, {"cost": -1.0}, {"ret": float("inf")}, {"length": 0}):
        fields = {"ret": 1.0, "cost": 1.0, "length": 10, "goal_reached": True, **bad}
        with pytest.raises(ValidationError):
            EpisodeStats(**fields)
    with pytest.raises(ValidationError):
        EpochSummary(run_id="r", epoch=-1, task_id=0, env_steps=1, episodes=[])


def test_static_schedule_and_flags_on_task_change(teacher: TeacherService) -> None:
    run_id = started(
        teacher,
        policy=StaticPolicySpec(switch_epochs=[2, 4]),
        on_task_change={"reset_lr": False, "keep_multiplier": False},
    )
    answers = [teacher.record_epoch(good_epoch(run_id, e, t)) for e, t in enumerate([0, 0, 1])]
    assert [a.task_id for a in answers] == [0, 1, 1]
    assert [a.task_changed for a in answers] == [False, True, False]
    assert (answers[1].reset_lr, answers[1].keep_multiplier) == (False, False)
    transitions = [t for t in teacher.progression(run_id).transitions if t.kind == "task"]
    assert [(t.epoch, t.before, t.after) for t in transitions] == [(2, "0", "1")]


def test_budget_finishes_the_run_and_asks_a_final_evaluation(teacher: TeacherService) -> None:
    run_id = started(teacher, epoch_budget=4, eval_every=2, eval_episodes=1)
    answers = [teacher.record_epoch(good_epoch(run_id, e, 0)) for e in range(4)]
    assert [a.evaluate for a in answers] == [False, True, False, True]
    assert answers[-1].stop and answers[-1].status == "finished"
    assert "budget" in answers[-1].reason
    with pytest.raises(InvalidRunState):
        teacher.record_epoch(good_epoch(run_id, 4, 0))
    evaluation = EvaluationSummary(
        run_id=run_id,
        epoch=3,
        task_id=6,
        episodes=[EpisodeStats(ret=2, cost=4, length=1000, goal_reached=False)],
    )
    ack = teacher.record_evaluation(evaluation)
    assert (ack.mean_return, ack.mean_cost, ack.duplicate) == (2, 4, False)
    assert teacher.record_evaluation(evaluation).duplicate
    with pytest.raises(InvalidInput, match="target task 6"):
        teacher.record_evaluation(evaluation.model_copy(update={"task_id": 0}))
    with pytest.raises(EpochOutOfOrder):
        teacher.record_evaluation(evaluation.model_copy(update={"epoch": 4}))
    with pytest.raises(StaleSummary):
        teacher.record_evaluation(
            evaluation.model_copy(update={"episodes": evaluation.episodes * 2})
        )
    assert len(teacher.progression(run_id).evaluations) == 1


def test_swapping_the_policy_mid_run(teacher: TeacherService) -> None:
    run_id = started(teacher, policy=AdaptivePolicySpec(kappa=1))
    for epoch in range(3):
        assignment = teacher.record_epoch(good_epoch(run_id, epoch, epoch))
    assert assignment.task_id == 3
    run = teacher.swap_policy(run_id, BaselinePolicySpec())
    assert run.current_task == 6 and run.spec.policy.kind == "baseline"
    assignment = teacher.current_assignment(run_id)
    assert assignment.task_id == 6 and assignment.task_changed
    # the trainer was already training task 3: its report is accepted as what it trained
    answer = teacher.record_epoch(good_epoch(run_id, 3, 3))
    assert answer.task_id == 6 and answer.task_changed
    kinds = [t.kind for t in teacher.progression(run_id).transitions]
    assert kinds.count("policy") == 1


def test_restarted_teacher_continues_exactly(tmp_path: Path) -> None:
    """Two teachers on the same file, one closed mid-run, give one uninterrupted history."""
    path = tmp_path / "restart.db"
    reference = open_teacher(tmp_path / "reference.db")
    ref_id = started(reference, policy=AdaptivePolicySpec(kappa=2))
    first = open_teacher(path)
    run_id = started(first, policy=AdaptivePolicySpec(kappa=2))
    tasks, answers = [0, 0], []
    for epoch in range(10):
        if epoch == 5:
            first.storage.close()
            first = open_teacher(path)
        summary = good_epoch(run_id, epoch, tasks[-1])
        answer = first.record_epoch(summary)
        ref_answer = reference.record_epoch(summary.model_copy(update={"run_id": ref_id}))
        assert answer.model_dump(exclude={"run_id"}) == ref_answer.model_dump(exclude={"run_id"})
        tasks.append(answer.task_id)
        answers.append(answer)
    assert tasks[-1] == 5
    got = [p.model_dump(exclude={"recorded_at"}) for p in first.progression(run_id).points]
    want = [p.model_dump(exclude={"recorded_at"}) for p in reference.progression(ref_id).points]
    assert got == want


def test_run_list_filters_by_status_and_label(teacher: TeacherService) -> None:
    a = teacher.create_run(RunCreate(curriculum="seven", labels={"algo": "PPOLag"}))
    teacher.create_run(RunCreate(curriculum="seven", labels={"algo": "CUP"}))
    teacher.start_run(a.id)
    assert [r.id for r in teacher.list_runs(labels={"algo": "PPOLag"}).runs] == [a.id]
    assert teacher.list_runs(status="running").count == 1
    assert teacher.list_runs().count == 2


def test_events_follow_commits(teacher: TeacherService) -> None:
    events = []
    teacher.subscribe(events.append)
    run_id = started(teacher, policy=AdaptivePolicySpec(kappa=1))
    teacher.record_epoch(good_epoch(run_id, 0, 0))
    with pytest.raises(EpochOutOfOrder):
        teacher.record_epoch(good_epoch(run_id, 5, 0))
    assert [e.kind for e in events] == ["created", "status", "epoch", "task"]
    assert events[-1].data["task_id"] == 1


def test_leases_give_each_run_one_holder(tmp_path: Path) -> None:
    teacher = TeacherService(
        SqlStorage(f"sqlite:///{tmp_path / 'l.db'}"), {"seven": SEVEN}, lease_seconds=0.3
    )
    first, second = started(teacher), started(teacher, labels={"algo": "CUP"})
    grant = teacher.claim_run(ClaimRequest(worker="w1")).grant
    assert grant.run.id == first and grant.worker == "w1" and grant.checkpoint_uri is None
    assert teacher.claim_run(ClaimRequest(worker="w2", algos=["PPOLag"])).grant is None
    assert teacher.claim_run(ClaimRequest(worker="w2", algos=["CUP"])).grant.run.id == second
    assert teacher.claim_run(ClaimRequest(worker="w3")).grant is None
    teacher.heartbeat(Heartbeat(run_id=first, worker="w1", checkpoint_uri="/ckpt/a"))
    with pytest.raises(LeaseLost):
        teacher.heartbeat(Heartbeat(run_id=first, worker="w3"))
    with pytest.raises(LeaseLost, match="held by w1"):
        teacher.record_epoch(good_epoch(first, 0, 0).model_copy(update={"worker": "w3"}))
    teacher.record_epoch(good_epoch(first, 0, 0).model_copy(update={"worker": "w1"}))
    assert {w.worker: w.runs for w in teacher.workers()} == {"w1": [first], "w2": [second]}

    time.sleep(0.35)  # w1 falls silent past its lease
    takeover = teacher.claim_run(ClaimRequest(worker="w3")).grant
    assert takeover.run.id == first and takeover.checkpoint_uri == "/ckpt/a"
    with pytest.raises(LeaseLost):  # the late report of the presumed-dead worker
        teacher.record_epoch(good_epoch(first, 1, 0).model_copy(update={"worker": "w1"}))
    # the epoch w1 had already reported, re-sent by w3 from the checkpoint: same data
    again = teacher.record_epoch(good_epoch(first, 0, 0).model_copy(update={"worker": "w3"}))
    assert again.epoch == 1
    teacher.stop_run(first)
    assert teacher.get_run(first).holder is None
    teacher.storage.close()
