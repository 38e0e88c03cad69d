"""safety_gymnasium imports on Python 3.11, and the fix does not outlive the import."""

import dataclasses
import subprocess
import sys

import numpy as np
import pytest

from trainer_client.compat import (
    import_safety_gymnasium,
    ndarray_defaults_as_factories,
)

FRESH_IMPORT = """
import dataclasses, numpy as np
from trainer_client.compat import import_safety_gymnasium
sg = import_safety_gymnasium()
import_safety_gymnasium("builder")
assert callable(sg.make)
try:
    @dataclasses.dataclass
    class Plain:
        color: np.ndarray = np.zeros(4)
except ValueError as error:
    print("plain dataclass still rejected:", error)
"""


def test_import_works_in_a_fresh_interpreter_and_the_check_comes_back() -> None:
    done = subprocess.run(
        [sys.executable, "-c", FRESH_IMPORT], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert "plain dataclass still rejected: mutable default" in done.stdout


def test_a_plain_dataclass_with_an_array_default_still_raises() -> None:
    import_safety_gymnasium()
    with pytest.raises(ValueError, match="mutable default"):

        @dataclasses.dataclass
        class Plain:
            color: np.ndarray = np.zeros(4)  # noqa: RUF009 (the point of the test)


def test_patched_dataclasses_do_not_share_their_array_defaults() -> None:
    geoms = import_safety_gymnasium("assets.geoms")
    palette = import_safety_gymnasium("assets.color").COLOR
    first, second = geoms.Goal(), geoms.Hazards()
    other_goal = geoms.Goal()
    assert first.color is not other_goal.color
    first.color[0] = 0.5
    assert other_goal.color[0] == 0 and palette["goal"][0] == 0
    assert np.array_equal(second.color, palette["hazard"])


def test_inside_the_block_array_defaults_become_copies_and_the_check_returns_after() -> None:
    default = np.arange(3)
    with ndarray_defaults_as_factories():

        @dataclasses.dataclass
        class Lenient:
            values: np.ndarray = default
            named: np.ndarray = dataclasses.field(default=default)

    a, b = Lenient(), Lenient()
    assert a.values is not b.values and a.named is not b.named
    assert np.array_equal(a.values, default) and a.values is not default
    with pytest.raises(ValueError, match="mutable default"):

        @dataclasses.dataclass
        class Strict:
            values: np.ndarray = default


def test_the_check_returns_even_when_the_block_raises() -> None:
    with pytest.raises(RuntimeError), ndarray_defaults_as_factories():
        raise RuntimeError("import failed")
    with pytest.raises(ValueError, match="mutable default"):

        @dataclasses.dataclass
        class Strict:
            values: np.ndarray = np.zeros(1)  # noqa: RUF009 (the point of the test)
