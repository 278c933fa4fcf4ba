"""A single-file PPO in the style of CleanRL's ``ppo_continuous_action.py``, for any Gymnasium env id.

This is the "outside client" that is not Stable-Baselines3: CleanRL's algorithm and standard
settings (``Args`` below: learning rate 3e-4 annealed to 0, a rollout of 2048 steps, GAE 0.95,
32 minibatches, 10 epochs, clip 0.2, value coefficient 0.5, gradient norm 0.5, no entropy bonus,
a tanh MLP of 64 x 64 with orthogonal initialisation and a state-independent log std) and
CleanRL's env wrappers (``ClipAction``, ``NormalizeObservation``, observation clip 10,
``NormalizeReward``, reward clip 10). One difference from CleanRL's file: the 2048-step rollout is
collected from 8 envs of 256 steps (CleanRL: 1 env of 2048), so the policy runs batched. As in
CleanRL, an episode's end (the time limit included) bootstraps nothing.

    python scripts/cleanrl_ppo.py --env-id Floating3RCameraRate-v1 --total-timesteps 1000000 --seed 1

:func:`train` returns a :class:`Trained` policy whose ``predict`` has SB3's signature, so
``agents.evaluation.rollout`` evaluates it like an SB3 model; the observation normalisation's
statistics are frozen at the end of training.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import gymnasium as gym
import numpy as np
import torch
from torch import nn
from torch.distributions.normal import Normal

__all__ = ["Args", "Agent", "Trained", "make_env", "train"]


@dataclasses.dataclass
class Args:
    """CleanRL's ``ppo_continuous_action.py`` defaults (but ``num_envs`` x ``num_steps``: 8 x 256)."""

    env_id: str = "Floating3R-v1"
    seed: int = 1
    total_timesteps: int = 1_000_000
    learning_rate: float = 3e-4
    num_envs: int = 8
    num_steps: int = 256
    anneal_lr: bool = True
    gamma: float = 0.99
    gae_lambda: float = 0.95
    num_minibatches: int = 32
    update_epochs: int = 10
    norm_adv: bool = True
    clip_coef: float = 0.2
    clip_vloss: bool = True
    ent_coef: float = 0.0
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    norm_reward: bool = True
    """CleanRL's ``NormalizeReward`` (and its reward clip); False is this project's ablation of it."""


def make_env(env_id: str, gamma: float, norm_reward: bool = True):
    """CleanRL's wrapper stack for continuous control (``norm_reward`` False: without its
    ``NormalizeReward`` and reward clip)."""

    def thunk():
        env = gym.make(env_id)
        env = gym.wrappers.FlattenObservation(env)
        env = gym.wrappers.RecordEpisodeStatistics(env)
        env = gym.wrappers.ClipAction(env)
        env = gym.wrappers.NormalizeObservation(env)
        env = gym.wrappers.TransformObservation(env, lambda obs: np.clip(obs, -10, 10), env.observation_space)
        if norm_reward:
            env = gym.wrappers.NormalizeReward(env, gamma=gamma)
            env = gym.wrappers.TransformReward(env, lambda reward: np.clip(reward, -10, 10))
        return env

    return thunk


def layer_init(layer: nn.Linear, std: float = np.sqrt(2), bias_const: float = 0.0) -> nn.Linear:
    torch.nn.init.orthogonal_(layer.weight, std)
    torch.nn.init.constant_(layer.bias, bias_const)
    return layer


class Agent(nn.Module):
    def __init__(self, obs_size: int, action_size: int):
        super().__init__()
        self.critic = nn.Sequential(layer_init(nn.Linear(obs_size, 64)), nn.Tanh(), layer_init(nn.Linear(64, 64)),
                                    nn.Tanh(), layer_init(nn.Linear(64, 1), std=1.0))
        self.actor_mean = nn.Sequential(layer_init(nn.Linear(obs_size, 64)), nn.Tanh(),
                                        layer_init(nn.Linear(64, 64)), nn.Tanh(),
                                        layer_init(nn.Linear(64, action_size), std=0.01))
        self.actor_logstd = nn.Parameter(torch.zeros(1, action_size))

    def get_value(self, x):
        return self.critic(x)

    def get_action_and_value(self, x, action=None):
        action_mean = self.actor_mean(x)
        action_std = torch.exp(self.actor_logstd.expand_as(action_mean))
        probs = Normal(action_mean, action_std)
        if action is None:
            action = probs.sample()
        return action, probs.log_prob(action).sum(1), probs.entropy().sum(1), self.critic(x)


@dataclasses.dataclass
class Trained:
    """The trained actor's mean with the frozen observation normalisation of its first env."""

    agent: Agent
    obs_mean: np.ndarray
    obs_var: np.ndarray
    epsilon: float
    low: np.ndarray
    high: np.ndarray
    steps: int
    wall_time_s: float

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        """Actions for a batch (or one) of raw env observations, clipped to the action space (SB3's signature)."""
        obs = np.asarray(observation, dtype=np.float64)
        obs = np.clip((obs - self.obs_mean) / np.sqrt(self.obs_var + self.epsilon), -10, 10)
        with torch.no_grad():
            action = self.agent.actor_mean(torch.as_tensor(obs, dtype=torch.float32)).numpy()
        return np.clip(action, self.low, self.high), None


def _normalizer(env) -> gym.wrappers.NormalizeObservation:
    while not isinstance(env, gym.wrappers.NormalizeObservation):
        env = env.env
    return env


def train(args: Args, log=print, timings: dict[str, float] | None = None) -> Trained:
    """CleanRL's PPO loop; ``log`` gets a line per update with the mean return of finished episodes;
    ``timings`` (optional) accumulates the seconds in the envs' step (``env_step``) and in the
    gradient updates (``update``)."""
    timings = {"env_step": 0.0, "update": 0.0} if timings is None else timings
    started = time.perf_counter()
    np.random.seed(args.seed)
    torch.manual_seed(args.seed)
    batch_size = args.num_envs * args.num_steps
    minibatch_size = batch_size // args.num_minibatches
    num_iterations = max(1, args.total_timesteps // batch_size)
    # SAME_STEP: an ended episode's env is reset within that step, as in the gym versions CleanRL's
    # file was written for (Gymnasium 1.x's default, NEXT_STEP, adds one step of reward 0 per episode).
    envs = gym.vector.SyncVectorEnv([make_env(args.env_id, args.gamma, args.norm_reward) for _ in range(args.num_envs)],
                                    autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)
    obs_size = int(np.prod(envs.single_observation_space.shape))
    action_size = int(np.prod(envs.single_action_space.shape))
    agent = Agent(obs_size, action_size)
    optimizer = torch.optim.Adam(agent.parameters(), lr=args.learning_rate, eps=1e-5)

    obs = torch.zeros((args.num_steps, args.num_envs, obs_size))
    actions = torch.zeros((args.num_steps, args.num_envs, action_size))
    logprobs, rewards, dones, values = (torch.zeros((args.num_steps, args.num_envs)) for _ in range(4))
    next_obs, _ = envs.reset(seed=args.seed)
    next_obs, next_done = torch.as_tensor(next_obs, dtype=torch.float32), torch.zeros(args.num_envs)
    returns_seen: list[float] = []
    for iteration in range(1, num_iterations + 1):
        if args.anneal_lr:
            optimizer.param_groups[0]["lr"] = (1.0 - (iteration - 1.0) / num_iterations) * args.learning_rate
        for step in range(args.num_steps):
            obs[step], dones[step] = next_obs, next_done
            with torch.no_grad():
                action, logprob, _, value = agent.get_action_and_value(next_obs)
            values[step], actions[step], logprobs[step] = value.flatten(), action, logprob
            stepped = time.perf_counter()
            next_obs, reward, terminations, truncations, infos = envs.step(action.numpy())
            timings["env_step"] += time.perf_counter() - stepped
            rewards[step] = torch.as_tensor(reward, dtype=torch.float32)
            next_obs = torch.as_tensor(next_obs, dtype=torch.float32)
            next_done = torch.as_tensor(np.logical_or(terminations, truncations), dtype=torch.float32)
            ended = infos.get("final_info", {})  # SAME_STEP: an ended episode's info, beside the reset's
            if "episode" in ended:
                returns_seen.extend(ended["episode"]["r"][ended["_episode"]].tolist())
        with torch.no_grad():  # GAE; an episode's end (time limit included) bootstraps nothing, as CleanRL does
            next_value = agent.get_value(next_obs).reshape(1, -1)
            advantages = torch.zeros_like(rewards)
            lastgaelam = 0
            for t in reversed(range(args.num_steps)):
                nextnonterminal = 1.0 - (next_done if t == args.num_steps - 1 else dones[t + 1])
                nextvalues = next_value if t == args.num_steps - 1 else values[t + 1]
                delta = rewards[t] + args.gamma * nextvalues * nextnonterminal - values[t]
                advantages[t] = lastgaelam = delta + args.gamma * args.gae_lambda * nextnonterminal * lastgaelam
            returns = advantages + values
        b_obs, b_actions = obs.reshape((-1, obs_size)), actions.reshape((-1, action_size))
        b_logprobs, b_advantages = logprobs.reshape(-1), advantages.reshape(-1)
        b_returns, b_values = returns.reshape(-1), values.reshape(-1)
        b_inds = np.arange(batch_size)
        updating = time.perf_counter()
        for _epoch in range(args.update_epochs):
            np.random.shuffle(b_inds)
            for start in range(0, batch_size, minibatch_size):
                mb = b_inds[start:start + minibatch_size]
                _, newlogprob, entropy, newvalue = agent.get_action_and_value(b_obs[mb], b_actions[mb])
                ratio = (newlogprob - b_logprobs[mb]).exp()
                mb_adv = b_advantages[mb]
                if args.norm_adv:
                    mb_adv = (mb_adv - mb_adv.mean()) / (mb_adv.std() + 1e-8)
                pg_loss = torch.max(-mb_adv * ratio,
                                    -mb_adv * torch.clamp(ratio, 1 - args.clip_coef, 1 + args.clip_coef)).mean()
                newvalue = newvalue.view(-1)
                if args.clip_vloss:
                    v_clipped = b_values[mb] + torch.clamp(newvalue - b_values[mb], -args.clip_coef, args.clip_coef)
                    v_loss = 0.5 * torch.max((newvalue - b_returns[mb]) ** 2, (v_clipped - b_returns[mb]) ** 2).mean()
                else:
                    v_loss = 0.5 * ((newvalue - b_returns[mb]) ** 2).mean()
                loss = pg_loss - args.ent_coef * entropy.mean() + v_loss * args.vf_coef
                optimizer.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(agent.parameters(), args.max_grad_norm)
                optimizer.step()
        timings["update"] += time.perf_counter() - updating
        if returns_seen:
            log(f"iteration {iteration}/{num_iterations}: {iteration * batch_size} steps, "
                f"mean return of the last 20 episodes {np.mean(returns_seen[-20:]):.1f}")
    normalizer = _normalizer(envs.envs[0])
    space = envs.single_action_space
    trained = Trained(agent, np.array(normalizer.obs_rms.mean), np.array(normalizer.obs_rms.var),
                      float(normalizer.epsilon), space.low, space.high, num_iterations * batch_size,
                      time.perf_counter() - started)
    envs.close()
    return trained


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="cleanrl_ppo.py", description=__doc__.split("\n")[0])
    for field in dataclasses.fields(Args):
        parser.add_argument("--" + field.name.replace("_", "-"), type=type(field.default) if field.type != "bool"
                            else lambda s: s.lower() in ("1", "true", "yes"), default=field.default)
    import f3r_env  # noqa: F401  (registers the env ids)

    torch.set_num_threads(1)
    train(Args(**vars(parser.parse_args(argv))))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
