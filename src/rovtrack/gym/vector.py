"""``rovtrack/Tracking-v0`` as a native ``gymnasium.vector.VectorEnv``: every env stepped in one
compiled call (``prange`` over envs, as ``sim/kernel.run_batch``), Gymnasium 1.x API, the
pattern of Gymnasium's ``CartPoleVectorEnv`` (docs/gym.md).

>>> envs = gymnasium.make_vec("rovtrack/Tracking-v0", num_envs=1024,
...                           vectorization_mode="vector_entry_point", action="residual")

Autoreset: ``NEXT_STEP`` (the default, declared in ``metadata["autoreset_mode"]``): the step
after an env's episode ends resets it, returning its first observation with reward 0 and both
flags False, whatever its action. ``SAME_STEP`` (``autoreset_mode=...``): an env whose episode
ends is reset in the same step; its last observation is ``info["final_obs"][i]`` (mask
``info["_final_obs"]``) and its metrics ``info["final_info"]["metrics"][i]``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .config import GymConfigError
from .core import EnvBatch
from .env import EnvConfig, campaign_seed, make_spaces
from .features import HOLD, RESET, STEP

MODES = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP)


class TrackingVectorEnv(VectorEnv):
    """``num_envs`` tracking episodes; the options are :class:`~.config.EnvConfig`'s, plus
    ``workers`` (threads; default all of numba's) and ``autoreset_mode``.

    Episode ``i`` after ``reset(seed=S)`` (numbered as the episodes start) is run ``i`` of the
    Monte Carlo campaign ``S`` of the scenario (:mod:`.core`).
    """

    metadata: dict[str, Any] = {  # noqa: RUF012 -- gymnasium's protocol
        "render_modes": [],
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        render_mode: str | None = None,
        workers: int | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        **options: Any,
    ) -> None:
        mode = AutoresetMode(autoreset_mode)
        if mode not in MODES:
            raise GymConfigError("autoreset_mode", "NextStep or SameStep", autoreset_mode)
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        self.render_mode = render_mode
        self.config = EnvConfig.from_kwargs(**options)
        self.batch = EnvBatch(self.config, num_envs, workers)
        self.num_envs = num_envs
        self.single_action_space, self.single_observation_space = make_spaces(self.batch)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self._done = np.zeros(num_envs, dtype=np.bool_)
        self._ended = False  # any of _done
        self._started = False

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        batch = self.batch
        everyone = np.ones(self.num_envs, dtype=np.bool_)
        batch.draw(everyone, campaign_seed(batch, seed, self.np_random, not self._started))
        self._started = True
        batch.call(RESET)
        self._done[:] = False
        self._ended = False
        return batch.obs.copy(), {}

    def step(self, actions):
        batch = self.batch
        if self.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP:
            return self._step_same(actions)
        if self._ended:  # the envs whose episode ended last step start again
            restart = self._done
            batch.draw(restart)
            batch.call(np.where(restart, RESET, STEP), actions)
            terminated = batch.stop & ~restart
            truncated = batch.trunc & ~restart
        else:
            batch.call(STEP, actions)
            terminated, truncated = batch.stop.copy(), batch.trunc.copy()
        self._done = terminated | truncated
        self._ended = bool(self._done.any())
        return batch.obs.copy(), batch.reward.copy(), terminated, truncated, {}

    def _step_same(self, actions):
        batch = self.batch
        batch.call(STEP, actions)
        terminated, truncated = batch.stop.copy(), batch.truncated
        obs, reward = batch.obs.copy(), batch.reward.copy()
        done = terminated | truncated
        info: dict[str, Any] = {}
        if done.any():
            final = np.empty(self.num_envs, dtype=object)
            metrics = np.empty(self.num_envs, dtype=object)
            for r in np.flatnonzero(done):
                final[r] = obs[r].copy()
                metrics[r] = batch.episode_metrics(int(r))
            batch.draw(done)
            batch.call(np.where(done, RESET, HOLD))
            obs[done] = batch.obs[done]
            info = {
                "final_obs": final,
                "_final_obs": done,
                "final_info": {"metrics": metrics, "_metrics": done},
                "_final_info": done,
            }
        return obs, reward, terminated, truncated, info

    def episode_metrics(self, i: int) -> dict[str, Any]:
        """Env ``i``'s episode so far (or just ended) as ``rovtrack run``'s metrics."""
        return self.batch.episode_metrics(i)
