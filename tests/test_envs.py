"""The Gymnasium environment ``legsim/Quadruped-v0`` (legsim/envs/): Gymnasium's own checker
passes, a seed gives the same episode bit for bit, the documented reward, fall termination and
duration truncation hold, and it runs inside an AsyncVectorEnv."""

import importlib.util

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import legsim.envs  # noqa: F401  (registers the environment)
from legsim.core.errors import LegsimInputError
from legsim.envs.quadruped import REWARD_WEIGHTS

ENV = "legsim/Quadruped-v0"


def test_gymnasium_check_env_passes():
    env = gymnasium.make(ENV, duration_s=0.5).unwrapped
    check_env(env, skip_render_check=True)


def _rollout(seed: int, steps: int) -> list[tuple]:
    """(obs, reward, terminated, truncated) of ``steps`` steps with actions drawn from ``seed``;
    an ended episode is reset without a seed (the env's generator draws the next one)."""
    env = gymnasium.make(ENV, duration_s=2.0, target_scale_rad=0.3).unwrapped
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    out = [(obs, 0.0, False, False)]
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        out.append((obs, reward, terminated, truncated))
        if terminated or truncated:
            obs, _ = env.reset()
    return out


def test_the_same_seed_gives_the_same_1000_steps_bit_for_bit():
    """1000 steps of 10 ms with random joint targets, episodes of 2 s (so resets without a seed
    are inside): equal arrays, rewards and flags; another seed (sensor noise, actions) differs."""
    first, second = _rollout(7, 1000), _rollout(7, 1000)
    assert sum(step[2] or step[3] for step in first) >= 4  # episodes ended (falls) and were reset within them
    for a, b in zip(first, second):
        assert np.array_equal(a[0], b[0]) and a[1:] == b[1:]
    other = _rollout(8, 20)
    assert not all(np.array_equal(a[0], b[0]) for a, b in zip(first[1:20], other[1:20]))


def test_standing_still_earns_the_tracking_terms():
    """joint_targets = the standing pose under a zero command, every realism model off: the
    trunk is still, so both exp terms are ≈ 1 and the penalties small: r ≈ 1.0 + 0.5 = 1.5 less
    2e-4 Σ τ² (the held weight, ≈ 12 × (2 N·m)² → ~0.01)."""
    env = gymnasium.make(ENV, scenario="ideal", sets=("command.vx=0.0",), duration_s=1.0).unwrapped
    env.reset(seed=0)
    for _ in range(50):
        _, reward, terminated, truncated, _ = env.step(np.zeros(12))
    assert not (terminated or truncated)
    torque = env.loop.torque_cmd
    expected = REWARD_WEIGHTS["velocity"] + REWARD_WEIGHTS["yaw_rate"] - REWARD_WEIGHTS["torque"] * torque @ torque
    assert reward == pytest.approx(expected, abs=0.01)
    assert 1.3 < reward < 1.5


def test_no_torque_falls_and_terminates_before_the_duration():
    """Zero joint torques: the 12 kg trunk drops onto its belly, a fall (fall.min_height)."""
    env = gymnasium.make(ENV, scenario="ideal", action="torques", duration_s=3.0).unwrapped
    env.reset(seed=0)
    for step in range(300):
        _, _, terminated, truncated, info = env.step(np.zeros(12))
        if terminated or truncated:
            break
    assert terminated and not truncated and info["status"] == "fell" and info["time_s"] < 3.0


@pytest.mark.parametrize("truth", [False, True])
def test_observations_come_from_the_robot_side_unless_the_truth_is_asked(truth):
    """The joint block of the observation is q − q_stand of the encoders over the joint bus
    (noise, 1e-4 rad quantisation) or, with observe_truth, of the simulator's joints."""
    env = gymnasium.make(ENV, duration_s=0.5, observe_truth=truth).unwrapped
    env.reset(seed=0)
    for _ in range(5):
        obs = env.step(np.zeros(12))[0]
    loop = env.loop
    seen = loop.truth.q if truth else loop.state.q
    np.testing.assert_array_equal(obs[9:21], (seen - env.q_stand).astype(np.float32))
    assert not np.array_equal(loop.state.q, loop.truth.q)  # the two differ: the check can fail


def test_the_episode_is_truncated_at_the_duration():
    env = gymnasium.make(ENV, duration_s=0.05).unwrapped
    env.reset(seed=0)
    flags = [env.step(np.zeros(12))[2:4] for _ in range(5)]
    assert flags == [(False, False)] * 4 + [(False, True)]


@pytest.mark.parametrize("kwargs, text", [({"action": "velocity"}, "action 'velocity': expected one of joint_targets, torques"),
                                          ({"step_dt_s": 0.0015}, "step_dt_s 0.0015: expected a positive multiple"),
                                          ({"scenario": "nowhere"}, "nowhere")])  # fmt: skip
def test_bad_arguments_are_one_line(kwargs, text):
    with pytest.raises(LegsimInputError) as err:
        gymnasium.make(ENV, **kwargs)
    assert text in str(err.value) and "\n" not in str(err.value)


def test_four_envs_in_an_async_vector_env_equal_the_single_env():
    """AsyncVectorEnv(4).reset(seed=10) seeds its envs 10..13: each sub-env's observations after
    5 steps equal a single env reset with that seed."""
    make = lambda: gymnasium.make(ENV, duration_s=1.0)  # noqa: E731
    vector = gymnasium.vector.AsyncVectorEnv([make] * 4)
    try:
        obs, _ = vector.reset(seed=10)
        for _ in range(5):
            obs, *_ = vector.step(np.zeros((4, 12), dtype=np.float32))
    finally:
        vector.close()
    for i in (0, 3):
        single = make().unwrapped
        single.reset(seed=10 + i)
        for _ in range(5):
            expected = single.step(np.zeros(12))[0]
        np.testing.assert_array_equal(obs[i], expected)


@pytest.mark.skipif(importlib.util.find_spec("stable_baselines3") is None, reason="stable-baselines3 not installed")
def test_ppo_smoke():
    """The examples/ PPO script's setup learns for a few hundred steps without error."""
    from stable_baselines3 import PPO

    env = gymnasium.make(ENV, duration_s=1.0)
    model = PPO("MlpPolicy", env, n_steps=128, batch_size=64, n_epochs=1, seed=0, verbose=0)
    model.learn(total_timesteps=256)
    action, _ = model.predict(env.reset(seed=0)[0], deterministic=True)
    assert env.action_space.contains(action)
