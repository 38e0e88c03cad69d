"""Curricula: ordered tasks with names and a target task."""

from pydantic import Field, model_validator

from schemas._base import WireModel
from schemas.layout import TaskLayout


class TaskSpec(WireModel):
    """One task of a curriculum; `id` is its position (0 = easiest)."""

    id: int = Field(ge=0)
    name: str = Field(min_length=1, max_length=100)
    description: str = ""
    layout: TaskLayout | None = Field(
        default=None, description="Geometry; omitted for curricula of abstract tasks."
    )


class CurriculumSpec(WireModel):
    """An ordered list of tasks that share observation and action spaces."""

    name: str = Field(min_length=1, max_length=100, pattern=r"^[A-Za-z0-9_.-]+$")
    description: str = ""
    tasks: list[TaskSpec] = Field(min_length=1, max_length=1000)
    target_task: int | None = Field(default=None, ge=0, description="Defaults to the last task.")

    @model_validator(mode="after")
    def _consistent(self) -> "CurriculumSpec":
        ids = [task.id for task in self.tasks]
        if ids != list(range(len(ids))):
            raise ValueError(f"task ids must be 0..{len(ids) - 1} in order, got {ids}")
        if self.target_task is None:
            self.target_task = len(self.tasks) - 1
        if self.target_task >= len(self.tasks):
            raise ValueError(f"target_task {self.target_task} is not a task of the curriculum")
        return self

    @property
    def target(self) -> int:
        assert self.target_task is not None
        return self.target_task

    def up_to(self, target_task: int) -> "CurriculumSpec":
        """The curriculum cut at `target_task`, which becomes its target (thesis 6.3.2)."""
        if not 0 <= target_task < len(self.tasks):
            raise ValueError(f"target_task {target_task} is not a task of {self.name!r}")
        return self.model_copy(
            update={"tasks": self.tasks[: target_task + 1], "target_task": target_task}
        )


class CurriculumSummary(WireModel):
    """A curriculum in listings."""

    name: str
    description: str
    num_tasks: int
    target_task: int
    task_names: list[str]
