"""An SB3 ``MlpPolicy`` whose mean action is exactly zero where the target is centred.

:class:`CentredMlpPolicy` is Stable-Baselines3's ``ActorCriticPolicy`` (the ``MlpPolicy`` of
PPO: same networks, same Gaussian, same critic) with one change in the actor: its mean action is

    mu(x) = a(x) - a(c(x))

where ``a`` is the usual actor network and ``c(x)`` is the observation ``x`` with the entries in
``centre`` (index -> value) replaced by those values; for the first PPO policy's camera-rate
interface (``agents/policies/ppo_v0``) the line of sight set to the optical axis (0, 0, 1) and the
magnified pointing-error features to zero, the joint angles kept. So ``mu`` is zero, exactly and
whatever the weights, whenever the target sits centred in the image: the interface then asks for
no correction beyond its feed-forward, and no learned bias can leave a steady pointing offset
(which a plain network's output, never exactly zero there, does). Away from the centre ``mu`` is
as free as the plain network's. The critic is unchanged.

This module imports torch: it is imported when such a policy is trained or loaded (the policy
class that ``agents/policies/ppo_v0``'s model names).
"""

from __future__ import annotations

from typing import Any

import torch as th
from stable_baselines3.common.policies import ActorCriticPolicy

__all__ = ["CentredMlpPolicy"]


class CentredMlpPolicy(ActorCriticPolicy):
    """``ActorCriticPolicy`` with the centred mean action (module docstring).

    Args:
        centre: observation index -> the value that index takes at the centred reference (indices
            of the policy's observation, as the policy sees it: after any normalization).
        *args, **kwargs: those of ``ActorCriticPolicy`` (``net_arch``, ``activation_fn``, ...).
    """

    def __init__(self, *args: Any, centre: dict[int, float] | None = None, **kwargs: Any):
        super().__init__(*args, **kwargs)
        if self.use_sde:
            raise ValueError("CentredMlpPolicy supports the diagonal Gaussian only (use_sde=False)")
        if not centre:
            raise ValueError("CentredMlpPolicy needs centre: a non-empty {observation index: value}")
        size = self.observation_space.shape[0]
        bad = [i for i in centre if not 0 <= int(i) < size]
        if bad:
            raise ValueError(f"centre indices must be in [0, {size}) (the observation's length), got {bad}")
        self.centre = {int(i): float(v) for i, v in centre.items()}
        self.register_buffer("_centre_index", th.tensor(sorted(self.centre), dtype=th.long), persistent=False)
        self.register_buffer("_centre_value", th.tensor([self.centre[i] for i in sorted(self.centre)]),
                             persistent=False)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {**super()._get_constructor_parameters(), "centre": self.centre}

    def centred(self, obs: th.Tensor) -> th.Tensor:
        """``c(x)``: ``obs`` with the centre's entries set to their values."""
        reference = obs.clone()
        reference[..., self._centre_index] = self._centre_value.to(obs.dtype)
        return reference

    def _actor(self, obs: th.Tensor) -> th.Tensor:
        features = super(ActorCriticPolicy, self).extract_features(obs, self.pi_features_extractor)
        return self.action_net(self.mlp_extractor.forward_actor(features))

    def mean_action(self, obs: th.Tensor) -> th.Tensor:
        """``mu(x) = a(x) - a(c(x))``, the Gaussian's mean."""
        obs = obs.float()
        # Two passes of the same shape, not one concatenated batch: a row's float32 result can depend
        # on where it sits in a batch, and the zero at the centre must be exact.
        return self._actor(obs) - self._actor(self.centred(obs))

    def _distribution(self, obs: th.Tensor):
        return self.action_dist.proba_distribution(self.mean_action(obs), self.log_std)

    def forward(self, obs: th.Tensor, deterministic: bool = False):
        distribution = self._distribution(obs)
        actions = distribution.get_actions(deterministic=deterministic)
        log_prob = distribution.log_prob(actions)
        return actions.reshape((-1, *self.action_space.shape)), self.predict_values(obs), log_prob

    def evaluate_actions(self, obs: th.Tensor, actions: th.Tensor):
        distribution = self._distribution(obs)
        return self.predict_values(obs), distribution.log_prob(actions), distribution.entropy()

    def get_distribution(self, obs: th.Tensor):
        return self._distribution(obs)
