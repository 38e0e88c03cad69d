# One image for the teacher and the trainers: `docker build -f deploy/Dockerfile -t safestep:0.1.0 .`
# It runs scripts/install.sh, so it holds exactly the pinned set of requirements/lock.txt
# (torch included: trainers need it, the teacher does not load it).
FROM python:3.11-slim-bookworm
# On PyPI, torch for Linux is the CUDA build (GBs). For the CPU build, pass PyTorch's CPU
# wheel index: --build-arg PIP_EXTRA_INDEX_URL=<that index>. Not built on the test machine
# (no Docker daemon there): see deploy/README.md.
ARG PIP_EXTRA_INDEX_URL=
ENV PIP_EXTRA_INDEX_URL=${PIP_EXTRA_INDEX_URL}
RUN apt-get update \
 && apt-get install -y --no-install-recommends libgl1 libglfw3 libosmesa6 \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 10001 --home-dir /var/lib/safestep --create-home safestep
WORKDIR /opt/safestep
COPY pyproject.toml README.md ./
COPY requirements ./requirements
COPY scripts ./scripts
COPY schemas ./schemas
COPY service ./service
COPY trainer_client ./trainer_client
RUN PYTHON=python3 bash scripts/install.sh
ENV PATH=/opt/safestep/.venv/bin:$PATH MUJOCO_GL=osmesa
USER safestep
WORKDIR /var/lib/safestep
EXPOSE 8000
CMD ["safestep", "serve"]
