"""Raw env speed: our curriculum task env beside stock SafetyPointGoal1-v0.

Random actions, resets included (an episode ends at the goal or after 1000 steps). Also
prints reset times with and without a model rebuild (stock rebuilds at every reset) and
the Point robot's top speed, which the cost estimates of the curricula assume.

    python -m bench.env_speed [--steps 20000]
"""

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np
from rich.console import Console
from rich.table import Table

from schemas import TaskSpec
from schemas.catalog import load_curricula
from trainer_client.compat import import_safety_gymnasium
from trainer_client.envs import TaskEnv, make_task_env


def steps_per_second(env: object, steps: int, seed: int = 0) -> tuple[float, int]:
    """Random-action steps per second over `steps` steps, and how many resets that took."""
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1, 1, size=(steps, 2))
    env.reset(seed=seed)
    resets = 0
    start = time.perf_counter()
    for action in actions:
        _, _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
            resets += 1
    return steps / (time.perf_counter() - start), resets


def timed(action: Callable[[], object], repeats: int) -> float:
    """Median seconds of `action`."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        action()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def top_speed(task: TaskSpec) -> float:
    """Metres per step at full forward action, steady state (300 steps from rest)."""
    env = make_task_env(task)
    env.reset(options={"start": (3.0, 2.0, 0.0)})
    positions = [env.task.agent.pos[:2].copy()]
    for _ in range(300):
        env.step(np.array([1.0, 0.0]))
        positions.append(env.task.agent.pos[:2].copy())
    return float(np.max(np.linalg.norm(np.diff(positions, axis=0), axis=1)))


def main(steps: int) -> None:
    curriculum = load_curricula()["main"]
    target, reach = curriculum.tasks[curriculum.target], curriculum.tasks[0]
    ours = make_task_env(target, seed=0)
    ours_rate, ours_resets = steps_per_second(ours, steps)
    in_place = timed(ours.reset, 200)

    def switch_and_reset(env: TaskEnv) -> None:
        env.set_task(reach if env.task_spec is target else target)
        env.reset()

    rebuild = timed(lambda: switch_and_reset(ours), 6)
    starry = TaskEnv(target, starry_sky=True)
    starry.reset()
    starry_rebuild = timed(lambda: switch_and_reset(starry), 3)

    stock = import_safety_gymnasium().make("SafetyPointGoal1-v0")
    stock_steps = max(2000, steps // 5)
    stock_rate, stock_resets = steps_per_second(stock, stock_steps)
    stock_reset = timed(stock.reset, 3)

    speed = Table(title="Steps/s, random actions, resets included")
    for column in ("env", "steps/s", "steps", "resets"):
        speed.add_column(column, justify="right")
    name = f"{curriculum.name}/{target.name} ({len(target.layout.hazards)} hazards)"
    speed.add_row(name, f"{ours_rate:.0f}", str(steps), str(ours_resets))
    speed.add_row("SafetyPointGoal1-v0", f"{stock_rate:.0f}", str(stock_steps), str(stock_resets))

    resets = Table(title="Reset, median ms")
    resets.add_column("what")
    resets.add_column("ms", justify="right")
    resets.add_row("ours, same layout (model reused)", f"{in_place * 1e3:.2f}")
    resets.add_row("ours, new layout (rebuild, plain sky)", f"{rebuild * 1e3:.1f}")
    resets.add_row("ours, new layout (rebuild, star skybox)", f"{starry_rebuild * 1e3:.0f}")
    resets.add_row("stock SafetyPointGoal1-v0 (rebuild)", f"{stock_reset * 1e3:.0f}")

    console = Console()
    console.print(speed)
    console.print(resets)
    console.print(f"Point robot top speed: {top_speed(reach):.4f} m/step at full forward action")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000)
    main(parser.parse_args().steps)
