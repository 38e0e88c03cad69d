"""From an experiment spec to teacher runs and worker commands.

Every run carries the labels experiment, variant, algo, target and seed, so the runs of an
experiment are found again on the teacher (`GET /runs?label=experiment=NAME`) by whoever
asks: a re-started `experiment run`, `experiment report`, or a cluster job.
"""

import shlex
from dataclasses import dataclass

from schemas import RunCreate
from service.experiments.spec import ExperimentSpec

RunKey = tuple[str, str, int, int]
"""(variant, algo, target, seed): one cell of the experiment grid."""


@dataclass(frozen=True)
class PlannedRun:
    """One cell of the grid and the run that trains it."""

    variant: str
    algo: str
    target: int
    seed: int
    create: RunCreate

    @property
    def key(self) -> RunKey:
        return (self.variant, self.algo, self.target, self.seed)

    @property
    def name(self) -> str:
        return self.create.name or ""


def labels_for(experiment: str, key: RunKey) -> dict[str, str]:
    variant, algo, target, seed = key
    return {
        "experiment": experiment,
        "variant": variant,
        "algo": algo,
        "target": str(target),
        "seed": str(seed),
    }


def key_of(labels: dict[str, str]) -> RunKey | None:
    """The grid cell a run's labels name; None for runs not made by the planner."""
    try:
        return (labels["variant"], labels["algo"], int(labels["target"]), int(labels["seed"]))
    except (KeyError, ValueError):
        return None


def plan_runs(spec: ExperimentSpec) -> list[PlannedRun]:
    """Every run of the experiment, ordered seed-major so partial results stay comparable."""
    variants = spec.all_variants()
    cells: list[tuple[str, str]] = [(v.name, a) for a in spec.algorithms for v in variants]
    cells += [(spec.baseline_variant, a) for a in spec.reference_algorithms]
    planned = []
    for seed in spec.seeds:
        for target in spec.targets:
            for variant_name, algo in cells:
                variant = spec.variant(variant_name)
                key = (variant_name, algo, target.task, seed)
                create = RunCreate(
                    name=f"{spec.name} {variant_name} {algo} t{target.task} s{seed}",
                    curriculum=spec.curriculum,
                    target_task=target.task,
                    policy=variant.policy_spec(),
                    cost_limit=spec.cost_limit,
                    epoch_budget=target.epochs,
                    steps_per_epoch=spec.steps_per_epoch,
                    seed=seed,
                    eval_every=spec.eval_every,
                    eval_episodes=spec.eval_episodes,
                    on_task_change=variant.on_task_change,
                    labels=labels_for(spec.name, key),
                )
                planned.append(PlannedRun(variant_name, algo, target.task, seed, create))
    return planned


def worker_command(
    run_id: str, zenoh: str, checkpoints: str, program: tuple[str, ...] = ("safestep",)
) -> list[str]:
    """The trainer worker of one run (it resumes from its checkpoint when restarted)."""
    return [
        *program,
        "train",
        "--run",
        run_id,
        "--transport",
        "zenoh",
        "--teacher",
        zenoh,
        "--checkpoints",
        checkpoints,
    ]


def shell_commands(runs: list[tuple[PlannedRun, str]], zenoh: str, checkpoints: str) -> str:
    """One worker command per line, single-threaded, ready for any job launcher."""
    lines = ["# one line per run; OMP/MKL threads 1: each worker uses one core"]
    for planned, run_id in runs:
        command = shlex.join(worker_command(run_id, zenoh, checkpoints))
        lines.append(f"OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 {command}  # {planned.name}")
    return "\n".join(lines) + "\n"


def slurm_script(
    experiment: str,
    runs: list[tuple[PlannedRun, str]],
    zenoh: str,
    checkpoints: str,
    max_restarts: int,
    hours: int = 24,
) -> str:
    """A Slurm array job: task i trains run i; a crashed worker is retried and resumes.

    `checkpoints` must be on a file system every node sees, so a retried or requeued
    task finds its checkpoint.
    """
    ids = " ".join(run_id for _, run_id in runs)
    names = "\n".join(f"#   {i}: {run_id} {p.name}" for i, (p, run_id) in enumerate(runs))
    command = shlex.join(worker_command("$RUN", zenoh, checkpoints)).replace("'$RUN'", '"$RUN"')
    return f"""#!/bin/bash
#SBATCH --job-name=safestep-{experiment}
#SBATCH --array=0-{len(runs) - 1}
#SBATCH --cpus-per-task=1
#SBATCH --mem=2G
#SBATCH --time={hours}:00:00
#SBATCH --requeue
#SBATCH --output=safestep-{experiment}-%a.log
# Runs of experiment {experiment}, all reporting to the teacher at {zenoh}:
{names}
set -u
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
RUNS=({ids})
RUN=${{RUNS[$SLURM_ARRAY_TASK_ID]}}
for attempt in $(seq 0 {max_restarts}); do
  {command} && exit 0
  echo "worker for run $RUN exited with $?, attempt $attempt; resuming" >&2
  sleep 10
done
exit 1
"""


def describe_policy(create: RunCreate) -> str:
    """A short human description of a run's policy (static: the switches it will reach)."""
    policy = create.policy.model_dump(mode="json")
    kind = policy.pop("kind")
    if kind == "static":
        target = create.target_task or 0
        epochs = [e for e in policy["switch_epochs"][:target] if e < create.epoch_budget]
        return f"static, switches at {', '.join(map(str, epochs)) or 'none'}"
    params = ", ".join(f"{k} {v}" for k, v in policy.items())
    return f"{kind} ({params})" if params else kind


def describe_task_change(create: RunCreate) -> str:
    change = create.on_task_change
    lr = "reset lr" if change.reset_lr else "keep lr"
    multiplier = "keep multiplier" if change.keep_multiplier else "reset multiplier"
    return f"{lr}, {multiplier}"
