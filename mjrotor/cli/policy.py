"""``mjrotor policy``: learned policies as data files.

    mjrotor policy show docs/policies/hover_h6_ctbr.json     # what a policy file holds (no code runs)
    mjrotor policy convert runs/hover_h6/policy.zip          # a stable-baselines3 zip -> .json + .safetensors

``show`` reads a description and its weights as data, checks them and prints the network and the
environment. ``convert`` loads a stable-baselines3 PPO ``.zip`` with stable-baselines3, which RUNS
CODE FROM THE FILE (a zip holds pickled Python objects): convert only a file you trust, once; the
files it writes are data, and ``mjrotor run --policy`` flies them without torch or
stable-baselines3 (docs/learning.md).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from .exits import EPILOG, EXIT_OK, run_command

CONVERT_WARNING = ("loads FILE.zip with stable-baselines3, which runs Python code stored in the file (its pickled "
                   "objects): convert only a file you trust")


def build_parser(prog: str = "mjrotor policy") -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=prog, description="Learned policies as data: show one, or convert a "
                                "stable-baselines3 zip (which runs code from it) into mjrotor's policy files.",
                                epilog=EPILOG)
    sub = p.add_subparsers(dest="action", required=True, metavar="ACTION")
    show = sub.add_parser("show", help="check a policy file (FILE.json + FILE.safetensors) and print what it holds",
                          epilog=EPILOG)
    show.add_argument("file", type=Path, metavar="FILE.json")
    show.add_argument("--json", action="store_true", help="one JSON object on stdout")
    convert = sub.add_parser("convert", help=f"a stable-baselines3 PPO .zip -> FILE.json + FILE.safetensors; "
                             f"it {CONVERT_WARNING}", description=f"Convert a stable-baselines3 PPO policy. This "
                             f"{CONVERT_WARNING}. The environment comes from the FILE.json beside the zip "
                             "({\"env\": {...}}, as scripts/train_hover.py wrote it); the weights are checked to give "
                             "stable-baselines3's actions on random observations before anything is written.",
                             epilog=EPILOG)
    convert.add_argument("file", type=Path, metavar="FILE.zip")
    convert.add_argument("-o", "--out", type=Path, metavar="OUT.json",
                         help="the description to write (default: FILE.json, replaced; OUT.safetensors beside it)")
    return p


def main(argv: Sequence[str] | None = None, prog: str = "mjrotor policy") -> int:
    parser = build_parser(prog)
    return run_command(parser, list(sys.argv[1:] if argv is None else argv), _run)


def _run(args: argparse.Namespace) -> int:
    if args.action == "convert":
        from ..envs.sb3convert import convert

        print(f"mjrotor: {args.file}: {CONVERT_WARNING}", file=sys.stderr)
        target, worst = convert(args.file, args.out)
        print(f"wrote {target} and {target.with_suffix('.safetensors')} (actions within {worst:.2g} of "
              "stable-baselines3's)")
        return EXIT_OK
    from ..envs.savedpolicy import read_policy

    policy = read_policy(args.file)
    net = policy.network
    info = {"policy": str(policy.source), "weights": policy.spec.weights, "observation_size": net.observation_size,
            "action_size": net.action_size,
            "layers": [[int(x) for x in layer.weight.shape] + [layer.activation] for layer in net.layers],
            "parameters": int(sum(layer.weight.size + layer.bias.size for layer in net.layers)),
            "env": policy.env, "training": policy.spec.training.model_dump()}
    if args.json:
        print(json.dumps(info, allow_nan=False))
    else:
        shape = " -> ".join([str(net.observation_size)] + [f"{layer.weight.shape[0]} ({layer.activation})"
                                                             for layer in net.layers])
        env = ", ".join(f"{k}={v}" for k, v in policy.env.items())
        print(f"{policy.source}: an MLP {shape}, {info['parameters']:,} parameters ({policy.spec.weights})\n"
              f"environment: {env}")
    return EXIT_OK
