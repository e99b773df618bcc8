"""Learn to hover from a random start with stable-baselines3 PPO on mjrotor's vector environment.

    pip install -e ".[rl]"            # stable-baselines3 (torch), numba, gymnasium, matplotlib
    python scripts/train_hover.py --airframe h6 --steps 3000000 --out runs/hover_h6
    mjrotor run h6 --policy runs/hover_h6/policy.zip     # fly it once, print the result, record it

Writes OUT/policy.zip (the PPO policy), OUT/policy.json (the environment it was trained in: what
``mjrotor run --policy`` builds again), OUT/curve.csv and OUT/curve.png (the learning curve: the
mean return of the episodes that ended in each update against environment steps), and prints
the evaluation: mean episode return and final position error over deterministic episodes.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import sys
import time
from pathlib import Path

# numba's idle worker threads (its OpenMP layer) spun and starved torch's updates on this 2-core CPU:
# 2 300 env-steps/s with two numba threads, 21 900 with one; mjrotor now picks numba's workqueue layer,
# and the environment still runs on one thread here, leaving the other core to torch
os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np

import mjrotor.envs  # noqa: F401  (registers the ids)
from mjrotor.envs import RotorVectorEnv

try:
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecEnv
except ImportError:
    sys.exit("scripts/train_hover.py needs stable-baselines3: pip install -e '.[rl]'")


class SB3Adapter(VecEnv):
    """mjrotor's gymnasium VectorEnv (same-step autoreset) as a stable-baselines3 VecEnv."""

    def __init__(self, env: RotorVectorEnv) -> None:
        self.env = env
        super().__init__(env.num_envs, env.single_observation_space, env.single_action_space)
        self.curve: list[tuple[int, float, float]] = []  # (steps so far, episode return, final error)
        self.total = 0
        self._actions = None

    def reset(self):
        obs, _ = self.env.reset(seed=self._seeds[0] if self._seeds else None)
        self._reset_seeds()
        return obs

    def step_async(self, actions):
        self._actions = actions

    def step_wait(self):
        obs, reward, term, trunc, info = self.env.step(self._actions)
        self.total += self.num_envs
        done = term | trunc
        infos = [{} for _ in range(self.num_envs)]
        if done.any():
            fin = info["final_info"]
            for i in np.flatnonzero(done):
                infos[i] = {"terminal_observation": info["final_obs"][i],
                            "TimeLimit.truncated": bool(trunc[i] and not term[i]),
                            "episode": {"r": float(fin["episode_return"][i]), "l": int(fin["episode_length"][i])}}
                self.curve.append((self.total, float(fin["episode_return"][i]), float(fin["position_error"][i])))
        return obs, reward.astype(np.float32), done, infos

    def close(self):
        self.env.close()

    def get_attr(self, attr_name, indices=None):
        return [getattr(self.env, attr_name)] * self.num_envs

    def set_attr(self, attr_name, value, indices=None):
        setattr(self.env, attr_name, value)

    def env_method(self, method_name, *args, indices=None, **kwargs):
        return [getattr(self.env, method_name)(*args, **kwargs)]

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False] * self.num_envs


def evaluate(model, settings: dict, episodes: int, seed: int) -> dict:
    """Deterministic episodes from random starts: mean return, crashes, and the final position
    error (at the episode's end, 5 s) of those that did not crash."""
    env = RotorVectorEnv(num_envs=episodes, **settings)
    obs, _ = env.reset(seed=seed)
    returns = np.zeros(episodes)
    alive = np.ones(episodes, dtype=bool)
    final = np.full(episodes, np.nan)
    crashed = np.zeros(episodes, dtype=bool)
    for _ in range(env.fleet.max_steps):
        action, _ = model.predict(obs, deterministic=True)
        obs, reward, term, trunc, info = env.step(action)
        returns += np.where(alive, reward, 0.0)
        done = (term | trunc) & alive
        if done.any():
            final[done] = info["final_info"]["position_error"][done]
            crashed |= done & term
        alive &= ~done
        if not alive.any():
            break
    ok = ~crashed & np.isfinite(final)
    # None (JSON null) when no episode ended without crashing: there is no final error to average
    return {"episodes": episodes, "mean_return": float(returns.mean()), "crashes": int(crashed.sum()),
            "final_error_mean_m": float(np.mean(final[ok])) if ok.any() else None,
            "final_error_max_m": float(np.max(final[ok])) if ok.any() else None}


def final_error_text(ev: dict) -> str:
    """The evaluation's final position error in words (never "nan cm")."""
    if ev["final_error_mean_m"] is None:
        return f"no final position error: all {ev['episodes']} episodes crashed"
    return (f"final position error mean {100 * ev['final_error_mean_m']:.1f} cm, max "
            f"{100 * ev['final_error_max_m']:.1f} cm (the {ev['episodes'] - ev['crashes']} episodes that did not "
            "crash)")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--airframe", default="h6")
    p.add_argument("--action", default="ctbr")
    p.add_argument("--steps", type=int, default=3_000_000, help="environment steps to train")
    p.add_argument("--envs", type=int, default=256, help="worlds in the vector environment")
    p.add_argument("--rollout", type=int, default=64, help="steps per world between updates")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=Path("runs/hover"))
    p.add_argument("--curve", type=Path, default=None, help="also copy the learning curve PNG here")
    p.add_argument("--evaluate", type=Path, default=None, help="only evaluate this trained policy.zip")
    args = p.parse_args(argv)
    settings = {"task": "hover", "airframe": args.airframe, "action": args.action, "episode_s": 5.0}
    if args.evaluate is not None:
        print(json.dumps(evaluate(PPO.load(args.evaluate, device="cpu"), settings, 64, seed=10_000 + args.seed)))
        return 0
    env = SB3Adapter(RotorVectorEnv(num_envs=args.envs, **settings))
    env.seed(args.seed)
    model = PPO("MlpPolicy", env, n_steps=args.rollout, batch_size=4096, n_epochs=5, learning_rate=3e-4, gamma=0.99,
                gae_lambda=0.95, clip_range=0.2, ent_coef=0.0, policy_kwargs={"net_arch": [128, 128]},
                seed=args.seed, verbose=0, device="cpu")
    start = time.perf_counter()
    model.learn(total_timesteps=args.steps)
    wall = time.perf_counter() - start
    args.out.mkdir(parents=True, exist_ok=True)
    model.save(args.out / "policy.zip")
    (args.out / "policy.json").write_text(json.dumps({"env": settings, "steps": args.steps, "wall_s": wall}, indent=2))
    with open(args.out / "curve.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["env_steps", "episode_return", "final_position_error_m"])
        w.writerows(env.curve)
    ev = evaluate(model, settings, 64, seed=10_000 + args.seed)
    (args.out / "evaluation.json").write_text(json.dumps({**ev, "train_steps": args.steps, "train_wall_s": wall},
                                                         indent=2))
    print(f"trained {args.steps} env steps in {wall:.0f} s ({args.steps / wall:,.0f} env-steps/s with PPO's updates)")
    print(f"evaluation ({ev['episodes']} deterministic 5 s episodes from random starts): mean return "
          f"{ev['mean_return']:.1f} (at most 500), {ev['crashes']} crashes, {final_error_text(ev)}")
    plot(env.curve, args.out / "curve.png", f"PPO, {args.airframe} hover ({args.action}), {args.envs} worlds")
    if args.curve is not None:
        args.curve.parent.mkdir(parents=True, exist_ok=True)
        args.curve.write_bytes((args.out / "curve.png").read_bytes())
    return 0


def plot(curve, path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = np.array(curve)
    steps, ret = data[:, 0], data[:, 1]
    edges = np.linspace(0, steps.max(), 60)
    mids, means = [], []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        sel = (steps > lo) & (steps <= hi)
        if sel.any():
            mids.append(0.5 * (lo + hi))
            means.append(ret[sel].mean())
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(np.array(mids) / 1e6, means)
    ax.set_xlabel("environment steps (millions)")
    ax.set_ylabel("mean episode return")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


if __name__ == "__main__":
    raise SystemExit(main())
