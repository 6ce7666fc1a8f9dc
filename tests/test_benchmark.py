"""Benchmark tools: the fair protocol, robustness options, the tuned baseline, agents/benchmark.py."""

from __future__ import annotations

import json
import sys
from dataclasses import asdict
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("sb3_contrib")

import vf_gym.agents as ag  # noqa: E402
from vf_gym.agents import protocol as ev  # noqa: E402
from vf_gym.agents.baselines import load_constants, make_baseline  # noqa: E402
from vf_gym.cli import evaluate as ev_cli  # noqa: E402
from vf_gym.envs import ENV_IDS  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))  # the scripts are the repository's, not the package's
from agents import benchmark as bm  # noqa: E402
from agents import robustness as rb  # noqa: E402
from agents import tune_baseline as tb  # noqa: E402
from agents.train_ppo import PPOConfig  # noqa: E402

HOLD = "vf_gym/HoldPitch-v0"


# ---------------------------------------------------------------- the fair protocol
@pytest.mark.parametrize("env_id", list(ENV_IDS))
def test_fair_protocol_episodes_are_distinct_and_in_range(env_id):
    env = gym.make(env_id)
    cfg = env.unwrapped.cfg
    env.close()
    eps = [ev.episode_options(cfg, j) for j in range(30)]
    seeds = [s for s, _ in eps]
    assert seeds == list(range(ev.EVAL_SEED0, ev.EVAL_SEED0 + 30))
    moving = cfg.task_spec.moving_target  # (FollowContour-v0: the env draws its contour from the seed)
    # (PitchLoudness-v0, SafePhonation-v0: the (F0, MFDR) pairs come from a finite pool of measured ones,
    # so two episodes may share a target)
    pool = ev.has_mfdr_target(cfg)
    keys = (
        ("p_lungs", "gap") + (("tension",) if cfg.tension else ()) + (() if moving or pool else ("target",))
    )
    for k in keys:
        vals = [o[k] for _, o in eps]
        assert len(set(vals)) == len(vals), k  # every episode distinct
    for _, o in eps:
        assert ("target" in o) != moving
        assert ev.INIT_P_LUNGS_PA[0] <= o["p_lungs"] <= ev.INIT_P_LUNGS_PA[1]
        assert ev.INIT_GAP_M[0] <= o["gap"] <= ev.INIT_GAP_M[1]
    if moving:
        return
    for _, o in eps:
        lo, hi = cfg.target_band(o["f1"], o["f2"])
        assert lo <= o["target"] <= hi
    # the targets cover the band, not a grid: the 30 draws spread over more than 10 cells
    pos = [ev.band_position(cfg, o) for _, o in eps]
    assert len({int(p * 10) for p in pos}) >= 7
    # tuning seeds are other episodes
    tune = [ev.episode_options(cfg, j, seed0=ev.TUNE_SEED0)[1]["target"] for j in range(30)]
    assert not set(tune) & {o["target"] for _, o in eps}


def test_fair_protocol_redraws_operating_points_that_fail_in_the_preroll():
    env = gym.make("vf_gym/HoldPitchTension-v0")
    cfg = env.unwrapped.cfg
    redrawn = []
    for j in range(60):
        s, opts, r = ev.feasible_episode(env, j)
        assert ev._holds(env, cfg, s, opts), (j, opts)
        if r:
            first = ev.episode_options(cfg, j)[1]
            assert not ev._holds(env, cfg, s, first)  # redrawn only when the first draw failed
            assert {k: first[k] for k in ("target", "f1", "f2")} == {
                k: opts[k] for k in ("target", "f1", "f2")
            }
            assert opts["p_lungs"] != first["p_lungs"]
            redrawn.append(j)
    assert redrawn, "the seeds 10 000..10 059 of the tension env hold pre-roll failures (episodes 20 and 53)"
    assert ev.feasible_episode(env, 3, protocol="legacy")[2] == 0
    env.close()


def test_edge_targets_lie_at_and_beyond_the_band():
    cfg = gym.make(HOLD).unwrapped.cfg
    lo, hi = cfg.target_band(cfg.f1)
    t = [ev.episode_options(cfg, j, targets="edge")[1]["target"] for j in range(4)]
    c = 2.0 ** (ev.EDGE_CENTS / 1200.0)
    assert t == pytest.approx([lo / c, lo, hi, hi * c], rel=1e-12)
    with pytest.raises(ValueError, match="protocol"):
        ev.episode_options(cfg, 0, protocol="fixed")
    with pytest.raises(ValueError, match="targets"):
        ev.evaluate(HOLD, "scripted", episodes=1, targets="corner")


def test_fair_episodes_run_distinct_trajectories():
    m, logs = ev.evaluate(HOLD, "constant", episodes=3)
    # the constant action from three different operating points and targets: three different F0 traces
    firsts = {round(lg.f0[0], 9) for lg in logs}
    assert len(firsts) == 3
    assert len({lg.target for lg in logs}) == 3
    assert m["episodes"] == 3


# ---------------------------------------------------------------- robustness options
def test_evaluate_robustness_options_run_and_act(tmp_path, capsys):
    base = ["--policy", "scripted", "--episodes", "2", "--json", "--horizon", "60"]
    assert ev_cli.main(base) == 0
    nominal = json.loads(capsys.readouterr().out)
    out = tmp_path / "r.json"
    args = base + [
        "--obs-noise",
        "0.01",
        "--action-delay",
        "3",
        "--pressure-drift",
        "50",
        "--targets",
        "edge",
    ]
    assert ev_cli.main(args + ["--out", str(out)]) == 0
    robust = json.loads(capsys.readouterr().out)
    assert tuple(robust) == ev.JSON_KEYS
    assert robust != nominal  # the options reach the env
    rec = json.loads(out.read_text())
    assert rec["env_kwargs"] == {"obs_noise": 0.01, "action_delay": 3, "pressure_drift": 50.0}
    assert rec["horizon"] == 60 and rec["targets"] == "edge" and rec["protocol"] == "fair"
    _, logs = ev.evaluate(HOLD, "scripted", episodes=1, max_episode_steps=60)
    assert len(logs[0].t) == 60


def test_evaluate_rejects_bad_robustness_options(capsys):
    for bad in (["--obs-noise", "-1"], ["--action-delay", "-2"], ["--horizon", "0"], ["--protocol", "grid"]):
        with pytest.raises(SystemExit) as e:
            ev_cli.main(["--policy", "scripted", "--episodes", "1", *bad])
        assert e.value.code == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("evaluate.py: error: "), err


def test_robustness_table_builds_from_the_rows(tmp_path, capsys):
    tuned = {"chosen": {"half_gap_m": 0.3e-3, "k_i": 0.08}}
    (tmp_path / "tuned_scripted__HoldPitch-v0.json").write_text(json.dumps(tuned))
    argv = ["--envs", HOLD, "--episodes", "1", "--out", str(tmp_path), "--rows", "nominal,delay3,edge"]
    assert rb.main(argv) == 0
    md = capsys.readouterr().out
    assert "| perturbation | scripted | scripted-tuned | pretrained |" in md
    for label in ("nominal", "delay 3 (60 ms)", "edge targets"):
        assert f"| {label} |" in md
    recs = sorted(tmp_path.glob("robustness__*.json"))
    assert len(recs) == 3 * 3
    delayed = json.loads((tmp_path / "robustness__HoldPitch-v0__delay3__scripted.json").read_text())
    assert delayed["env_kwargs"] == {"action_delay": 3} and delayed["metrics"]["episodes"] == 1
    with pytest.raises(SystemExit):
        rb.main(["--rows", "nominal,typo", "--out", str(tmp_path)])


def test_generalisation_table_with_chosen_columns_and_a_policy_file(tmp_path, capsys):
    tuned = tmp_path / "constants.json"
    tuned.write_text(json.dumps({"chosen": {"half_gap_m": 0.3e-3, "k_i": 0.08}}))
    pol = str(ag.pretrained_path(HOLD))
    argv = ["--envs", HOLD, "--episodes", "1", "--out", str(tmp_path), "--table", "generalisation"]
    argv += ["--rows", "f1-10,randomized", "--columns", "scripted-tuned", "--constants", str(tuned)]
    assert rb.main(argv + ["--policy", f"mine={pol}"]) == 0
    md = capsys.readouterr().out
    assert "| fold | scripted-tuned | mine |" in md and "| f1 −10 % |" in md and "| Randomized-v0 |" in md
    assert len(list(tmp_path.glob("generalisation_fair__HoldPitch-v0__*.json"))) == 4
    rec = json.loads((tmp_path / "generalisation_fair__HoldPitch-v0__f1-10__mine.json").read_text())
    assert rec["policy_file"] == pol and rec["tuning_scale"] == 0.9 and rec["env"] == HOLD
    other = json.loads(
        (tmp_path / "generalisation_fair__HoldPitch-v0__randomized__scripted-tuned.json").read_text()
    )
    assert other["env"] == "vf_gym/HoldPitchRandomized-v0" and other["scripted_constants"] == "constants.json"
    for bad in (["--columns", "scripted,typo"], ["--policy", "nameonly"], ["--policy", "scripted=x.zip"]):
        with pytest.raises(SystemExit) as e:
            rb.main(["--out", str(tmp_path)] + bad)
        assert e.value.code == 2


# ---------------------------------------------------------------- the tuned baseline
def test_tuning_uses_training_seeds_and_records_the_choice(tmp_path, monkeypatch):
    seen = []
    real = tb.score_task

    def spy(t):
        seen.append(t["seed0"])
        return real(t)

    monkeypatch.setattr(tb, "score_task", spy)
    grid = {"half_gap_m": [0.227e-3, 0.495e-3], "k_i": [0.15]}
    rec = tb.tune(HOLD, episodes=2, eval_episodes=0, grid=grid)
    assert set(seen) == {ev.TUNE_SEED0}  # the search never ran an evaluation seed
    assert rec["train_seeds"][1] < ev.EVAL_SEED0
    assert rec["chosen"] in [r["constants"] for r in rec["results"]]
    best = max(rec["results"], key=lambda r: tb.rank_key(r["metrics"]))
    assert rec["chosen"] == best["constants"]
    f = tmp_path / "tuned.json"
    f.write_text(json.dumps(rec))
    consts = load_constants(f)
    env = gym.make(HOLD)
    pol = make_baseline("scripted", env, constants=consts)
    lo, hi = env.unwrapped.cfg.gap_range
    assert lo + (pol.gap_action + 1) / 2 * (hi - lo) == pytest.approx(consts["half_gap_m"], rel=1e-12)
    assert pol.k_i == consts["k_i"] and pol.name == "scripted-tuned"
    with pytest.raises(ValueError, match="unknown"):
        make_baseline("scripted", env, constants={"gain": 1.0})
    with pytest.raises(ValueError, match="half_gap_m"):
        make_baseline("scripted", env, constants={"half_gap_m": 0.227})  # mm, not m
    env.close()


def test_evaluate_runs_the_scripted_baseline_with_tuned_constants(tmp_path, capsys):
    f = tmp_path / "c.json"
    f.write_text(json.dumps({"chosen": {"half_gap_m": 0.3e-3, "k_i": 0.08}}))
    base = ["--policy", "scripted", "--episodes", "1", "--json", "--horizon", "40"]
    assert ev_cli.main(base) == 0
    default = json.loads(capsys.readouterr().out)
    assert ev_cli.main(base + ["--scripted-constants", str(f), "--out", str(tmp_path / "r.json")]) == 0
    tuned = json.loads(capsys.readouterr().out)
    assert tuned != default
    assert json.loads((tmp_path / "r.json").read_text())["scripted_constants"] == {
        "half_gap_m": 0.3e-3,
        "k_i": 0.08,
    }
    with pytest.raises(SystemExit) as e:
        ev_cli.main(["--policy", "constant", "--episodes", "1", "--scripted-constants", str(f)])
    assert e.value.code == 2 and "needs --policy scripted" in capsys.readouterr().err


# ---------------------------------------------------------------- agents/benchmark.py
def test_ppo_hyperparameters_are_the_shipped_config():
    cfg = asdict(PPOConfig())
    for k, v in bm.HYPER["ppo"].items():
        assert cfg[k] == v, k


def quick_records(folder: Path) -> dict:
    return {
        f.stem: {k: json.loads(f.read_text())[k] for k in bm.RESULT_KEYS}
        for f in sorted(folder.glob("*__s*.json"))
    }


def test_quick_benchmark_serial_dask_identical_resume_and_summary(tmp_path, monkeypatch, capsys):
    distributed = pytest.importorskip("dask.distributed")
    serial, dask_dir = tmp_path / "serial", tmp_path / "dask"
    assert bm.main(["--quick", "--out", str(serial)]) == 0
    a = quick_records(serial)
    assert len(a) == 2 * 2  # 2 algorithms x 1 task x 2 seeds
    assert all(r["trained_steps"] >= bm.QUICK["steps"] for r in a.values())
    # the seeds give different policies, so equal records below mean equal runs
    assert a["ppo__HoldPitch-v0__s0"]["eval"] != a["ppo__HoldPitch-v0__s1"]["eval"]
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        args = [
            "--quick",
            "--out",
            str(dask_dir),
            "--executor",
            "dask",
            "--scheduler",
            cluster.scheduler_address,
        ]
        assert bm.main(args) == 0
    assert quick_records(dask_dir) == a  # the same scores, bit for bit

    # resume: finished records are never redone; a killed run (a stale temporary file) restarts cleanly
    def boom(t):
        raise AssertionError(f"a finished run was redone: {t['algo']} {t['seed']}")

    monkeypatch.setattr(bm, "run_one", boom)
    assert bm.main(["--quick", "--out", str(serial)]) == 0
    monkeypatch.undo()
    victim = serial / "ppo__HoldPitch-v0__s1.json"
    victim.unlink()
    (serial / ".ppo__HoldPitch-v0__s1.json.tmp").write_text("{half a rec")
    tasks = bm.make_tasks(
        serial,
        **{k: bm.QUICK[k] for k in ("algos", "envs", "seeds", "steps", "eval_episodes")},
        hyper=bm.QUICK["hyper"],
    )
    ran = []
    real = bm.run_one

    def spy(t):
        ran.append((t["algo"], t["seed"]))
        return real(t)

    monkeypatch.setattr(bm, "run_one", spy)
    bm.run(tasks, "serial")
    assert ran == [("ppo", 1)]
    assert quick_records(serial) == a

    # the summary from the records alone
    capsys.readouterr()
    assert bm.main(["summarize", str(serial), "--reps", "200"]) == 0
    md = capsys.readouterr().out
    assert "| ppo |" in md and "| sac |" in md and "HoldPitch-v0" in md
    assert (serial / "profile.png").stat().st_size > 5_000
    rows = json.loads((serial / "summary.json").read_text())
    assert {(r["algo"], r["env"]) for r in rows} == {(x, e) for x in ("ppo", "sac") for e in (HOLD, "all")}


def test_process_pool_equals_serial(tmp_path):
    kw = {k: bm.QUICK[k] for k in ("envs", "seeds", "steps", "eval_episodes")}
    t_serial = bm.make_tasks(tmp_path / "s", algos=("ppo",), hyper=bm.QUICK["hyper"], **kw)
    t_pool = bm.make_tasks(tmp_path / "p", algos=("ppo",), hyper=bm.QUICK["hyper"], **kw)
    bm.run(t_serial, "serial")
    bm.run(t_pool, "process", workers=2)
    assert quick_records(tmp_path / "p") == quick_records(tmp_path / "s")


def test_summary_iqm_and_interval_from_records(tmp_path):
    scores = [0.1, 0.2, 0.3, 0.4, 0.5]
    for s, x in enumerate(scores):
        for algo, shift in (("ppo", 0.0), ("td3", 0.4)):
            rec = {"algo": algo, "env": HOLD, "seed": s, "score": x + shift}
            (tmp_path / f"{bm.run_name(algo, HOLD, s)}.json").write_text(json.dumps(rec))
    (tmp_path / ".ppo__HoldPitch-v0__s9.json.tmp").write_text("{")  # an unfinished run is ignored
    out = bm.summarize(tmp_path, reps=500, figure=tmp_path / "p.png")
    row = {(r["algo"], r["env"]): r for r in out["rows"]}
    # IQM of 5 runs: the mean of the middle three (rliable trims 25 % at each end, 1 run)
    assert row[("ppo", HOLD)]["iqm"] == pytest.approx(0.3, abs=1e-12)
    assert row[("td3", HOLD)]["iqm"] == pytest.approx(0.7, abs=1e-12)
    for r in out["rows"]:
        assert r["ci_low"] <= r["iqm"] <= r["ci_high"] and r["runs"] == 5
        assert r["ci_low"] >= min(scores) - 1e-12
    assert np.isclose(row[("ppo", "all")]["iqm"], 0.3)
    with pytest.raises(ValueError, match="no benchmark records"):
        bm.summarize(tmp_path / "empty")


def test_benchmark_cli_errors(capsys):
    for bad in (
        ["--algos", "dqn"],
        ["--envs", "vf_gym/Nope-v0"],
        ["--executor", "dask"],
        ["--steps", "0"],
        ["--steps", "ppo=100,sac=0"],
        ["--steps", "dqn=100"],
        ["--steps", "ppo=lots"],
    ):
        with pytest.raises(SystemExit) as e:
            bm.main(["--quick", "--out", "/nonexistent/never", *bad])
        assert e.value.code == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("benchmark.py: error: "), err


def test_steps_per_algorithm_reach_the_tasks(tmp_path):
    assert bm.parse_steps("5000") == {a: 5000 for a in bm.ALGOS}
    assert bm.parse_steps("ppo=300_000,sac=4000") == {**bm.DEFAULT_STEPS, "ppo": 300_000, "sac": 4000}
    assert bm.parse_steps("7000,td3=3000") == {**{a: 7000 for a in bm.ALGOS}, "td3": 3000}
    tasks = bm.make_tasks(tmp_path, envs=(HOLD,), seeds=1, steps={"ppo": 123, "sac": 45})
    assert {t["algo"]: t["steps"] for t in tasks} == {**bm.DEFAULT_STEPS, "ppo": 123, "sac": 45}
    assert {t["steps"] for t in bm.make_tasks(tmp_path, envs=(HOLD,), seeds=1, steps=77)} == {77}


def test_summary_intervals_are_reproducible_and_leave_the_global_rng_alone(tmp_path):
    rng = np.random.default_rng(3)
    for algo in ("ppo", "sac"):
        for s in range(5):
            rec = {"algo": algo, "env": HOLD, "seed": s, "score": float(rng.uniform())}
            (tmp_path / f"{bm.run_name(algo, HOLD, s)}.json").write_text(json.dumps(rec))
    np.random.seed(123)  # noqa: NPY002 (rliable draws from the global generator)
    before = np.random.get_state()[1].copy()  # noqa: NPY002 (rliable draws from the global generator)
    a = bm.summarize(tmp_path, reps=300)
    assert np.array_equal(np.random.get_state()[1], before)  # noqa: NPY002 (rliable draws from the global generator)
    np.random.rand()  # noqa: NPY002 - another global state: the same intervals
    assert bm.summarize(tmp_path, reps=300)["rows"] == a["rows"]
    assert any(r["ci_low"] < r["iqm"] < r["ci_high"] for r in a["rows"])


@pytest.mark.slow
@pytest.mark.parametrize("folder", ["benchmark", "benchmark_sac4k"])
def test_readme_benchmark_table_is_the_summary_of_the_shipped_records(folder):
    md = bm.summarize(REPO / "agents" / "results" / folder)["markdown"]
    assert md == (REPO / "agents" / "results" / folder / "summary.md").read_text()
    assert md in (REPO / "agents" / "README.md").read_text()


def test_default_grid_is_the_timed_one_and_all_means_every_id(tmp_path):
    tasks = bm.make_tasks(tmp_path, seeds=5)
    assert len(tasks) == 4 * 3 * 5 and {t["env"] for t in tasks} == set(bm.DEFAULT_ENVS)
    assert {t["env"] for t in bm.make_tasks(tmp_path, algos=("ppo",), envs=["all"], seeds=1)} == set(ENV_IDS)
