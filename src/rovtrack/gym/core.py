"""What both environments share: :class:`EnvBatch`, ``N`` tracking episodes on the compiled
engine, their draws, spaces and compiled step.

An episode is one closed loop of the scenario (:meth:`~rovtrack.scenario.Scenario.build`)
whose command comes from the agent: its plant, disturbances, initial state and ocean drawn
from ``[uncertainty]`` exactly as a Monte Carlo campaign draws run ``i``
(:func:`rovtrack.montecarlo.sampling.sample_run`): episode ``i`` after ``reset(seed=S)`` is
campaign ``S``'s run ``i`` (episodes are numbered in the order they start, env by env).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..metrics import finish
from ..montecarlo.sampling import build_run, nominal_run, sample_run
from ..scenario import load_scenario
from ..sim.layout import OK
from ..sim.stepper import Stepper
from .config import EnvConfig, GymConfigError, whole_steps
from .features import CONFIG, STEP
from .spaces import action_scaling, observation_layout, scale_estimate


class EnvBatch:
    """``num_envs`` episodes stepped together (one compiled call per :meth:`step`).

    Attributes
    ----------
    config : the options.  scenario : the loaded scenario.  stepper : the runs.
    repeat : steps of ``dt`` per action.  steps : steps of an episode.
    action_size, obs_size : the spaces' sizes; ``obs_names`` names each observation entry.
    obs (N, D) float32, reward (N,), stop (N,) bool, trunc (N,) bool: the last call's
    outputs (``trunc``: at the episode's last step and not stopped).
    """

    def __init__(self, config: EnvConfig, num_envs: int, workers: int | None = None) -> None:
        if not isinstance(num_envs, int) or num_envs < 1:
            raise GymConfigError("num_envs", "a whole number >= 1", num_envs)
        self.config = config
        self.scenario = load_scenario(config.scenario)
        dt = self.scenario.dt
        self.dt = dt
        self.repeat = whole_steps("action_dt", config.action_dt, dt, 1)
        self.steps = whole_steps("duration", config.duration, dt, self.scenario.steps)
        stride = whole_steps("horizon_dt", config.horizon_dt, dt, self.repeat)
        self.campaign = 0 if config.seed is None else int(config.seed)
        self.episodes = 0
        self.params: list[Any] = [nominal_run(self.scenario)] * num_envs
        loops = [self._loop(self.params[0])] * num_envs  # one loop packed N times
        self.has_observer = bool(getattr(loops[0].controller, "has_observer", False))
        if config.estimate and not self.has_observer:
            raise GymConfigError("estimate", "a base controller with an observer", config.base)
        self.stepper = Stepper(loops, workers)
        self.dof = loops[0].plant.dof
        self.thrusters = loops[0].allocator.config.count
        offset, scale = action_scaling(config, loops[0].allocator.config)
        self.offset, self.scale = offset, scale
        self.action_size = offset.size
        self.obs_names, obs_scale = observation_layout(config, self.dof, self.action_size)
        scale_estimate(self.obs_names, obs_scale, loops[0].allocator.config)
        self.obs_scale = obs_scale
        self.obs_size = obs_scale.size
        self.weight = _weights(config, self.dof)
        self.cfg = CONFIG.pack(
            action=float(_action_tag(config.action)),
            repeat=float(self.repeat),
            horizon=float(config.horizon),
            stride=float(stride),
            estimate=float(config.estimate),
            last=float(config.last_action),
            bound=config.bound,
            effort=config.effort,
            smooth=config.smoothness,
            divergence=config.divergence_penalty,
            max_error=config.max_error,
        )
        r, a = num_envs, self.action_size
        self.actions = np.zeros((r, a))
        self.prev = np.zeros((r, a))
        self.cmd = np.zeros((r, a))
        self.rot = np.zeros((r, 9))
        self.obs = np.zeros((r, self.obs_size), dtype=np.float32)
        self.reward = np.zeros(r)
        self.stop = np.zeros(r, dtype=np.bool_)
        self.trunc = np.zeros(r, dtype=np.bool_)
        self.what = np.full(r, STEP, dtype=np.int64)
        self._args = self._arguments()
        self._parallel = r > 1 and self.stepper.workers > 1
        from . import features  # numba's compiled code: only once an env is made

        self._kernel = features.step_envs if self._parallel else features.step_env
        self._entry = None

    def _arguments(self) -> tuple:
        """The compiled step's arguments: this object's arrays, the same ones at every call."""
        st = self.stepper
        return (
            st.packed,
            st.ws,
            st.k,
            st.reason,
            self.what,
            self.cfg,
            self.offset,
            self.scale,
            self.weight,
            self.obs_scale,
            self.actions,
            self.prev,
            self.cmd,
            self.rot,
            self.obs,
            self.reward,
            self.stop,
            self.trunc,
            np.zeros((1, 1)),
            st.launch,
        )

    @property
    def num_envs(self) -> int:
        return self.stepper.k.size

    def _loop(self, params):
        loop = build_run(self.scenario, params, self.config.base)
        loop.steps = self.steps
        return loop

    def draw(self, rows: np.ndarray, seed: int | None = None) -> None:
        """Give the envs ``rows`` their next episodes' closed loops (after ``reset(seed)``
        the campaign starts again at ``seed``'s run 0)."""
        if seed is not None:
            if not 0 <= int(seed) < 2**63:
                raise GymConfigError("seed", "a whole number in [0, 2**63)", seed)
            self.campaign, self.episodes = int(seed), 0
        for r in np.flatnonzero(rows):
            if self.config.randomize:
                params = sample_run(self.scenario, self.campaign, self.episodes)
                self.stepper.replace(int(r), self._loop(params))
                self.params[r] = params
            self.episodes += 1

    def call(self, what: np.ndarray | int = STEP, actions: np.ndarray | None = None) -> None:
        """One compiled call: by ``what`` (one value for every env or one per env:
        ``features.STEP``, ``RESET``, ``HOLD``) env ``r`` takes its row of ``actions``
        (normalized, any shape of ``num_envs x action_size`` values) for one control period,
        starts its episode or is left alone; the others' observation, reward and stop flag
        are then in :attr:`obs`, :attr:`reward`, :attr:`stop`."""
        if actions is not None:
            if self.num_envs == 1:
                self.actions[0] = actions
            else:
                self.actions[:] = actions
        self.what[:] = what
        if self._entry is None:  # the first call: compiles or loads the machine code
            self.stepper._launch(self._kernel, self._args, self._parallel)
            self._entry = self.stepper._entries[self._kernel]
        elif self._parallel:  # straight to the machine code (stepper._launch's lock)
            self.stepper.launch_entry(self._entry, self._args)
        else:
            self._entry(*self._args)

    @property
    def truncated(self) -> np.ndarray:
        """(N,) the episodes at their last step (and not stopped): a copy of :attr:`trunc`."""
        return self.trunc.copy()

    def episode_metrics(self, r: int) -> dict[str, Any]:
        """Env ``r``'s episode so far as ``rovtrack run``'s metrics (``metrics.finish`` over
        the steps done), with ``diverged`` and ``reason``."""
        st = self.stepper
        steps = max(int(st.k[r]), 1)
        out = finish(st.ws.acc[r], self.dof, self.thrusters, steps, self.dt, self.has_observer)
        out["diverged"] = bool(st.reason[r] != OK)
        return out


def _action_tag(action: str) -> int:
    from ..kinds import ACTIONS

    return ACTIONS.tag(action)


def _weights(config: EnvConfig, dof: int) -> np.ndarray:
    if config.error_weights is None:
        w = np.zeros(dof)
        w[[0, 1, 2, dof - 1]] = 1.0
        return w
    w = np.asarray(config.error_weights, dtype=float)
    if w.shape != (dof,) or not np.all(np.isfinite(w)) or np.any(w < 0):
        raise GymConfigError(
            "error_weights", f"{dof} finite numbers >= 0 (one per DoF)", config.error_weights
        )
    return w
