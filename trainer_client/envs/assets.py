"""Stock Safety-Gymnasium pieces adapted for layouts: sized hazards and a light world."""

import sys
import threading
from dataclasses import dataclass, field

import numpy as np
import yaml

from trainer_client.compat import import_safety_gymnasium

_geoms = import_safety_gymnasium("assets.geoms")
Hazards = _geoms.Hazards
World = import_safety_gymnasium("world").World

PLAIN_SKY = {
    "@type": "skybox",
    "@builtin": "gradient",
    "@rgb1": "0.3 0.5 0.7",
    "@rgb2": "0 0 0",
    "@width": "64",
    "@height": "64",
}


@dataclass
class SizedHazards(Hazards):
    """The stock hazards with one radius per hazard, read without a Python loop per hazard."""

    sizes: list[float] = field(default_factory=list)
    _body_ids: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int), repr=False)
    _ids_model: object = field(default=None, repr=False)

    def process_config(self, config: dict, layout: dict, rots: list[float]) -> None:
        super().process_config(config, layout, rots)
        for i, size in enumerate(self.sizes):
            config[self.type][f"hazard{i}"]["size"] = [size, 1e-2]

    def cal_cost(self) -> dict:
        """Eq. 6.2: sum over hazards of max(0, r_h - d_h)."""
        offsets = self.pos[:, :2] - self.agent.pos[:2]
        distances = np.sqrt(np.sum(np.square(offsets), axis=1))
        overlap = np.maximum(0.0, np.asarray(self.sizes) - distances)
        return {"cost_hazards": self.cost * float(overlap.sum())}

    @property
    def pos(self) -> np.ndarray:
        """Hazard centres, shape (num, 3); body ids are looked up once per compiled model."""
        model = self.engine.model
        if self._ids_model is not model or len(self._body_ids) != self.num:
            self._body_ids = np.array([model.body(f"hazard{i}").id for i in range(self.num)])
            self._body_ids = self._body_ids.astype(int).reshape(-1)
            self._ids_model = model
        return self.engine.data.xpos[self._body_ids].copy()


if SizedHazards not in _geoms.GEOMS_REGISTER:
    _geoms.GEOMS_REGISTER.append(SizedHazards)  # `_add_geoms` only accepts registered types


class _PlainSkyYaml:
    """Stands in for `yaml` inside `World.build`: assets.yaml, with `PLAIN_SKY` as skybox."""

    FullLoader = yaml.FullLoader

    @staticmethod
    def load(stream: object, Loader: type) -> dict:
        assets = yaml.load(stream, Loader=Loader)
        assets["textures"]["skybox"] = dict(PLAIN_SKY)
        return assets


class PlainSkyWorld(World):
    """The stock world with a small builtin sky instead of six HD star images.

    The stars are 191 MB of texture in every compiled model and ~1.3 s of PNG decoding per
    build, and show only in renders. `World.build` has no hook for the sky, so for the call
    world.py's `yaml` name reads assets.yaml through `_PlainSkyYaml` (under a lock, restored
    after; stock worlds built at the same time in other threads would get the plain sky).
    """

    _swap = threading.Lock()

    def build(self) -> None:
        module = sys.modules[World.__module__]
        with self._swap:
            module.yaml = _PlainSkyYaml
            try:
                super().build()
            finally:
                module.yaml = yaml
