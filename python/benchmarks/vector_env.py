"""Steps per second of the native vector environment against Gymnasium's SyncVectorEnv and
AsyncVectorEnv over the same environment, in one run (uniform random actions, autoresets
included). Usage, after `make python`:

    .venv/bin/python python/benchmarks/vector_env.py [ENV_ID] [--num-envs N] [--steps S]
"""

from __future__ import annotations

import argparse
import time

import gymnasium
import numpy as np

import snn4hrl


def steps_per_second(envs, steps: int) -> float:
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (steps, envs.num_envs, envs.single_action_space.shape[0]))
    envs.reset(seed=0)
    start = time.perf_counter()
    for t in range(steps):
        envs.step(actions[t])
    return steps * envs.num_envs / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("env_id", nargs="?", default="snn4hrl/SwimmerGather-v0")
    parser.add_argument("--num-envs", type=int, default=8)
    parser.add_argument("--steps", type=int, default=1000, help="vector steps per measurement")
    parser.add_argument("--repeats", type=int, default=3, help="the best of this many is reported")
    args = parser.parse_args()
    n = args.num_envs
    makers = {
        "SyncVectorEnv": lambda: gymnasium.vector.SyncVectorEnv([lambda: gymnasium.make(args.env_id)] * n),
        "AsyncVectorEnv": lambda: gymnasium.vector.AsyncVectorEnv([lambda: gymnasium.make(args.env_id)] * n),
        "snn4hrl, 1 thread": lambda: snn4hrl.make_vec(args.env_id, num_envs=n, threads=1),
        "snn4hrl, 2 threads": lambda: snn4hrl.make_vec(args.env_id, num_envs=n, threads=2),
    }
    print(f"{args.env_id}, {n} copies, {args.steps} vector steps, best of {args.repeats}  [env steps/s]")
    results = {}
    for name, make in makers.items():
        envs = make()
        results[name] = max(steps_per_second(envs, args.steps) for _ in range(args.repeats))
        envs.close()
    base = results["SyncVectorEnv"]
    for name, rate in results.items():
        print(f"{name:<20} {rate:>10,.0f}   {rate / base:5.2f}× SyncVectorEnv")


if __name__ == "__main__":
    main()
