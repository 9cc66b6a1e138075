"""ipu.gym: tasks as Gymnasium environments, one episode at a time (TaskEnv, checked by
Gymnasium's own env_checker) and many at once in the compiled loop (TaskVectorEnv,
checked against the model's kernels step by step). The vector tests share one task,
box stacking: the loop is compiled for each task's kernels, once per process."""

import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import ipu
import ipu.gym
from ipu.gym import IllegalAction, TaskEnv, TaskVectorEnv
from ipu.runtime.vector_step import new_memo

ROOT = Path(__file__).resolve().parents[1]
TASKS = ["box_stacking", "tiger", "rock_sample", "maze_4x3"]


@pytest.fixture(autouse=True)
def cache(monkeypatch, shared_cache):
    monkeypatch.setenv("IPU_CACHE_DIR", str(shared_cache))


def path_of(name: str) -> str:
    return str(ROOT / "tasks" / f"{name}.yaml")


def random_legal(mask: np.ndarray, rng) -> np.ndarray:
    """A random legal action per row of a mask (0 in a row with none)."""
    keys = np.where(mask, rng.random(mask.shape), -1.0)
    return keys.argmax(axis=-1)


@pytest.mark.parametrize("name", TASKS)
def test_gymnasium_env_checker_passes(name):
    env = gym.make("ipu/Task-v0", path=path_of(name), params={})
    with warnings.catch_warnings():
        warnings.simplefilter("error")           # the checker warns of what it doubts
        check_env(env.unwrapped)                 # every render mode, through the spec
    model = env.unwrapped.model
    assert env.action_space.n == model.n_actions
    assert env.observation_space.n == model.n_obs + 1
    assert env.unwrapped.observation_names[-1] == "nothing"


def test_a_loaded_task_or_a_path_makes_the_same_env():
    task = ipu.load(path_of("tiger"))
    by_task, by_path = TaskEnv(task), TaskEnv(path_of("tiger"))
    assert by_task.model is task.model
    assert by_path.action_names == by_task.action_names == ["listen", "open(left)",
                                                            "open(right)"]
    with pytest.raises(TypeError):
        TaskEnv(task, params={"discount": 0.5})


def test_seeded_episodes_repeat_and_steps_follow_the_mask():
    env = TaskEnv(path_of("rock_sample"))
    rng = np.random.default_rng(0)

    def episode(seed):
        obs, info = env.reset(seed=seed)
        seen = [obs]
        for _ in range(60):
            assert info["action_mask"].tolist() == env.model.legal_mask(env.state).tolist()
            obs, reward, terminated, truncated, info = env.step(
                random_legal(info["action_mask"], rng))
            seen.append((obs, reward))
            if terminated or truncated:
                assert not info["action_mask"].any()
                break
        return seen

    state = rng.bit_generator.state
    first = episode(3)
    rng.bit_generator.state = state
    assert episode(3) == first
    assert any(episode(seed) != first for seed in range(4, 8))


def test_the_horizon_truncates_and_a_goal_terminates():
    env = TaskEnv(path_of("box_stacking"))
    _, info = env.reset(seed=0)
    for t in range(1, env.model.horizon + 1):       # place and store one box, again and again
        legal = [env.action_names[a] for a in np.flatnonzero(info["action_mask"])]
        pick = next((n for n in legal if n.startswith("store")), legal[0])
        _, _, terminated, truncated, info = env.step(env.action_names.index(pick))
        assert not terminated and truncated == (t == env.model.horizon)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0)
    rover = TaskEnv(path_of("rock_sample"))          # the exit lies east: the goal
    rover.reset(seed=1)
    east = rover.action_names.index("move(east)")
    for moves in range(1, 10):
        _, reward, terminated, truncated, _ = rover.step(east)
        if terminated or truncated:
            break
    assert (moves, terminated, truncated, reward) == (4, True, False, 10.0)   # n = 4


def test_an_illegal_action_ends_the_episode_or_raises():
    env = TaskEnv(path_of("box_stacking"), illegal_reward=-5.0)
    _, info = env.reset(seed=0)
    illegal = int(np.flatnonzero(~info["action_mask"])[0])
    obs, reward, terminated, truncated, info = env.step(illegal)
    assert (obs, reward, terminated, truncated) == (env.nothing, -5.0, True, False)
    assert info["illegal_action"] and not info["action_mask"].any()
    strict = TaskEnv(env.task, illegal="raise")
    strict.reset(seed=0)
    with pytest.raises(IllegalAction, match="not legal now; legal: place"):
        strict.step(illegal)
    with pytest.raises(ValueError, match="is not in"):
        strict.step(strict.action_space.n)


def test_without_masks_an_env_checks_only_the_action_taken():
    env = TaskEnv(path_of("box_stacking"), action_masks=False)
    _, info = env.reset(seed=0)
    assert info == {}
    mask = env.model.legal_mask(env.state)
    _, _, terminated, _, info = env.step(int(np.flatnonzero(mask)[0]))
    assert not terminated and info == {}
    _, reward, terminated, _, info = env.step(int(np.flatnonzero(
        ~env.model.legal_mask(env.state))[0]))
    assert terminated and reward == -1.0 and info == {"illegal_action": True}


def test_render_draws_the_world_or_writes_the_state():
    env = TaskEnv(path_of("box_stacking"), render_mode="rgb_array")
    env.reset(seed=0)
    picture = env.render()
    assert picture.dtype == np.uint8 and picture.ndim == 3 and picture.shape[2] == 3
    assert (picture != 255).any()                     # something is drawn on the white
    text = TaskEnv(env.task, render_mode="ansi")
    text.reset(seed=0)
    assert text.render().startswith("t=0: start\nbase.coin=")
    with pytest.raises(ValueError, match="renders as ansi"):
        TaskEnv(path_of("tiger"), render_mode="rgb_array")


def test_without_a_horizon_the_simulation_limit_truncates():
    env = TaskEnv(path_of("tiger"))             # no goal, no horizon
    _, info = env.reset(seed=0)
    assert env.max_steps == 1000
    for t in range(1, 1001):
        _, _, terminated, truncated, info = env.step(0)          # listen
        assert not terminated and truncated == (t == 1000)


def test_make_vec_gives_the_compiled_vector_env():
    envs = gym.make_vec("ipu/Task-v0", num_envs=3, path=path_of("box_stacking"))
    assert isinstance(envs.unwrapped, TaskVectorEnv)
    assert envs.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    obs, info = envs.reset(seed=0)
    model = envs.unwrapped.model
    assert obs.tolist() == [model.n_obs] * 3
    assert info["action_mask"].shape == (3, model.n_actions)
    assert obs in envs.observation_space


@pytest.mark.parametrize("memo", ["as chosen", "full at once"])
def test_vector_steps_are_the_kernels_steps_with_next_step_autoreset(memo):
    # box stacking steps deterministically (no random draws), so each environment's
    # step can be replayed through the kernels from the state it was in
    task = ipu.load(path_of("box_stacking"))
    model, kernels = task.model, task.model.kernels
    assert model.n_uniforms == 0
    envs = TaskVectorEnv(task, num_envs=64)
    if memo == "full at once":       # 16 rows: most masks are computed, not remembered
        envs._memo = new_memo(model.state_size, model.n_actions, max_bytes=1)
        envs._memo_trial.choice = True
    rng = np.random.default_rng(1)
    _, info = envs.reset(seed=5)
    restarts = ended = 0
    was_ended = np.zeros(64, np.bool_)
    for _ in range(80):
        before = envs.states.copy()
        actions = random_legal(info["action_mask"], rng)
        obs, reward, terminated, truncated, info = envs.step(actions)
        for i in range(64):
            s = envs.states[i]
            if was_ended[i]:                       # restarted: the action is ignored
                restarts += 1
                assert (obs[i], reward[i], terminated[i], truncated[i]) == \
                    (envs.nothing, 0.0, False, False)
                assert model.starts(s) and s[model.layout.t] == 0
            else:
                out = np.empty_like(before[i])
                o, r, status = kernels.step(before[i], int(actions[i]), out, np.zeros(1))
                assert (s == out).all() and obs[i] == o and reward[i] == r
                assert terminated[i] == (status in (1, 2))
                assert truncated[i] == (status == 3)
            live = not (terminated[i] or truncated[i])
            expected = model.legal_mask(s) if live else np.zeros(model.n_actions, bool)
            assert (info["action_mask"][i] == expected).all()
        was_ended = terminated | truncated
        ended += int(was_ended.sum())
    assert restarts > ipu.gym.POOL_PER_ENV * 64 and ended >= restarts  # the pool refilled
    if memo == "full at once":
        assert envs._memo[3][0] == 8


def test_vector_env_is_reproducible_and_truncates_at_the_horizon():
    task = ipu.load(path_of("box_stacking"))
    store = [i for i, name in enumerate(task.model.action_names) if name.startswith("store")]
    runs = []
    for seed in (7, 7, 8):
        envs = TaskVectorEnv(task, num_envs=16)
        _, info = envs.reset(seed=seed)
        rng = np.random.default_rng(0)
        trace = []
        for k in range(1, envs.max_steps + 2):
            # place a box and store it again, to the horizon (see the TaskEnv test)
            mask = info["action_mask"]
            actions = random_legal(mask & ~mask[:, store].any(axis=1, keepdims=True), rng)
            actions = np.where(mask[:, store].any(axis=1),
                               np.array(store)[mask[:, store].argmax(axis=1)], actions)
            obs, reward, terminated, truncated, info = envs.step(actions)
            trace.append((obs.tolist(), reward.tolist()))
            assert not terminated.any()
            assert truncated.all() == (k == envs.max_steps)
        assert obs.tolist() == [envs.nothing] * 16 and info["action_mask"].any(axis=1).all()
        runs.append(trace)
    assert runs[0] == runs[1] and runs[0] != runs[2]


def test_vector_env_illegal_actions():
    task = ipu.load(path_of("box_stacking"))
    envs = TaskVectorEnv(task, num_envs=3, illegal_reward=-2.0)
    _, info = envs.reset(seed=0)
    legal, illegal = (int(np.flatnonzero(m)[0]) for m in (info["action_mask"][0],
                                                          ~info["action_mask"][0]))
    _, reward, terminated, _, info = envs.step([legal, illegal, legal])
    assert reward[1] == -2.0 and terminated.tolist() == [False, True, False]
    assert info["illegal_action"].tolist() == [False, True, False]
    assert info["_illegal_action"].tolist() == [False, True, False]
    strict = TaskVectorEnv(task, num_envs=2, illegal="raise")
    strict.reset(seed=0)
    with pytest.raises(IllegalAction, match="environment 1"):
        strict.step([legal, illegal])
    bare = TaskVectorEnv(task, num_envs=2, action_masks=False)
    assert bare.reset(seed=0)[1] == {}
    _, reward, terminated, _, info = bare.step([legal, illegal])
    assert terminated.tolist() == [False, True] and info["illegal_action"].tolist() == \
        [False, True]
