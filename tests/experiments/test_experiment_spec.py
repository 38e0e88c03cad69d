"""Experiment specs and plans: the shipped YAMLs, grid expansion, scaling, cluster scripts."""

from pathlib import Path

import pytest

from service.experiments.plan import (
    describe_policy,
    key_of,
    plan_runs,
    shell_commands,
    slurm_script,
)
from service.experiments.spec import (
    ExperimentSpec,
    SpecError,
    load_spec,
    scale_switch_epochs,
)
from tests.conftest import ROOT

EXPERIMENTS = ROOT / "experiments"


@pytest.mark.parametrize("path", sorted(EXPERIMENTS.glob("*.yaml")), ids=lambda p: p.name)
def test_shipped_specs_are_valid_and_plan(path: Path) -> None:
    spec = load_spec(path)
    planned = plan_runs(spec)
    assert planned
    assert len({p.key for p in planned}) == len(planned), "one run per grid cell"
    for p in planned:
        assert p.create.labels["experiment"] == spec.name
        assert key_of(p.create.labels) == p.key
        assert p.create.labels["algo"] == p.algo


def test_smoke_is_the_tests_scale() -> None:
    spec = load_spec(EXPERIMENTS / "smoke.yaml")
    assert len(spec.algorithms) == 1 and len(spec.all_variants()) == 2
    assert spec.seeds == [0] and [t.epochs for t in spec.targets] == [3]


def test_small_scales_the_static_schedule_to_its_budget() -> None:
    spec = load_spec(EXPERIMENTS / "small.yaml")
    planned = plan_runs(spec)
    assert len(planned) == 3 * 3
    static = next(p for p in planned if p.variant == "static")
    assert static.create.policy.switch_epochs[:3] == [5, 10, 20]
    assert describe_policy(static.create) == "static, switches at 5, 10, 20"
    assert {p.create.epoch_budget for p in planned} == {100}


def test_thesis_headline_spec_matches_spec_section_10() -> None:
    spec = load_spec(EXPERIMENTS / "thesis-task4.yaml")
    assert [(t.task, t.epochs) for t in spec.targets] == [(4, 500)]
    assert len(spec.seeds) == 10 and "PPOLag" in spec.algorithms
    static = next(p for p in plan_runs(spec) if p.variant == "static")
    assert describe_policy(static.create) == "static, switches at 10, 20, 40, 100"


def test_grid_expands_beta_kappa_and_references_run_the_baseline_only() -> None:
    spec = ExperimentSpec.model_validate(
        {
            "name": "grid",
            "targets": [{"task": 6, "epochs": 30}, {"task": 2, "epochs": 10}],
            "algorithms": ["PPOLag"],
            "reference_algorithms": ["PPO"],
            "variants": [
                {"name": "baseline", "policy": {"kind": "baseline"}},
                {
                    "name": "adaptive",
                    "policy": {"kind": "adaptive"},
                    "grid": {"beta": [0.5, 1.0, 1.5], "kappa": [5, 10, 20]},
                },
            ],
            "seeds": 2,
        }
    )
    names = [v.name for v in spec.all_variants()]
    assert len(names) == 1 + 9 and "adaptive-beta0.5-kappa20" in names
    planned = plan_runs(spec)
    assert len(planned) == 2 * 2 * (10 + 1)
    assert {p.variant for p in planned if p.algo == "PPO"} == {"baseline"}
    strict = next(p for p in planned if p.variant == "adaptive-beta0.5-kappa20")
    assert (strict.create.policy.beta, strict.create.policy.kappa) == (0.5, 20)
    assert [p.seed for p in planned[: len(planned) // 2]] == [0] * (len(planned) // 2)


def test_scaling_keeps_switch_epochs_increasing() -> None:
    assert scale_switch_epochs([10, 20, 40, 100, 300, 700], 0.5) == [5, 10, 20, 50, 150, 350]
    assert scale_switch_epochs([10, 20, 40], 0.01) == [1, 2, 3]


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"variants": [{"name": "x", "policy": {"kind": "nope"}}]}, "kind"),
        ({"seeds": [1, 1]}, "duplicates"),
        ({"unknown": 1}, "unknown"),
        (
            {"variants": [{"name": "b", "policy": {"kind": "baseline"}, "switch_scale": 2}]},
            "static",
        ),
    ],
)
def test_invalid_specs_are_refused_with_a_reason(
    tmp_path: Path, change: dict, message: str
) -> None:
    import yaml

    data = yaml.safe_load((EXPERIMENTS / "smoke.yaml").read_text()) | change
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(SpecError, match=message):
        load_spec(path)


def test_cluster_commands_point_every_worker_at_one_teacher() -> None:
    spec = load_spec(EXPERIMENTS / "small.yaml")
    runs = [(p, f"run{i:02d}") for i, p in enumerate(plan_runs(spec))]
    commands = shell_commands(runs, "tcp/teacher:7447", "/shared/ckpt").splitlines()[1:]
    assert len(commands) == 9
    assert all("--teacher tcp/teacher:7447" in c and "OMP_NUM_THREADS=1" in c for c in commands)
    script = slurm_script(spec.name, runs, "tcp/teacher:7447", "/shared/ckpt", max_restarts=3)
    assert "#SBATCH --array=0-8" in script
    assert "RUNS=(run00 run01 run02 run03 run04 run05 run06 run07 run08)" in script
    assert '--run "$RUN"' in script and "seq 0 3" in script
