"""Policies for the evaluation protocol: a trained SB3 policy with its normalisation, or a baseline.

Every policy has one interface, ``reset(obs)`` then ``act(obs)``, and a ``name``.

A PPO policy trained through ``VecNormalize`` expects normalised observations,
``clip((obs − mean) / sqrt(var + epsilon), ±clip_obs)``; fed the raw ones it
acts on nonsense (the shipped HoldPitch-v0 policy: a median error of 101
cents instead of 0.87).  So the normalisation travels with the policy, and a
policy file without it is refused.  It is looked for, in this order:

1. ``<name>.vecnormalize.json`` beside ``<name>.zip`` (the shipped policies,
   ``train_ppo.py --save``), then ``<name>.vecnormalize.pkl`` (SB3's
   ``VecNormalize.save``);
2. a run folder's ``vecnormalize.json``, then ``vecnormalize.pkl``, beside
   its ``model.zip``;
3. for a checkpoint ``<prefix>_<N>_steps.zip``, the checkpoint's
   ``<prefix>_vecnormalize_<N>_steps.pkl``.

Loading checks everything it can before an episode runs: the file exists and
is an SB3 zip, its normalisation is there and has the observation's length,
and its observation and action spaces match the env's.  A failure raises
:class:`PolicyError` with one line that says what is wrong.
"""

from __future__ import annotations

import difflib
import json
import pickle
from pathlib import Path

import numpy as np

from vf_gym.agents.baselines import BASELINES, make_baseline

#: the shipped policies (package data): ``ppo_<env name>.zip`` with its normalisation and records
PRETRAINED_DIR = Path(__file__).resolve().parent / "pretrained"
#: ``--policy pretrained``: the shipped policy of the env being evaluated
PRETRAINED = "pretrained"
#: every policy name that is not a file path
POLICY_NAMES = (*BASELINES, PRETRAINED)


class PolicyError(ValueError):
    """A policy that cannot be run on the env asked for (the message is one line)."""


def pretrained_path(env_id: str) -> Path:
    """The shipped policy of ``env_id`` (``vf_gym/HoldPitch-v0`` -> ``pretrained/ppo_HoldPitch-v0.zip``)."""
    p = PRETRAINED_DIR / f"ppo_{env_id.split('/')[-1]}.zip"
    if not p.is_file():
        have = sorted("vf_gym/" + q.name.removeprefix("ppo_").removesuffix(".zip") for q in _shipped())
        raise PolicyError(f"no shipped policy for {env_id}; shipped: {', '.join(have) or 'none'}")
    return p


def _shipped() -> list[Path]:
    return sorted(PRETRAINED_DIR.glob("ppo_*.zip"))


class ObsNorm:
    """VecNormalize's observation transform from its saved statistics.

    ``enabled`` False (a run trained with ``norm_obs=False``) passes the
    observation through as float32.
    """

    def __init__(
        self, mean, var, clip_obs: float, epsilon: float, enabled: bool = True, frame_stack: int = 1
    ):
        self.mean = np.asarray(mean, dtype=np.float64)
        self.std = np.sqrt(np.asarray(var, dtype=np.float64) + epsilon)
        self.clip = float(clip_obs)
        self.enabled = bool(enabled)
        #: observations of the last k steps that the policy sees, newest last (SB3's VecFrameStack)
        self.frame_stack = int(frame_stack)

    def __call__(self, obs):
        if not self.enabled:
            return np.asarray(obs, dtype=np.float32)
        return np.clip(
            (np.asarray(obs, dtype=np.float64) - self.mean) / self.std, -self.clip, self.clip
        ).astype(np.float32)


def norm_candidates(policy_path: str | Path) -> list[Path]:
    """Where the normalisation of ``policy_path`` may be, in the order they are tried (module docstring)."""
    p = Path(policy_path)
    stem = p.name.removesuffix(".zip")
    cands = [
        p.with_name(stem + ".vecnormalize.json"),
        p.with_name(stem + ".vecnormalize.pkl"),
        p.with_name("vecnormalize.json"),
        p.with_name("vecnormalize.pkl"),
    ]
    if p.name.endswith("_steps.zip"):
        # a CheckpointCallback checkpoint: <prefix>_<N>_steps.zip with <prefix>_vecnormalize_<N>_steps.pkl
        prefix, _, n = p.name.removesuffix("_steps.zip").rpartition("_")
        cands.append(p.with_name(f"{prefix}_vecnormalize_{n}_steps.pkl"))
    return cands


def norm_path(policy_path: str | Path) -> Path | None:
    """The normalisation file of ``policy_path``, or None when there is none."""
    return next((c for c in norm_candidates(policy_path) if c.is_file()), None)


def load_obs_norm(policy_path: str | Path) -> ObsNorm:
    """The observation normalisation saved with ``policy_path``; :class:`PolicyError` when there is none."""
    p = norm_path(policy_path)
    if p is None:
        raise PolicyError(
            f"no normalisation statistics beside {policy_path} (looked for "
            f"{', '.join(c.name for c in norm_candidates(policy_path))}); a policy trained with "
            "VecNormalize acts on nonsense without them: copy them beside the .zip"
        )
    try:
        if p.suffix == ".json":
            d = json.loads(p.read_text())
            return ObsNorm(
                d["obs_mean"],
                d["obs_var"],
                d["clip_obs"],
                d["epsilon"],
                enabled=d.get("norm_obs", True),
                frame_stack=d.get("frame_stack", 1),
            )
        with open(p, "rb") as f:
            vn = pickle.load(f)
        return ObsNorm(vn.obs_rms.mean, vn.obs_rms.var, vn.clip_obs, vn.epsilon, enabled=vn.norm_obs)
    except (OSError, ValueError, KeyError, TypeError, AttributeError, pickle.UnpicklingError, EOFError) as e:
        raise PolicyError(f"cannot read the normalisation statistics {p}: {type(e).__name__}: {e}") from None


class SB3Policy:
    """A Stable-Baselines3 PPO policy (.zip) with the observation normalisation saved beside it.

    Acts deterministically.  ``env`` (optional) is checked against the
    policy's spaces; raises :class:`PolicyError` (one line) for a missing or
    unreadable file, missing normalisation or mismatched spaces.
    """

    def __init__(self, path: str | Path, env=None, device: str = "cpu"):
        self.path = Path(path)
        self.name = self.path.name
        if not self.path.is_file():
            raise PolicyError(f"policy file not found: {self.path}")
        self.norm = load_obs_norm(self.path)
        try:
            from stable_baselines3 import PPO
        except ImportError as e:
            raise PolicyError(
                f"a policy file needs stable-baselines3 ({e}): pip install 'vf-gym[rl]'"
            ) from None
        try:
            self.model = PPO.load(str(self.path), device=device)
        except Exception as e:  # SB3 raises many kinds (BadZipFile, KeyError, ValueError, pickle errors)
            msg = str(e).splitlines()[0].removeprefix("Error: ") if str(e) else ""
            raise PolicyError(
                f"cannot load {self.path} as a Stable-Baselines3 PPO policy: {type(e).__name__}: {msg}"
            ) from None
        obs_shape = tuple(self.model.observation_space.shape or ())
        if self.norm.enabled and self.norm.mean.shape != obs_shape:
            raise PolicyError(
                f"the normalisation statistics of {self.path} have {self.norm.mean.shape} entries, "
                f"the policy's observation has shape {obs_shape}"
            )
        if env is not None:
            check_spaces(self, env)

    def reset(self, obs) -> None:
        self._stack = None

    def act(self, obs) -> np.ndarray:
        o = np.asarray(obs, dtype=np.float32)
        k = self.norm.frame_stack
        if k > 1:  # as VecFrameStack: zeros, the reset observation last, then shifted by one each step
            d = o.shape[-1]
            if getattr(self, "_stack", None) is None:
                self._stack = np.zeros(k * d, dtype=np.float32)
            else:
                self._stack[:-d] = self._stack[d:].copy()
            self._stack[-d:] = o
            o = self._stack
        a, _ = self.model.predict(self.norm(o), deterministic=True)
        return a


def check_spaces(policy: SB3Policy, env) -> None:
    """Raise :class:`PolicyError` unless the policy's observation and action shapes are the env's."""
    po, pa = tuple(policy.model.observation_space.shape), tuple(policy.model.action_space.shape)
    eo, ea = tuple(env.observation_space.shape), tuple(env.action_space.shape)
    k = policy.norm.frame_stack
    if k > 1 and len(eo) == 1:  # the policy sees the last k observations
        eo = (k * eo[0],)
    if (po, pa) != (eo, ea):
        env_id = env.spec.id if getattr(env, "spec", None) else type(env.unwrapped).__name__
        raise PolicyError(
            f"{policy.name} was trained for observations of shape {po} and actions of shape {pa}; "
            f"{env_id} has {eo} and {ea} (wrong --env for this policy?)"
        )


def make_policy(spec: str, env, seed: int = 0):
    """The policy ``spec`` for the (single) env ``env``.

    ``spec`` is a baseline name (``random``, ``constant``, ``scripted``),
    ``pretrained`` (the shipped policy of the env's id) or the path of an SB3
    ``.zip``.  Raises :class:`PolicyError` with one line for anything that
    cannot run on ``env``.
    """
    if spec in BASELINES:
        return make_baseline(spec, env, seed=seed)
    if spec == PRETRAINED:
        if env.spec is None:
            raise PolicyError("'pretrained' needs an env made by gymnasium.make (its id names the policy)")
        return SB3Policy(pretrained_path(env.spec.id), env=env)
    p = Path(spec)
    if not p.exists():
        if p.suffix != ".zip" and len(p.parts) == 1:
            near = difflib.get_close_matches(spec, POLICY_NAMES, n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise PolicyError(
                f"policy {spec!r} is neither a file nor a policy name{hint}; expected the path of an SB3 "
                f".zip or one of {', '.join(POLICY_NAMES)}"
            )
        raise PolicyError(f"policy file not found: {p}")
    if p.is_dir():
        raise PolicyError(f"policy {p} is a folder; expected the path of an SB3 .zip (a run's model.zip)")
    return SB3Policy(p, env=env)
