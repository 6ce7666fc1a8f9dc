"""Gymnasium environments, registered on import of :mod:`vf_gym`.

Every id belongs to a task (:mod:`vf_gym.envs.tasks`, one file each):

* ``vf_gym/HoldPitch-v0`` – hold a target F0 with lung pressure and glottal gap
  (:class:`~vf_gym.envs.tasks.hold_pitch.HoldPitchEnv`);
* ``vf_gym/HoldPitchRandomFold-v0`` – the same with f1 and f2/f1 drawn per episode;
* ``vf_gym/HoldPitchTension-v0`` – a third action, the fold tension;
* ``vf_gym/FollowContour-v0`` – follow a pitch contour (glide, vibrato, intonation) with the same
  three actions (:class:`~vf_gym.envs.tasks.follow_contour.FollowContourEnv`).
* ``vf_gym/HoldPitchRandomized-v0`` – HoldPitch's spaces on a tuning, a start and a control loop
  (noise, delay, drift) drawn per episode
  (:class:`~vf_gym.envs.tasks.hold_pitch_randomized.HoldPitchRandomizedEnv`).

Each id has the native ``vector_entry_point``
:class:`~vf_gym.envs.vector.VoiceVectorEnv`; :mod:`vf_gym.envs.sb3`
adapts it to Stable-Baselines3's ``VecEnv``.  See ``docs/envs.md`` and ``docs/tasks.md``.

Inside: :mod:`~vf_gym.envs.config` (the frozen ``Config`` of the constructor
arguments), :mod:`~vf_gym.envs.layout` (every array layout by name),
:mod:`~vf_gym.envs.commands` and :mod:`~vf_gym.envs.step` (the numba step
core, which writes one step record per fold and step),
:mod:`~vf_gym.envs.tracker` (the streaming cycle tracker),
:mod:`~vf_gym.envs.rewards` and :mod:`~vf_gym.envs.observations` (one
function per reward term and per observation feature, taken from the step
record), :mod:`~vf_gym.envs.batch` (``FoldBatch``, the N folds behind every
env), :mod:`~vf_gym.envs.threads` (``ThreadChooser``) and
:mod:`~vf_gym.envs.voice` (``VoiceEnv``, the single env every task's class extends).
"""

import importlib

from vf_gym.envs.tasks import TASK_MODULES, TASKS
from vf_gym.envs.vector import HoldPitchVectorEnv, VoiceVectorEnv
from vf_gym.envs.voice import VoiceEnv

for _m in TASK_MODULES:
    importlib.import_module(f"vf_gym.envs.tasks.{_m}")

from vf_gym.envs.tasks.hold_pitch import HoldPitchEnv  # noqa: E402

MAX_EPISODE_STEPS = 250

#: every registered id and its keyword arguments (without ``task``), over every task
ENV_IDS = {env_id: dict(extra) for task in TASKS.values() for env_id, extra in task.ids.items()}

__all__ = [
    "ENV_IDS",
    "MAX_EPISODE_STEPS",
    "HoldPitchEnv",
    "HoldPitchVectorEnv",
    "VoiceEnv",
    "VoiceVectorEnv",
]
