"""The curricula shipped with safestep, plus any YAML/JSON files a user adds.

A curriculum file holds one `CurriculumSpec`; its file name does not matter, its `name`
does. Both the teacher (curriculum list, dashboard pictures) and the trainer (task
environments) read curricula through here.
"""

import json
from pathlib import Path

import yaml

from schemas.curriculum import CurriculumSpec

BUILTIN_DIR = Path(__file__).parent / "curricula"


class CurriculumFileError(ValueError):
    """A curriculum file that does not parse or validate."""


def load_curriculum_file(path: Path) -> CurriculumSpec:
    """Read and validate one curriculum file (.yaml, .yml or .json)."""
    try:
        text = path.read_text()
        data = json.loads(text) if path.suffix == ".json" else yaml.safe_load(text)
        return CurriculumSpec.model_validate(data)
    except (OSError, ValueError, yaml.YAMLError) as exc:
        raise CurriculumFileError(f"{path}: {exc}") from exc


def load_curricula(*extra_dirs: Path) -> dict[str, CurriculumSpec]:
    """All curricula by name: the built-in ones, then those of `extra_dirs` (later wins)."""
    curricula: dict[str, CurriculumSpec] = {}
    for directory in (BUILTIN_DIR, *extra_dirs):
        for path in sorted(Path(directory).glob("*")):
            if path.suffix in {".yaml", ".yml", ".json"}:
                spec = load_curriculum_file(path)
                curricula[spec.name] = spec
    return curricula
