"""The task ``safe_phonation``: PitchLoudness with a cost on the impact stress (``vf_gym/SafePhonation-v0``).

The targets are the voice map's (F0, MFDR) pairs that some measured setting
meets at or below the tissue-safety threshold ``sigma_threshold`` (default
2 kPa, chosen in ``docs/envs.md`` from the measured σ_max and the paper's
Fig. 11); the observation adds σ_max / threshold, the reward the safety term.
"""

from __future__ import annotations

from vf_gym.envs.tasks import voice_map
from vf_gym.envs.tasks.base import Targets, Task, register_task
from vf_gym.envs.tasks.pitch_loudness import DEFAULTS as PITCH_LOUDNESS_DEFAULTS
from vf_gym.envs.tasks.pitch_loudness import OBSERVATION as PITCH_LOUDNESS_OBSERVATION
from vf_gym.envs.tasks.pitch_loudness import REWARDS as PITCH_LOUDNESS_REWARDS
from vf_gym.envs.voice import VoiceEnv


def draw_safe_targets(rng, cfg, f1: float, f2: float) -> Targets:
    """A (F0, MFDR) pair, uniform over the reachable pairs that a measured setting meets at or below
    ``cfg.sigma_threshold`` (:func:`voice_map.draw` with ``safe=True``)."""
    f0, mfdr = voice_map.draw(rng, cfg, f1, f2, safe=True)
    return Targets(f0, mfdr)


TASK = register_task(
    Task(
        name="safe_phonation",
        observation=PITCH_LOUDNESS_OBSERVATION + ("sigma_excess",),
        rewards=PITCH_LOUDNESS_REWARDS + ("safety",),
        # w_safety 3, tuned (20 held-out episodes, one seed each): PPO trained with 1 kept sigma_max over the
        # threshold 14.9 % of the phonating time, with 3 0.04 %, with 10 0 % at a worse pitch error
        defaults={**PITCH_LOUDNESS_DEFAULTS, "w_safety": 3.0},
        draw_targets=draw_safe_targets,
        ids={"vf_gym/SafePhonation-v0": {}},
        entry_point="vf_gym.envs.tasks.safe_phonation:SafePhonationEnv",
    )
)


class SafePhonationEnv(VoiceEnv):
    """Hold a target pitch and loudness (MFDR) while keeping the impact stress below a safety threshold.

    ## Description

    ``vf_gym/PitchLoudness-v0`` (:class:`~vf_gym.envs.tasks.pitch_loudness.PitchLoudnessEnv`)
    with a cost on the maximum impact stress σ_max of the folds' collisions
    (the Hertz contact of the paper, Eq. 34) above ``sigma_threshold``.  The
    task is a real trade-off (measured, ``studies/measure_voice_map.py``,
    ``docs/envs.md`` "The voice map"): at a given F0 σ_max rises with MFDR
    (median rank correlation 0.97), and the settings that meet one (F0, MFDR)
    target differ in σ_max by a median 780 Pa; the safest of them has the wider
    gap in 81 % of the targets and costs 1.44 × the air.  At the default
    threshold of 2 kPa, 51 % of the targets are also met by a setting above it.

    ## Action Space

    As PitchLoudness-v0: ``Box(-1, 1, (3,), float32)``, pressure, gap, tension.

    ## Observation Space

    PitchLoudness-v0's features 0–14, then (``tests/test_loudness_tasks.py``
    checks that this table quotes the bounds):

    | Num | Observation | Unit | Min | Max |
    |-----|-------------|------|-----|-----|
    | 0 | F0 = 1/(mean of the last 4 periods); 0 when not phonating | 100 Hz | 0 | 20 |
    | 1 | pitch error 12 log2(F0/target), clipped; -1 when not phonating | 12 semitones | -1 | 1 |
    | 2 | open quotient, mean of the last 4 cycles; 0 when not phonating | - | 0 | 1 |
    | 3 | glottal-area amplitude (max − min of S over the step) | 10 mm² | 0 | 10 |
    | 4 | mean glottal area over the step | 10 mm² | 0 | 10 |
    | 5 | glottal-pressure amplitude (max − min of p over the step) | kPa | 0 | 20 |
    | 6 | period irregularity irr_T | - | 0 | 1 |
    | 7 | amplitude irregularity irr_A | - | 0 | 1 |
    | 8 | phonating flag | - | 0 | 1 |
    | 9 | current (smoothed) lung pressure, normalised like action 0 | - | -1 | 1 |
    | 10 | current (smoothed) gap, normalised like action 1 | - | -1 | 1 |
    | 11 | target F0, log2(target / 100 Hz) | octave | -2 | 2 |
    | 12 | MFDR, log2(MFDR / 100 l/s²); -4 when not phonating | octave | -4 | 4 |
    | 13 | MFDR error, log2(MFDR / target MFDR); -2 when not phonating | octave | -2 | 2 |
    | 14 | target MFDR, log2(target / 100 l/s²) | octave | -4 | 4 |
    | 15 | stress excess σ_max / ``sigma_threshold`` | - | 0 | 4 |
    | 16 | current tension, normalised like action 2 | - | -1 | 1 |

    ## Rewards

    PitchLoudness-v0's (pitch + irregular + rest + action + air + mfdr, same
    weights) plus

    * safety = −``w_safety`` (3) × min(max(σ_max / ``sigma_threshold`` − 1, 0), 4),

    in ``info["reward_safety"]``; ``info["sigma_max_pa"]`` is σ_max [Pa].

    ## Starting State

    As PitchLoudness-v0, but the target pair is drawn only from the pairs
    that some measured setting meets (F0 within ±20 cents, |log2(MFDR /
    target)| <= 0.15) with a median σ_max at or below ``sigma_threshold``:
    5134 pairs at the default 2 kPa, F0 72.7–253.4 Hz, MFDR 11–1600 l/s²
    (median 659 l/s²).  A threshold that leaves no pair raises ``ValueError``
    at reset.

    ## Episode End

    As HoldPitch: termination when the state leaves the model's validity,
    truncation after 250 steps (5 s).

    ## Arguments

    As PitchLoudness-v0, plus ``sigma_threshold`` [Pa] (default 2000; the
    map's σ_max spans 0–4.4 kPa) and ``w_safety``; this task sets
    ``tension=True``, ``w_mfdr=1``, ``w_safety=3`` and ``sigma_threshold=2000``
    (:data:`vf_gym.envs.config.SIGMA_THRESHOLD_PA`).

    ## Version History

    * v0: initial version.
    """

    TASK = "safe_phonation"
