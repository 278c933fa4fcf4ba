"""rl-zoo3 as a client: the shipped hyperparameter files (hyperparams/*.yml, the zoo's format keyed by
env id) load, and ``python -m rl_zoo3.train ... --conf-file hyperparams/<algo>.yml`` trains from them.

rl_zoo3 (and PyYAML, which it brings) come with the ``zoo`` extra; without them these tests skip."""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

import gymnasium
import numpy as np
import pytest

import f3r_env

yaml = pytest.importorskip("yaml", reason="PyYAML is not installed (it comes with rl_zoo3: pip install rl-zoo3)")

HYPERPARAMS = Path(__file__).resolve().parents[1] / "hyperparams"
ALGOS = ("ppo", "sac")
ENTRIES = [(algo, env_id) for algo in ALGOS
           for env_id in yaml.safe_load((HYPERPARAMS / f"{algo}.yml").read_text())]


def _entry(algo: str, env_id: str) -> dict:
    return yaml.safe_load((HYPERPARAMS / f"{algo}.yml").read_text())[env_id]


def _zoo():
    return pytest.importorskip("rl_zoo3", reason="rl_zoo3 is not installed: pip install rl-zoo3 sb3-contrib")


V1_IDEAL = {"Floating3R-v1", "Floating3RJointRate-v1", "Floating3RCameraRate-v1"}


@pytest.mark.parametrize("algo", ALGOS)
def test_every_file_covers_the_interfaces_by_their_registered_ids(algo):
    env_ids = {env_id for a, env_id in ENTRIES if a == algo}
    assert env_ids == {f3r_env.ENV_ID, "Floating3RJointRate-v0"} | V1_IDEAL
    assert env_ids <= set(gymnasium.registry)


@pytest.mark.parametrize("algo", ALGOS)
@pytest.mark.parametrize("env_id", sorted(V1_IDEAL))
def test_the_v1_entries_hold_hyperparameters_only(algo, env_id):
    """No shaping in a v1 recipe: no wrapper, no env keyword; the policy sees the env's observation."""
    entry = _entry(algo, env_id)
    assert "env_wrapper" not in entry and "env_kwargs" not in entry and "frame_stack" not in entry


@pytest.mark.parametrize("algo, env_id", ENTRIES)
def test_entry_builds_its_env_with_its_keywords_and_wrappers(algo, env_id):
    """The entry's env_kwargs are env keywords and its env_wrapper classes import and wrap the env
    (the zoo's list-of-{class path: kwargs} form)."""
    entry = _entry(algo, env_id)
    assert entry["policy"] == "MlpPolicy" and entry["n_timesteps"] > 0
    env = gymnasium.make(env_id, **entry.get("env_kwargs", {}))
    for wrapper in entry.get("env_wrapper", []):
        ((path, kwargs),) = wrapper.items()
        module, _, name = path.rpartition(".")
        env = getattr(importlib.import_module(module), name)(env, **(kwargs or {}))
    env.reset(seed=0)
    _, reward, *_ = env.step(env.action_space.sample())
    assert np.isfinite(reward)


@pytest.mark.slow
@pytest.mark.parametrize("algo, env_id", ENTRIES)
def test_zoo_reads_every_entry_and_builds_its_model(algo, env_id, tmp_path):
    """Every key is one the zoo knows: the ExperimentManager builds the model from the file."""
    _zoo()
    from rl_zoo3.exp_manager import ExperimentManager

    extra = {"buffer_size": 1000} if algo == "sac" else None  # not a million-transition buffer in a test
    manager = ExperimentManager(argparse.Namespace(), algo, env_id, str(tmp_path), verbose=0,
                                config=str(HYPERPARAMS / f"{algo}.yml"), hyperparams=extra)
    model, saved = manager.setup_experiment()
    assert saved["n_timesteps"] == _entry(algo, env_id)["n_timesteps"]
    assert model.env.num_envs == _entry(algo, env_id).get("n_envs", 1)
    model.env.close()


@pytest.mark.slow
@pytest.mark.parametrize("algo, env_id", ENTRIES)
def test_zoo_trains_a_few_thousand_steps_from_the_shipped_file(monkeypatch, tmp_path, algo, env_id):
    """``python -m rl_zoo3.train`` with the shipped file, run in this process: PPO 4096 steps (two
    rollouts), SAC 1500 steps learning from step 1000 (the file's learning_starts exceeds the whole
    budget; a gradient step per env step makes SAC the costly one). The model is updated, saved,
    loads and acts."""
    _zoo()
    from rl_zoo3.train import train
    from stable_baselines3 import PPO, SAC

    steps = 4096 if algo == "ppo" else 1500
    extra = ["-params", "learning_starts:1000"] if algo == "sac" else []
    monkeypatch.setattr(sys, "argv", [
        "rl_zoo3.train", "--algo", algo, "--env", env_id, "--gym-packages", "f3r_env",
        "--conf-file", str(HYPERPARAMS / f"{algo}.yml"), "-n", str(steps), "--num-threads", "1",
        "-f", str(tmp_path), "--eval-freq", "-1", "--seed", "3", "--verbose", "0", *extra])
    train()
    (run,) = (tmp_path / algo).glob(f"{env_id}_*")
    model = {"ppo": PPO, "sac": SAC}[algo].load(run / f"{env_id}.zip", device="cpu")
    assert model.num_timesteps >= steps
    assert model._n_updates > 0
    if _entry(algo, env_id).get("normalize"):
        assert (run / env_id / "vecnormalize.pkl").exists()
    from rl_zoo3.utils import get_wrapper_class

    env = gymnasium.make(env_id)
    wrapper = get_wrapper_class(dict(_entry(algo, env_id)))  # the file's env_wrapper, as the zoo applies it
    env = wrapper(env) if wrapper is not None else env
    assert env.observation_space.shape == model.observation_space.shape
    observation, _ = env.reset(seed=0)
    action, _ = model.predict(observation, deterministic=True)
    assert action.shape == env.action_space.shape and np.all(np.abs(action) <= 1.0)


def test_the_zoo_extra_brings_what_rl_zoo3_imports_but_does_not_install():
    """``python -m rl_zoo3.enjoy`` imports requests, the Optuna report pandas: the ``zoo`` extra
    installs both (pyproject.toml)."""
    _zoo()
    importlib.import_module("rl_zoo3.enjoy")
    importlib.import_module("pandas")
    import tomllib

    extras = tomllib.loads((HYPERPARAMS.parent / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    assert {"pandas", "requests"} <= {requirement.split(">")[0].split("=")[0] for requirement in extras["zoo"]}
