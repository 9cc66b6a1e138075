"""A task as a Gymnasium environment: one episode at a time (``TaskEnv``), or many at
once in one compiled loop (``TaskVectorEnv``).

    import gymnasium as gym
    import ipu.gym                                    # registers ipu/Task-v0
    env = gym.make("ipu/Task-v0", path="tasks/tiger.yaml", params={})
    envs = gym.make_vec("ipu/Task-v0", num_envs=1024, path="tasks/tiger.yaml")

An action is an index into the task's grounded actions (``env.action_names``); an
observation is one of the task's observation symbols (``env.observation_names``), plus
one more, "nothing", which ``reset`` returns (nothing has been seen yet) and a step
that ended the episode with an illegal action. The reward is the model's reward of the
step, undiscounted (the task's discount is ``env.discount``). A goal or a risk
terminates the episode; the task's horizon truncates it (without a horizon, the
simulation's limit of steps does). ``info["action_mask"]`` says which actions are
legal, all False once the episode has ended; ``action_masks=False`` leaves it out (in
a task with many actions and costly preconditions, box stacking's, the mask is most
of a step's cost). An illegal action ends the episode with ``illegal_reward``
(``illegal="terminate"``, the default), or raises IllegalAction (``illegal="raise"``).

The environment steps the task's own compiled kernels, so it is the model that
``ipu simulate`` and the planners use, not a copy of it.
"""

from __future__ import annotations

import os

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ipu.runtime.simulate import SIMULATION_STEPS

ENV_ID = "ipu/Task-v0"
NOTHING = "nothing"                  # the name of the observation of having seen nothing
GOAL, RISK, HORIZON = 1, 2, 3
ILLEGAL_POLICIES = ("terminate", "raise")
POOL_PER_ENV = 4                     # initial states drawn per environment at a time
MASK_MEMO = 65_536                   # states whose legal mask TaskEnv remembers


class IllegalAction(ValueError):
    """An action that is not legal in the environment's state (with illegal="raise")."""


def load_task(task=None, path=None, params=None, prefs=None):
    """The ipu.api.Task an environment runs: ``task`` itself, or the task file at
    ``task`` or ``path`` loaded with ``params`` (as ipu.load takes them)."""
    from ipu.api import Task, load
    if isinstance(task, Task):
        if path is not None or params:
            raise TypeError("give a loaded task or a path with params, not both")
        return task
    source = task if task is not None else path
    if not isinstance(source, (str, os.PathLike)):
        raise TypeError("TaskEnv needs a task (ipu.load(...)) or the path of a task file")
    return load(source, prefs, **(params or {}))


def render_modes(model) -> list[str]:
    """Text for every task; pictures for a task whose world: section lays out bodies."""
    return ["ansi", "rgb_array"] if model.task.world is not None else ["ansi"]


def step_limit(model) -> int:
    """Steps after which an episode is truncated: the horizon, or the simulation's
    limit for a task without one."""
    return model.horizon or SIMULATION_STEPS


def check_illegal_policy(illegal: str) -> str:
    if illegal not in ILLEGAL_POLICIES:
        raise ValueError(f"illegal={illegal!r}: choose one of {', '.join(ILLEGAL_POLICIES)}")
    return illegal


class TaskEnv(gym.Env):
    """One episode at a time of a task's model (see the module's docstring)."""

    metadata = {"render_modes": ["ansi", "rgb_array"], "render_fps": 2}

    def __init__(self, task=None, *, path=None, params=None, prefs=None,
                 render_mode: str | None = None, illegal: str = "terminate",
                 illegal_reward: float = -1.0, action_masks: bool = True):
        self.task = load_task(task, path, params, prefs)
        self.model = model = self.task.model
        self.metadata = {**TaskEnv.metadata, "render_modes": render_modes(model)}
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode={render_mode!r}: task {model.task.name} renders "
                             f"as {' or '.join(self.metadata['render_modes'])}")
        self.render_mode = render_mode
        self.illegal, self.illegal_reward = check_illegal_policy(illegal), float(illegal_reward)
        self.action_masks = bool(action_masks)
        self.action_space = spaces.Discrete(model.n_actions)
        self.observation_space = spaces.Discrete(model.n_obs + 1)
        self.action_names = list(model.action_names)
        self.observation_names = [*model.obs_names, NOTHING]
        self.nothing = model.n_obs
        self.discount, self.max_steps = float(model.discount), step_limit(model)
        self._kernels, self._width = model.kernels, max(model.n_uniforms, 1)
        # a mask is a pure function of the state and may cost more than the step
        # (box stacking's preconditions): remembered by state, as the vector env does
        self._masks: dict[bytes, np.ndarray] = {}
        self.state = None                # the true state (hidden parts included)
        self._mask = None                # the legal mask of the state, with action_masks
        self.steps, self.ended, self.last = 0, True, "start"

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        start_seed = int(self.np_random.integers(2**62))
        self.state = self.model.sample_initial(1, start_seed)[0].copy()
        self.steps, self.ended, self.last = 0, False, "start"
        self._mask = self._legal_mask() if self.action_masks else None
        return self.nothing, self._info()

    def step(self, action):
        if self.state is None or self.ended:
            raise RuntimeError("the episode has ended (or not begun): call reset() first")
        a = int(action)
        if not 0 <= a < self.model.n_actions:
            raise ValueError(f"action {action!r} is not in {self.action_space}")
        if not self._legal(a):
            return self._illegal_step(a)
        u = self.np_random.random(self._width)
        out = np.empty_like(self.state)
        obs, reward, status = self._kernels.step(self.state, a, out, u)
        if status < 0:
            raise self.model.fault_error(status)
        self.state, self.steps = out, self.steps + 1
        terminated = status in (GOAL, RISK)
        truncated = status == HORIZON or (not terminated and self.steps >= self.max_steps)
        self.ended = terminated or truncated
        self.last = f"{self.action_names[a]} -> {self.observation_names[obs]}"
        if self.action_masks:
            self._mask = self._legal_mask()
        return int(obs), float(reward), terminated, truncated, self._info()

    def _illegal_step(self, a: int):
        """The model gives an illegal action no meaning: raise, or end the episode
        there, the state as it was, with the penalty."""
        if self.illegal == "raise":
            legal = [self.action_names[b] for b in np.flatnonzero(self.model.legal_mask(
                self.state))]
            raise IllegalAction(f"{self.action_names[a]} is not legal now; legal: "
                                f"{', '.join(legal) or 'none'}")
        self.ended, self.last = True, f"{self.action_names[a]}: illegal"
        if self.action_masks:
            self._mask = self._legal_mask()
        return self.nothing, self.illegal_reward, True, False, \
            {**self._info(), "illegal_action": True}

    def _legal(self, a: int) -> bool:
        """Whether action a is legal now: the mask already says, when there is one."""
        if self.action_masks:
            return bool(self._mask[a])
        return bool(self._kernels.legal(self.state, a))

    def _legal_mask(self) -> np.ndarray:
        """The actions legal now; none once the episode has ended (an illegal action
        leaves a running state behind, but the episode is over all the same)."""
        if self.ended:
            return np.zeros(self.model.n_actions, np.bool_)
        key = self.state.tobytes()
        mask = self._masks.get(key)
        if mask is None:
            mask = self.model.legal_mask(self.state)
            if len(self._masks) < MASK_MEMO:
                self._masks[key] = mask
        return mask

    def _info(self) -> dict:
        return {"action_mask": self._mask.copy()} if self.action_masks else {}

    def render(self):
        if self.render_mode is None or self.state is None:
            return None
        caption = f"t={self.steps}: {self.last}"
        if self.render_mode == "ansi":
            return f"{caption}\n{self.model.describe_state(self.state)}\n"
        from ipu.app.pymunk_world import state_picture
        return np.asarray(state_picture(self.model, self.state, caption).convert("RGB"))


class TaskVectorEnv(VectorEnv):
    """``num_envs`` episodes of one task, stepped together by one compiled loop
    (runtime/vector_step.py) with Gymnasium's default next-step autoreset: the step
    after an episode ends starts it again (that step's action is ignored; it returns
    "nothing", reward 0, neither terminated nor truncated). Same spaces, rewards, masks
    and illegal-action policy as TaskEnv; infos are batched as SyncVectorEnv batches
    them (``info["action_mask"]`` with ``info["_action_mask"]``). No rendering: render
    one episode with TaskEnv. The loop is compiled for the task's kernels at the first
    reset (seconds, once per task and process)."""

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, task=None, num_envs: int = 1, *, path=None, params=None, prefs=None,
                 illegal: str = "terminate", illegal_reward: float = -1.0,
                 action_masks: bool = True, render_mode: str | None = None):
        from ipu.runtime.vector_step import MemoTrial, new_memo
        if render_mode is not None:
            raise ValueError("TaskVectorEnv does not render: render one episode with TaskEnv")
        if num_envs < 1:
            raise ValueError(f"num_envs={num_envs}: at least one environment")
        self.task = load_task(task, path, params, prefs)
        self.model = model = self.task.model
        self.num_envs, self.render_mode = int(num_envs), None
        self.illegal, self.illegal_reward = check_illegal_policy(illegal), float(illegal_reward)
        self.action_masks = bool(action_masks)
        self.single_action_space = spaces.Discrete(model.n_actions)
        self.single_observation_space = spaces.Discrete(model.n_obs + 1)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_names = list(model.action_names)
        self.observation_names = [*model.obs_names, NOTHING]
        self.nothing = model.n_obs
        self.discount, self.max_steps = float(model.discount), step_limit(model)
        kernels = model.kernels
        self._kernels = (kernels.step, kernels.legal, kernels.legal_all)
        self._memo = new_memo(model.state_size, model.n_actions)
        self._memo_trial = MemoTrial()
        self.states = None               # int32[num_envs, state_size]: the true states

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        n = self.num_envs
        self._seed = int(self.np_random.integers(2**62))
        self._draws, self._steps = np.zeros(n, np.int64), np.zeros(n, np.int64)
        self._pool, self._pool_next = self._draw_pool(), 0
        self.states = np.zeros((n, self.model.state_size), np.int32)
        self._ended = np.ones(n, np.bool_)          # every environment restarts
        self._mask = self._no_masks()
        obs, _, _, _, info = self._advance(np.zeros(n, np.int64))
        return obs, info

    def step(self, actions):
        if self.states is None:
            raise RuntimeError("call reset() before step()")
        return self._advance(self._checked(actions))

    def _advance(self, actions: np.ndarray):
        """One step of the compiled loop for every environment."""
        from ipu.runtime.vector_step import pool_rows, step_envs
        self._keep_pool_full()
        rows, self._pool_next = pool_rows(self._ended, self._pool_next)
        n = self.num_envs
        obs, reward = np.zeros(n, np.int64), np.zeros(n)
        terminated, truncated, illegal = (np.zeros(n, np.bool_) for _ in range(3))
        mask, faults = self._no_masks(), np.zeros(n, np.int64)
        self._memo_trial.timed(lambda use_memo: step_envs(
            *self._kernels, self.states, actions, self._ended, self.action_masks,
            self._mask, self._memo, use_memo, self._pool, rows, self._seed, self._draws,
            self._steps, self.max_steps, self.model.n_uniforms, self.illegal_reward,
            self.nothing, obs, reward, terminated, truncated, illegal, mask, faults))
        if faults.any():
            raise self.model.fault_error(int(faults[np.flatnonzero(faults)[0]]))
        self._mask = mask
        info = self._info()
        if illegal.any():
            info["illegal_action"], info["_illegal_action"] = illegal.copy(), illegal
        return obs, reward, terminated, truncated, info

    def _checked(self, actions) -> np.ndarray:
        """The actions as int64[num_envs]; out-of-range ones refused, illegal ones too
        with illegal="raise" (an environment that restarts this step takes any)."""
        actions = np.ascontiguousarray(actions, np.int64).reshape(-1)
        if actions.shape[0] != self.num_envs:
            raise ValueError(f"{actions.shape[0]} actions for {self.num_envs} environments")
        if ((actions < 0) | (actions >= self.model.n_actions)).any():
            raise ValueError(f"actions must lie in 0..{self.model.n_actions - 1}")
        if self.illegal == "raise":
            bad = ~self._ended & ~self._legal_now(actions)
            if bad.any():
                i = int(np.flatnonzero(bad)[0])
                raise IllegalAction(f"environment {i}: {self.action_names[actions[i]]} is "
                                    f"not legal now ({int(bad.sum())} illegal actions)")
        return actions

    def _legal_now(self, actions: np.ndarray) -> np.ndarray:
        """Whether each environment's action is legal in its state."""
        if self.action_masks:
            return self._mask[np.arange(self.num_envs), actions]
        return np.array([self.model.kernels.legal(s, int(a))
                         for s, a in zip(self.states, actions)], np.bool_)

    def _no_masks(self) -> np.ndarray:
        """Masks with nothing legal yet (empty ones when masks are not asked for)."""
        return np.zeros((self.num_envs, self.model.n_actions if self.action_masks else 0),
                        np.bool_)

    def _info(self) -> dict:
        if not self.action_masks:
            return {}
        return {"action_mask": self._mask.copy(), "_action_mask": np.ones(self.num_envs,
                                                                           np.bool_)}

    def _draw_pool(self) -> np.ndarray:
        """Initial states from the model's sampler (start conditions met), seeded from
        the environment's generator."""
        size = POOL_PER_ENV * self.num_envs
        return self.model.sample_initial(size, int(self.np_random.integers(2**62)))

    def _keep_pool_full(self) -> None:
        """Enough unused initial states for every environment to restart at once."""
        if self._pool.shape[0] - self._pool_next < self.num_envs:
            self._pool = np.concatenate([self._pool[self._pool_next:], self._draw_pool()])
            self._pool_next = 0


def register() -> None:
    """ipu/Task-v0 for gymnasium.make and gymnasium.make_vec (the vector entry point
    is TaskVectorEnv, so make_vec steps every environment in one compiled loop)."""
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="ipu.gym:TaskEnv",
                     vector_entry_point="ipu.gym:TaskVectorEnv")


register()
