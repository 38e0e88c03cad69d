#!/bin/bash
# Trainers on a Slurm cluster: array task i trains the i-th run id of RUNS_FILE and reports
# to the teacher over Zenoh, through the fleet's routers, with the trainer certificate.
#
#   sbatch --array=0-$(( $(wc -l < runs.txt) - 1 )) \
#     --export=ALL,RUNS_FILE=$PWD/runs.txt,ROUTER=zenoh-router-1.example.org:7447 \
#     deploy/slurm/trainers.sbatch
#
# CHECKPOINTS and TLS_DIR must be on a file system every node sees: a requeued or retried
# task resumes its run from the checkpoint (and re-sends the epoch it had trained, which the
# teacher counts once). `safestep experiment plan --slurm` writes the same job for a whole
# experiment, with the run ids filled in.
#SBATCH --job-name=safestep-trainers
#SBATCH --cpus-per-task=1
#SBATCH --mem=4G
#SBATCH --time=24:00:00
#SBATCH --requeue
#SBATCH --output=safestep-trainer-%A-%a.log
set -euo pipefail
: "${RUNS_FILE:?export RUNS_FILE (one run id per line)}"
: "${ROUTER:?export ROUTER=host:port of a Zenoh router}"
SAFESTEP=${SAFESTEP:-/opt/safestep/.venv/bin/safestep}
CHECKPOINTS=${CHECKPOINTS:-$HOME/safestep-runs}
TLS_DIR=${TLS_DIR:-$HOME/.safestep/tls}
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1

RUN=$(sed -n "$((SLURM_ARRAY_TASK_ID + 1))p" "$RUNS_FILE")
[ -n "$RUN" ] || { echo "no run id on line $((SLURM_ARRAY_TASK_ID + 1)) of $RUNS_FILE" >&2; exit 2; }
ENDPOINT="tls/$ROUTER#root_ca_certificate_file=$TLS_DIR/ca.pem"
ENDPOINT+=";connect_certificate_file=$TLS_DIR/trainer.pem"
ENDPOINT+=";connect_private_key_file=$TLS_DIR/trainer.key;enable_mtls=true"

for attempt in 1 2 3 4 5; do
  "$SAFESTEP" train --run "$RUN" --transport zenoh --teacher "$ENDPOINT" \
    --checkpoints "$CHECKPOINTS" && exit 0
  echo "trainer for run $RUN exited with $?, attempt $attempt; resuming in 30 s" >&2
  sleep 30
done
exit 1
