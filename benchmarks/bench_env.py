"""Steps per second of the Gymnasium environment ``legsim/Quadruped-v0`` (10 ms steps, zero
joint-target actions on the default scenario): one env in this process, then an AsyncVectorEnv
of N envs (N steps of the vector count N env steps).

    .venv/bin/python benchmarks/bench_env.py [--steps 500] [--envs 4]
"""

import argparse
import time

import gymnasium
import numpy as np

import legsim.envs  # noqa: F401  (registers the environment)

ENV = "legsim/Quadruped-v0"


def single_steps_per_s(steps: int) -> float:
    env = gymnasium.make(ENV)
    env.reset(seed=0)
    env.step(np.zeros(12))  # numba kernels loaded
    start = time.perf_counter()
    for _ in range(steps):
        if any(env.step(np.zeros(12))[2:4]):
            env.reset()
    return steps / (time.perf_counter() - start)


def vector_steps_per_s(steps: int, n_envs: int) -> float:
    vector = gymnasium.vector.AsyncVectorEnv([lambda: gymnasium.make(ENV)] * n_envs)
    try:
        vector.reset(seed=0)
        action = np.zeros((n_envs, 12), dtype=np.float32)
        vector.step(action)
        start = time.perf_counter()
        for _ in range(steps):
            vector.step(action)  # the vector resets ended episodes itself
        return steps * n_envs / (time.perf_counter() - start)
    finally:
        vector.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--envs", type=int, default=4)
    args = parser.parse_args()
    single = single_steps_per_s(args.steps)
    vector = vector_steps_per_s(args.steps, args.envs)
    print(f"single env        : {single:8.0f} env steps/s ({single * 0.01:.1f}x real time)")
    print(f"AsyncVectorEnv({args.envs}) : {vector:8.0f} env steps/s")


if __name__ == "__main__":
    main()
