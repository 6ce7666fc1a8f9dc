"""Learnable and non-trivial: a constant mid action misses most targets, a pressure feedback controller
hits them.

Run:  NUMBA_NUM_THREADS=2 .venv/bin/python studies/controller_check.py [--episodes 20] [--id ID] [--steps N]

The feedback controller (documented in docs/envs.md) is an integral
controller on the pressure action with a fixed gap action:

    a_p <- clip(a_p - K * e, -1, 1),   e = pitch error [semitones] (obs[1] * 12),
    a_g = GAP_ACTION (0.3 mm),

with K = 0.1 per semitone per step; when not phonating (obs[8] = 0) the
pressure is raised by 0.05 per step.  It starts from the initial operating
point.  For each episode (default 20 seeds, 100 steps = 2 s) the mean
absolute pitch error over the last 50 steps is reported for the controller
and for the constant action (0, 0) (1250 Pa, 0.39 mm); "hit" means within
0.25 semitone (25 cents) and regular.

For ``FollowContour-v0`` (``--id vf_gym/FollowContour-v0``, default 20 episodes here too) the
constant mid action and the scripted contour follower (tension feedforward from the measured F0(tension)
map and integral feedback, :class:`vf_gym.agents.baselines.ContourFollower`) run episodes of the fair
protocol of ``agents/evaluate.py`` (held-out seeds, random initial operating point, the whole 5 s
horizon); printed: the protocol metrics over all steps after the first 0.1 s, and per contour family
(``--pretrained`` adds the shipped PPO policy).

For ``HoldPitchTension-v0`` the feedback acts on tension instead:
a_s <- clip(a_s - 0.03 e, -1, 1) (while phonating), P = min(700 Pa x s^2,
2400 Pa) to stay above the onset that rises with tension, gap 0.3 mm.

For the tasks with an MFDR target (``PitchLoudness-v0``, ``SafePhonation-v0``)
the check runs the evaluation protocol (:func:`vf_gym.agents.protocol.evaluate`,
fair protocol, held-out seeds, 250 steps) for the constant mid action and for
the scripted baseline (:class:`vf_gym.agents.baselines.ScriptedLoudnessController`),
and reports the protocol metrics and the fraction of episodes that hit:
median pitch error <= 10 cents and median |log2(MFDR / target)| <= 0.15 (and,
on SafePhonation-v0, sigma_max over the threshold in <= 5 % of the phonating
steps), the targets of issue 10.
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("NUMBA_NUM_THREADS", "2")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import vf_gym  # noqa: E402,F401

K = 0.1
GAP_MM = 0.3
K_TENSION = 0.03
P_TENSION = 700.0
HIT_ST = 0.25


def run_episode(
    env,
    seed: int,
    policy: str,
    n_steps: int = 100,
    gap_mm: float = GAP_MM,
    options: dict | None = None,
    rewards: list | None = None,
) -> tuple[float, bool, float]:
    obs, info = env.reset(seed=seed, options=options)
    u = env.unwrapped
    a_g = float(u._b.norm(gap_mm * 1e-3, u.cfg.gap_range))
    a_p = float(u._b.norm(u.cfg.init_p_lungs, u.cfg.p_range))
    errs, regular, air = [], [], []
    for t in range(n_steps):
        if policy == "constant":
            a = np.zeros(u.cfg.n_act, dtype=np.float32)
        elif u.cfg.tension:  # integral control of tension, pressure scheduled with tension
            e = float(obs[1]) * 12.0
            a_s = float(obs[12])
            if obs[8] > 0.5:
                a_s = float(np.clip(a_s - K_TENSION * e, -1.0, 1.0))
            s = float(np.interp(a_s, [-1.0, 1.0], u.cfg.tension_range))
            a = np.array(
                [u._b.norm(min(P_TENSION * s * s, 2400.0), u.cfg.p_range), a_g, a_s], dtype=np.float32
            )
        else:
            e = float(obs[1]) * 12.0
            a_p = float(np.clip(a_p + 0.05 if obs[8] < 0.5 else a_p - K * e, -1.0, 1.0))
            a = np.zeros(u.cfg.n_act, dtype=np.float32)
            a[0], a[1] = a_p, a_g
        obs, r, term, trunc, info = env.step(a)
        if t >= n_steps // 2:
            if rewards is not None:
                rewards.append(r)
            errs.append(abs(info["pitch_error_st"]) if info["phonating"] else 12.0)
            regular.append(info["regime"] == "regular")
            air.append(info["q_lps"])
        if term or trunc:
            return 12.0, False, float("nan")
    err = float(np.mean(errs))
    return err, bool(err < HIT_ST and np.mean(regular) > 0.9), float(np.mean(air))


#: the per-episode hit of the MFDR tasks: median cents, median |log2 MFDR ratio|, stress fraction
HIT_CENTS, HIT_OCTAVES, HIT_OVER = 10.0, 0.15, 0.05


def has_mfdr_target(env_id: str) -> bool:
    from vf_gym.agents.protocol import has_mfdr_target as has

    env = gym.make(env_id)
    out = has(env.unwrapped.cfg)
    env.close()
    return out


def check_loudness(env_id: str, episodes: int = 20, n_steps: int = 250) -> dict:
    """The protocol metrics and the hit fraction of the constant action and the scripted baseline."""
    from vf_gym.agents.protocol import evaluate, step_metrics

    safe = "SafePhonation" in env_id
    res = {}
    for policy in ("constant", "scripted"):
        metrics, logs = evaluate(env_id, policy, episodes, max_episode_steps=n_steps)
        hits = []
        for lg in logs:
            m = step_metrics([lg])
            hits.append(
                m["median_abs_cents"] <= HIT_CENTS
                and m["median_abs_log2_mfdr"] <= HIT_OCTAVES
                and (not safe or m["frac_sigma_over_threshold"] <= HIT_OVER)
            )
        res[policy] = {**metrics, "hit_fraction": float(np.mean(hits))}
    return res


def check(env_id: str = "vf_gym/HoldPitch-v0", episodes: int = 20, n_steps: int = 100) -> dict:
    if has_mfdr_target(env_id):
        return check_loudness(env_id, episodes, n_steps)
    env = gym.make(env_id)
    res = {}
    for policy in ("constant", "feedback"):
        out = [run_episode(env, s, policy, n_steps) for s in range(episodes)]
        res[policy] = {
            "mean_abs_err_st": float(np.mean([o[0] for o in out])),
            "hit_fraction": float(np.mean([o[1] for o in out])),
            "mean_q_lps": float(np.nanmean([o[2] for o in out])),
        }
    return res


def gap_scan(targets=(97.0, 101.0, 105.0), gaps=(0.18, 0.24, 0.3, 0.4, 0.5, 0.6)) -> None:
    """The air cost makes the best gap a trade-off: mean reward of the pressure
    controller at each fixed gap (last 50 of 100 steps)."""
    env = gym.make("vf_gym/HoldPitch-v0")
    for tgt in targets:
        line = f"target {tgt:5.1f} Hz:"
        for g in gaps:
            rew: list = []
            err, hit, q = run_episode(env, 0, "feedback", 100, gap_mm=g, options={"target": tgt}, rewards=rew)
            line += f"  g={g:.2f}mm r={np.mean(rew):6.3f} (|e| {err:.2f} st, Q {q:.2f} l/s)"
        print(line)


def error_split(logs, big_cents: float = 100.0) -> dict:
    """Where the squared pitch error of contour episodes lies (the protocol's scored steps, after 0.1 s):
    the scored steps, those above ``big_cents``, and the share of the squared error on the steps whose
    target differs from the previous step's (the target moves)."""
    from vf_gym.agents import protocol as ev

    err, moving = [], []
    for lg in logs:
        t = np.asarray(lg.t)
        m = t > ev.SKIP_S + 1e-9
        f0 = np.asarray(lg.f0)
        tg = np.asarray(lg.target_t)
        c = np.full(len(f0), ev.SILENT_CENTS)
        ph = np.asarray(lg.phon) & (f0 > 0)
        c[ph] = np.minimum(np.abs(1200.0 * np.log2(f0[ph] / tg[ph])), ev.SILENT_CENTS)
        mv = np.concatenate([[False], np.diff(tg) != 0])
        err.append(c[m])
        moving.append(mv[m])
    e, mv = np.concatenate(err), np.concatenate(moving)
    sq = float(np.sum(e**2))
    return {
        "steps": len(e),
        "steps_over_100_cents": int(np.sum(e > big_cents)),
        "frac_moving_steps": float(np.mean(mv)),
        "moving_share_of_squared_error": float(np.sum(e[mv] ** 2) / sq) if sq > 0 else 0.0,
    }


def contour_check(
    env_id: str = "vf_gym/FollowContour-v0", episodes: int = 30, policies=("constant", "scripted")
) -> dict:
    """The constant mid action and the scripted contour follower (``make_baseline("scripted")``,
    :class:`vf_gym.agents.baselines.ContourFollower`), or other ``policies`` (``pretrained``: the shipped
    PPO), on ``episodes`` episodes of the fair protocol (the held-out seeds of ``agents/evaluate.py``):
    the protocol metrics, overall and per contour family."""
    from vf_gym.agents import protocol as ev
    from vf_gym.agents.policy import make_policy
    from vf_gym.envs.tasks import contours
    from vf_gym.envs.tasks.follow_contour import MAX_EPISODE_STEPS

    env = gym.make(env_id)
    cfg = env.unwrapped.cfg
    res = {}
    for name in policies:
        policy = make_policy(name, env)
        logs, families = [], []
        for j in range(episodes):
            seed, opts, _ = ev.feasible_episode(env, j)
            logs.append(ev.run_episode(env, policy, seed, opts))
            # the family: the env's first draw from the episode's generator is its contour (fixed tuning)
            band = contours.contour_band(opts["f1"], cfg.tension_range)
            families.append(
                contours.draw(np.random.default_rng(seed), MAX_EPISODE_STEPS + 2, cfg.control_dt, band)[0]
            )
        res[name] = {"all": ev.step_metrics(logs) | ev.moving_target_metrics(logs) | error_split(logs)}
        for fam in contours.FAMILIES:
            sub = [lg for lg, f in zip(logs, families) if f == fam]
            if sub:
                res[name][fam] = ev.step_metrics(sub) | ev.moving_target_metrics(sub)
    return res


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--id", default="vf_gym/HoldPitch-v0")
    ap.add_argument("--pretrained", action="store_true", help="FollowContour-v0: also the shipped PPO policy")
    ap.add_argument(
        "--steps", type=int, default=0, help="steps per episode (default 100; 250 for the MFDR tasks)"
    )
    ap.add_argument("--gap-scan", action="store_true", help="mean reward of the controller per fixed gap")
    args = ap.parse_args()
    if args.gap_scan:
        gap_scan()
        return
    if args.id == "vf_gym/FollowContour-v0":
        policies = ("constant", "scripted") + (("pretrained",) if args.pretrained else ())
        for policy, rows in contour_check(args.id, args.episodes, policies).items():
            for fam, m in rows.items():
                print(
                    f"{args.id} {policy:10s} {fam:10s} ({m['episodes']:2d} episodes): "
                    f"median {m['median_abs_cents']:6.1f} c, RMS {m['rms_abs_cents']:6.1f} c, "
                    f"p90 {m['p90_abs_cents']:6.1f} c, within 20 c {100 * m['frac_within_20_cents']:5.1f} %, "
                    f"non-regular {100 * m['frac_nonregular']:.2f} %, silent {100 * m['frac_silent']:.2f} %"
                )
                if "steps" in m:
                    print(
                        f"    {m['steps_over_100_cents']} of {m['steps']} scored steps above 100 c; "
                        f"the target moves on {100 * m['frac_moving_steps']:.0f} % of the steps, which carry "
                        f"{100 * m['moving_share_of_squared_error']:.0f} % of the squared error"
                    )
        return
    if has_mfdr_target(args.id):
        res = check_loudness(args.id, args.episodes, args.steps or 250)
        for k, v in res.items():
            print(
                f"{args.id} {k:9s}: median |error| {v['median_abs_cents']:.2f} c "
                f"(p90 {v['p90_abs_cents']:.1f}), "
                f"median |log2 MFDR/target| {v['median_abs_log2_mfdr']:.3f} "
                f"(within 0.15: {100 * v['frac_mfdr_within_0.15']:.0f} %), sigma_max over the threshold "
                f"{100 * v['frac_sigma_over_threshold']:.1f} % of phonating steps, non-regular "
                f"{100 * v['frac_nonregular']:.1f} %, hits {100 * v['hit_fraction']:.0f} % of {v['episodes']}"
            )
        return
    res = check(args.id, args.episodes, args.steps or 100)
    for k, v in res.items():
        print(
            f"{args.id} {k:9s}: mean |error| {v['mean_abs_err_st']:.3f} st, "
            f"hits {100 * v['hit_fraction']:.0f} % "
            f"(within {HIT_ST} st and regular), mean Q {v['mean_q_lps']:.3f} l/s"
        )


if __name__ == "__main__":
    main()
