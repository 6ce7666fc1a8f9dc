"""The tasks: one file each, registered by :func:`~vf_gym.envs.tasks.base.register_task`.

:mod:`~vf_gym.envs.tasks.base` defines :class:`Task` and :class:`Targets`
and holds :data:`TASKS`; :data:`TASK_MODULES` lists the task files, which
:mod:`vf_gym.envs` imports (registering their ids).  ``docs/tasks.md`` shows
how to write a new one.
"""

from vf_gym.envs.tasks.base import TASKS, Targets, Task, constant_target, get_task, register_task

#: the task files, imported (and so registered) by :mod:`vf_gym.envs`
TASK_MODULES = (
    "hold_pitch",
    "hold_pitch_randomized",
    "follow_contour",
    "pitch_loudness",
    "safe_phonation",
)

__all__ = ["TASKS", "TASK_MODULES", "Targets", "Task", "constant_target", "get_task", "register_task"]
