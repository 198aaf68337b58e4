"""Roll out a random policy and the null-space policy in the pinuam Gymnasium env.

Usage: python examples/gym_rollout.py [--trajectory NAME] [--t-max SECONDS] [--seed N]
Prints one JSON line per policy: return, steps, whether it ended early, max EE error and
max base translation; the null-space policy's return is the higher.
"""

from __future__ import annotations

import argparse
import json

from pinuam.gym import UAMTrackingEnv, nullspace_policy, random_policy


def rollout(env: UAMTrackingEnv, policy, seed: int) -> dict:
    """One seeded episode of ``policy``: return, steps, early end, max errors."""
    obs, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    total, steps, ee, base = 0.0, 0, 0.0, 0.0
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        total += reward
        steps += 1
        ee, base = max(ee, info["ee_error_m"]), max(base, info["base_translation_m"])
        if terminated or truncated:
            break
    return {
        "return": total,
        "steps": steps,
        "terminated": bool(terminated),
        "max_ee_error_m": ee,
        "max_base_translation_m": base,
    }


def main(argv: list[str] | None = None) -> dict:
    """Both rollouts; prints one JSON line each and returns them."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--trajectory", default="horizontal-line")
    ap.add_argument("--t-max", type=float, default=None)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    env = UAMTrackingEnv(4, args.trajectory, t_max=args.t_max, init_noise=0.01)
    out = {
        "random": rollout(env, random_policy(env), args.seed),
        "nullspace": rollout(env, nullspace_policy(env), args.seed),
    }
    for name, r in out.items():
        print(json.dumps({"policy": name, **r}))
    return out


if __name__ == "__main__":
    main()
