"""Example agents for vf-gym: PPO training, the evaluation protocol and baselines.

* ``agents/train_ppo.py`` – Stable-Baselines3 PPO through the native vector env;
* ``agents/evaluate.py`` – the fixed evaluation protocol (``--json`` for machines);
* ``agents/baselines.py`` – random, constant-mid and a scripted pressure controller;
* ``agents/pretrained/`` – shipped policies with their normalisation statistics.

See ``agents/README.md`` for the results.
"""
