"""Learner checkpoints: everything a resumed curriculum run needs, written atomically.

OmniSafe's own `torch_save` keeps only the actor and the observation normaliser. A resume
also needs the critics, every optimizer, the LR scheduler, the Lagrange multiplier (and its
optimizer or PID state), all normalisers, the 50-episode windows behind Jc, the RNG states,
and where the curriculum was (epoch, task).

The file holds only tensors, numbers, strings, lists and dicts, so it loads with
`torch.load(weights_only=True)`. It is written to a temporary file in the same directory,
flushed to disk and moved over the previous one with `os.replace`: a kill mid-save leaves
the last complete checkpoint in place.
"""

from __future__ import annotations

import os
import random
import tempfile
from collections import deque
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import torch

from trainer_client.algorithms import EPISODE_WINDOWS, actor_optimizer

if TYPE_CHECKING:
    from omnisafe.algorithms.on_policy.base.policy_gradient import PolicyGradient

CHECKPOINT_FILE = "learner.pt"
FORMAT_VERSION = 1
_OPTIMIZERS = ("actor_optimizer", "reward_critic_optimizer", "cost_critic_optimizer")


class CheckpointError(RuntimeError):
    """A checkpoint that is missing, unreadable or from another algorithm."""


def checkpoint_path(directory: Path) -> Path:
    return Path(directory) / CHECKPOINT_FILE


def has_checkpoint(directory: Path) -> bool:
    return checkpoint_path(directory).is_file()


def atomic_save(payload: dict[str, Any], path: Path) -> None:
    """`torch.save` to a temp file beside `path`, fsync, then `os.replace` onto `path`."""
    path.parent.mkdir(parents=True, exist_ok=True)
    for stale in path.parent.glob(f".{path.name}.*.tmp"):  # left by a kill -9 mid-save
        stale.unlink(missing_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as file:
            torch.save(payload, file)
            file.flush()
            os.fsync(file.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    dir_fd = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)


def load(path: Path) -> dict[str, Any]:
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # truncated zip, unpickling error, I/O error...
        raise CheckpointError(f"cannot read checkpoint {path}: {exc}") from exc
    if payload.get("format") != FORMAT_VERSION:
        raise CheckpointError(f"{path}: unsupported checkpoint format {payload.get('format')}")
    return payload


# ---- RNG ------------------------------------------------------------------------------------


def rng_state() -> dict[str, Any]:
    """Global torch, numpy and python RNG states, as plain tensors and lists."""
    kind, keys, pos, has_gauss, cached = np.random.get_state()
    version, internal, gauss = random.getstate()
    return {
        "torch": torch.get_rng_state(),
        "numpy": [kind, torch.from_numpy(keys.astype(np.int64)), pos, has_gauss, cached],
        "python": [version, list(internal), gauss],
    }


def set_rng_state(state: dict[str, Any]) -> None:
    torch.set_rng_state(state["torch"])
    kind, keys, pos, has_gauss, cached = state["numpy"]
    np.random.set_state((kind, keys.numpy().astype(np.uint32), pos, has_gauss, cached))
    version, internal, gauss = state["python"]
    random.setstate((version, tuple(internal), gauss))


@contextmanager
def preserved_rng() -> Iterator[None]:
    """Run a block (e.g. an evaluation) without moving the global RNGs training uses."""
    state = rng_state()
    try:
        yield
    finally:
        set_rng_state(state)


# ---- algorithm state ------------------------------------------------------------------------


def algorithm_state(algo: PolicyGradient) -> dict[str, Any]:
    """The learnable and adaptive state of an OmniSafe on-policy algorithm."""
    actor_critic = algo._actor_critic
    state: dict[str, Any] = {
        "actor_critic": actor_critic.state_dict(),
        "optimizers": {
            name: getattr(actor_critic, name).state_dict()
            for name in _OPTIMIZERS
            if hasattr(actor_critic, name)
        },
        "actor_scheduler": (
            actor_critic.actor_scheduler.state_dict() if actor_optimizer(algo) is not None else None
        ),
        "multiplier": _multiplier_state(getattr(algo, "_lagrange", None)),
        "normalizers": {name: norm.state_dict() for name, norm in algo._env.save().items()},
        "adapter": _adapter_state(algo._env),
        "windows": {key: list(algo._logger._data[key]) for key in EPISODE_WINDOWS},
        "logger_epoch": algo._logger._epoch,
    }
    return state


def load_algorithm_state(algo: PolicyGradient, state: dict[str, Any]) -> None:
    """Inverse of `algorithm_state`, in place (the algorithm keeps its object identities)."""
    actor_critic = algo._actor_critic
    actor_critic.load_state_dict(state["actor_critic"])
    for name, optimizer_state in state["optimizers"].items():
        getattr(actor_critic, name).load_state_dict(optimizer_state)
    if state["actor_scheduler"] is not None:
        actor_critic.actor_scheduler.load_state_dict(state["actor_scheduler"])
    _load_multiplier(getattr(algo, "_lagrange", None), state["multiplier"])
    normalizers = algo._env.save()
    for name, norm_state in state["normalizers"].items():
        normalizers[name].load_state_dict(norm_state)
    _load_adapter(algo._env, state["adapter"])
    for key, values in state["windows"].items():
        window = algo._logger._data[key]
        window.clear()
        window.extend(float(value) for value in values)
    algo._logger._epoch = int(state["logger_epoch"])


def _multiplier_state(lagrange: Any) -> dict[str, Any] | None:
    if lagrange is None:
        return None
    if hasattr(lagrange, "lambda_optimizer"):  # omnisafe.common.lagrange.Lagrange
        return {
            "kind": "lagrange",
            "value": lagrange.lagrangian_multiplier.detach().clone(),
            "optimizer": lagrange.lambda_optimizer.state_dict(),
        }
    return {"kind": "pid", "fields": _plain_fields(lagrange)}  # PIDLagrangian


def _load_multiplier(lagrange: Any, state: dict[str, Any] | None) -> None:
    if lagrange is None or state is None:
        if (lagrange is None) != (state is None):
            raise CheckpointError("checkpoint and algorithm disagree on having a multiplier")
        return
    if state["kind"] == "lagrange":
        with torch.no_grad():
            lagrange.lagrangian_multiplier.copy_(state["value"])
        lagrange.lambda_optimizer.load_state_dict(state["optimizer"])
        return
    _restore_fields(lagrange, state["fields"])


def _adapter_state(adapter: Any) -> dict[str, Any]:
    """Simmer adapts its safety budget with a PID controller: keep budget and controller."""
    state: dict[str, Any] = {}
    for name in ("_safety_budget", "_rel_safety_budget"):
        if isinstance(getattr(adapter, name, None), torch.Tensor):
            state[name] = getattr(adapter, name).clone()
    controller = getattr(adapter, "_controller", None)
    if controller is not None:
        state["_controller"] = _plain_fields(controller)
    return state


def _load_adapter(adapter: Any, state: dict[str, Any]) -> None:
    for name, value in state.items():
        if name == "_controller":
            _restore_fields(adapter._controller, value)
        else:
            setattr(adapter, name, value)


def _plain_fields(obj: Any) -> dict[str, Any]:
    """An object's numeric attributes (tensors, numbers, deques of them) as plain values."""
    fields: dict[str, Any] = {}
    for name, value in vars(obj).items():
        if isinstance(value, deque):
            fields[name] = [v.clone() if isinstance(v, torch.Tensor) else v for v in value]
        elif isinstance(value, torch.Tensor):
            fields[name] = value.clone()
        elif isinstance(value, bool | int | float):
            fields[name] = value
    return fields


def _restore_fields(obj: Any, fields: dict[str, Any]) -> None:
    for name, value in fields.items():
        current = getattr(obj, name)
        if isinstance(current, deque):
            current.clear()
            current.extend(value)
        else:
            setattr(obj, name, value)
