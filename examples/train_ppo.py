"""Train a short PPO policy on ``legsim/Quadruped-v0`` with stable-baselines3 (an optional
extra: ``pip install 'legsim[rl]'``), then report its mean episode return.

    .venv/bin/python examples/train_ppo.py [--steps 20000] [--envs 4] [--out ppo_quadruped.zip]

A few thousand steps only show that training runs; walking takes millions.
"""

import argparse
import sys

import gymnasium
import numpy as np

import legsim.envs  # noqa: F401  (registers the environment)

ENV = "legsim/Quadruped-v0"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000, help="environment steps to train")
    parser.add_argument("--envs", type=int, default=4, help="environments in the AsyncVectorEnv")
    parser.add_argument("--scenario", default="default")
    parser.add_argument("--out", default="ppo_quadruped.zip")
    args = parser.parse_args()
    try:
        from stable_baselines3 import PPO
        from stable_baselines3.common.env_util import make_vec_env
        from stable_baselines3.common.vec_env import SubprocVecEnv
    except ImportError:
        print("examples/train_ppo.py needs stable-baselines3: pip install 'legsim[rl]'", file=sys.stderr)
        return 2
    vec = make_vec_env(ENV, n_envs=args.envs, seed=0, vec_env_cls=SubprocVecEnv,
                       env_kwargs={"scenario": args.scenario})
    model = PPO("MlpPolicy", vec, n_steps=512, batch_size=256, seed=0, verbose=1)
    model.learn(total_timesteps=args.steps)
    model.save(args.out)
    vec.close()
    env = gymnasium.make(ENV, scenario=args.scenario)
    obs, _ = env.reset(seed=123)
    total, done = 0.0, False
    while not done:
        action, _ = model.predict(obs, deterministic=True)
        obs, reward, terminated, truncated, _ = env.step(action)
        total, done = total + reward, terminated or truncated
    print(f"return of one evaluation episode: {total:.1f} ({args.out})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
