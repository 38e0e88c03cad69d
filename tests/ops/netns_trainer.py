"""A scripted trainer process for the multi-host test: Zenoh only, one JSON line per epoch.

Run inside a network namespace (`ip netns exec HOST python -m tests.ops.netns_trainer ...`),
so the only way to its teacher is the namespace's veth link.
"""

import argparse
import json
import time
from pathlib import Path

from schemas import Assignment, EpochSummary
from trainer_client.loop import train_run
from trainer_client.retry import RetryPolicy
from trainer_client.scripted import ScriptedLearner
from trainer_client.teacher import TeacherError
from trainer_client.zenoh_client import ZenohTeacher


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--connect", required=True, help="tcp/ADDRESS:PORT of the teacher")
    parser.add_argument("--run", required=True)
    parser.add_argument("--token", default=None)
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--epoch-seconds", type=float, default=0.05)
    parser.add_argument("--checkpoints", type=Path, required=True)
    args = parser.parse_args()

    # Long enough to ride out an outage past Zenoh's 10 s lease (about 3 minutes), bounded.
    retry = RetryPolicy(attempts=400, first_delay=0.05, max_delay=0.5)

    def on_epoch(summary: EpochSummary, assignment: Assignment) -> None:
        print(json.dumps({"epoch": summary.epoch, "t": time.time()}), flush=True)

    restarts = 0
    with ZenohTeacher(args.connect, token=args.token, retry=retry, timeout=2) as teacher:
        while True:
            try:
                last = train_run(
                    teacher,
                    args.run,
                    ScriptedLearner(seed=args.seed, epoch_seconds=args.epoch_seconds),
                    checkpoint_dir=args.checkpoints,
                    worker=f"netns:{args.run}",
                    on_epoch=on_epoch,
                )
                break
            except TeacherError as exc:
                # Zenoh answers a query that timed out with its own error reply ("Timeout"),
                # which `ZenohTeacher` takes for a refusal. Do what a supervisor would: start
                # the loop again, resuming from the checkpoint (bounded).
                if exc.code != "zenoh_error" or restarts >= 20:
                    raise
                restarts += 1
                print(json.dumps({"restart": str(exc), "t": time.time()}), flush=True)
    print(json.dumps({"done": last.status, "restarts": restarts, "t": time.time()}), flush=True)


if __name__ == "__main__":
    main()
