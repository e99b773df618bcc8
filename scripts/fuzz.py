"""Fuzz mjrotor's readers: airframe files end to end (load -> CAS -> MJCF -> compile -> 0.1 s flight),
scenes, PX4 ULogs, policy files and environment arguments.

Every example is one input of one family. The airframe families:

* ``valid``: a spec that should load: a shipped airframe with its numbers perturbed, or an
  instance of the airframe JSON Schema (schemas/airframe.schema.json) drawn within its bounds;
* ``mutation``: a valid spec with one to four fields deleted, retyped, replaced by extreme or
  odd values (huge integers, NaN, infinities, empty containers, strings), or unknown keys added;
* ``raw``: text that is not a spec: random characters, a shipped file with bytes flipped or cut
  short, YAML tags, anchors, aliases (an alias bomb), deep nesting, NULs, long lines, bad UTF-8;
* ``special``: a path that is not a plain file: a folder, a FIFO, /dev/zero, /dev/null, a link
  loop, a missing file, an empty file, /proc and /etc files.

The other families (``scripts/fuzz_families.py``, where a new reader adds its generator and checker):

* ``scene``: MJCF scenes: a shipped scene with obstacles added (within the limits) or with hostile
  pieces (huge ``<size>`` numbers, height fields, textures, builtin meshes, nested replicates,
  includes of /etc/passwd, /dev/zero or itself, a DTD, NaN positions), bytes flipped, special
  files; loaded and composed with an x4 (MuJoCo's contacts computed once);
* ``ulog``: the shipped ULog with bytes flipped, cut short, or with hostile messages spliced in
  (nested formats, a format containing itself, appended-data offsets anywhere, a 65,535-byte size,
  zeros, data of no subscription), special files; opened and its parameters read;
* ``policy``: the shipped policy with fields changed, removed or added, its weights' bytes flipped
  or cut (with and without a matching SHA-256), its JSON flipped, accepted changes (task, episode,
  randomisation, integrator), a hostile stable-baselines3 zip under any name (its payload must not
  run), special files; read, its environment built and 5 steps flown;
* ``env``: environment arguments (the accepted ranges' corners, and values beyond them or of the
  wrong type), seeds, and actions (uniform, bang-bang, far outside [-1, 1], complex, strings, a
  dict, NaN); up to 40 steps of a single or a vector environment, every observation, reward,
  position error and final observation finite;
* ``log_csv_valid``, ``log_csv_mutation``, ``log_csv_raw``, ``log_ulog``, ``log_special``: flight
  logs (``scripts/fuzz_logs.py``), read, replayed over 0.1 s horizons and identified where they can be;
* ``rc``: RC scripts of the firmware bridge (the shipped ones changed, flipped or cut; special
  files), loaded and sampled over their duration (finite, sticks within -1..1);
* ``packet``: the firmware's motor packets as the bridge reads them (flipped bytes, NaN and odd
  floats, wrong sizes and motor counts): decoded into finite commands within 0-1, or named.

Each ends in one outcome: ``accepted`` (flew 0.1 s, every metric, cross-check figure and final
state finite), ``refused`` (a one-line MjrotorError naming the file, at most 400 characters),
``diverged`` (a one-line SimulationError: the flight left its bounds or became non-finite, which
a spec within the schema's bounds can do, e.g. 40 pg lifted by 3 N s^2 rotors), or a defect:
``crash`` (any other exception), ``nan`` (a non-finite result), ``hang`` (over ``--timeout`` s),
``bad_message`` (a message of several lines; a refusal longer than 400 characters or not naming
the file). It prints the counts per family and outcome, the wall time,
and the first defects with their files (kept under ``--keep``); exit 1 if any defect.

    python scripts/fuzz.py --examples 10000 [--seed 0] [--timeout 20] [--no-crosscheck] [--keep DIR] [--progress 30]
    python scripts/fuzz.py --families scene,ulog,policy,env --examples 2000
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import os
import random
import shutil
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml

# as the mjrotor command does (mjrotor.cli.headless_gl), before anything imports MuJoCo: without a
# display, EGL renders the onboard camera of an airframe with a 'camera' section
if not os.environ.get("MUJOCO_GL") and not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
import fuzz_families  # noqa: E402  (scripts/fuzz_families.py: the families beyond airframes)
from fuzzguard import DEFECTS, guarded, special_path  # noqa: E402  (scripts/fuzzguard.py)

AIRFRAME_FAMILIES = ("valid", "mutation", "raw", "special")
FAMILIES = (*AIRFRAME_FAMILIES, *fuzz_families.FAMILIES)

# ---------------------------------------------------------------------------------------------
# generators (random.Random in, airframe data or text out)


def _schema() -> dict:
    import json

    return json.loads((ROOT / "schemas" / "airframe.schema.json").read_text())


def _shipped() -> list[dict]:
    out = []
    for p in sorted((ROOT / "airframes").glob("*.yaml")):
        data = yaml.safe_load(p.read_text())
        out.append(data)
    return out


SCHEMA = _schema()
SHIPPED = _shipped()


def _number(rnd: random.Random, node: dict, integer: bool = False) -> float | int:
    lo = node.get("minimum", node.get("exclusiveMinimum"))
    hi = node.get("maximum", node.get("exclusiveMaximum"))
    if integer:
        a = int(lo) if lo is not None else -5
        b = int(hi) if hi is not None else 20
        return rnd.randint(a, min(b, a + 50))
    if lo is not None and hi is not None and lo > 0:
        return math.exp(rnd.uniform(math.log(lo), math.log(hi))) * (1 + 1e-12)
    if lo is not None and lo >= 0 and hi is not None:
        return lo + (hi - lo) * 10 ** rnd.uniform(-4, 0)
    if lo is not None and lo >= 0:
        return 10 ** rnd.uniform(-4, 2) + lo
    if hi is not None and lo is not None:
        return rnd.uniform(lo, hi)
    return rnd.choice([-1.0, 1.0]) * 10 ** rnd.uniform(-4, 2)


def _propellers() -> list[str]:
    from mjrotor.propulsion import load_database

    return sorted(load_database().propellers)


def schema_instance(rnd: random.Random, node: dict, depth: int = 0, key: str = "") -> Any:
    """A random instance of a JSON Schema node (the airframe schema's subset)."""
    if "$ref" in node:
        return schema_instance(rnd, SCHEMA["$defs"][node["$ref"].split("/")[-1]], depth, key)
    if key in ("propeller", "propeller_bottom"):
        return rnd.choice(_propellers())
    if "anyOf" in node:
        options = [o for o in node["anyOf"] if o.get("type") != "null"] or node["anyOf"]
        return schema_instance(rnd, rnd.choice(options), depth, key)
    if "enum" in node:
        return rnd.choice(node["enum"])
    kind = node.get("type")
    if kind == "object":
        props = node.get("properties", {})
        required = set(node.get("required", []))
        out = {}
        for key, sub in props.items():
            if key in required or (depth < 3 and rnd.random() < 0.35):
                out[key] = schema_instance(rnd, sub, depth + 1, key)
        return out
    if kind == "array":
        lo = node.get("minItems", 0)
        hi = node.get("maxItems", lo + 8)
        return [schema_instance(rnd, node.get("items", {}), depth + 1) for _ in range(rnd.randint(lo, hi))]
    if kind == "number":
        return _number(rnd, node)
    if kind == "integer":
        return _number(rnd, node, integer=True)
    if kind == "boolean":
        return rnd.random() < 0.5
    if kind == "string":
        return rnd.choice(["a", "fuzz_1", "x4", "rotor-A.b", "5030_2", "cw", "ccw"])
    return None


# numbers a perturbation may scale freely (a factor in [0.5, 2] keeps them physical); the others
# (fractions, efficiencies, voltages, exponents) are bounded and kept as written
SCALABLE = {"mass", "arm_length", "b", "d", "omega_max", "motor_time_constant", "rotor_inertia", "capacity_mah",
            "avionics_power", "position", "cell_resistance", "k_d", "k_z", "k_h", "k_flap", "radius", "height"}


def _perturb(rnd: random.Random, value: Any, key: str | None = None) -> Any:
    if key == "inertia" and isinstance(value, list):  # one factor for the whole tensor: still a valid body
        factor = rnd.uniform(0.5, 2.0)
        return [[v * factor for v in row] if isinstance(row, list) else row * factor for row in value]
    if isinstance(value, dict):
        return {k: _perturb(rnd, v, k) for k, v in value.items()}
    if isinstance(value, list):
        return [_perturb(rnd, v, key) for v in value]
    if isinstance(value, float) and key in SCALABLE and rnd.random() < 0.3:
        return value * rnd.uniform(0.5, 2.0)
    return value


def _inertia(rnd: random.Random) -> list:
    """Principal moments inside the triangle inequality (with a margin), diagonal or rotated."""
    scale = 10 ** rnd.uniform(-4, 0)
    i1, i2 = scale * rnd.uniform(0.3, 1.0), scale * rnd.uniform(0.3, 1.0)
    i3 = rnd.uniform(abs(i1 - i2) * 1.05 + 1e-3 * scale, 0.95 * (i1 + i2))
    if rnd.random() < 0.6:
        return [i1, i2, i3]
    import numpy as np

    q = np.linalg.qr(np.random.default_rng(rnd.randrange(2**32)).normal(size=(3, 3)))[0]
    m = q @ np.diag([i1, i2, i3]) @ q.T
    return [[float(v) for v in row] for row in 0.5 * (m + m.T)]


def valid_spec(rnd: random.Random) -> dict:
    """A spec that should load: a shipped airframe perturbed, or a schema instance on a layout."""
    if rnd.random() < 0.6:
        return _perturb(rnd, copy.deepcopy(rnd.choice(SHIPPED)))
    spec = schema_instance(rnd, SCHEMA)
    spec.pop("propulsion_bottom", None)
    spec["inertia"] = _inertia(rnd)
    spec.pop("coax", None)
    prop = spec.setdefault("propulsion", {})
    if "propeller" not in prop:
        prop.setdefault("b", 10 ** rnd.uniform(-7, -4))
        prop.setdefault("d", prop["b"] * 10 ** rnd.uniform(-3, -1))
        prop.setdefault("omega_max", rnd.uniform(200, 5000))
    if rnd.random() < 0.7:
        spec.pop("rotors", None)
        spec["layout"] = rnd.choice(["quad_x", "quad_plus", "hex_x", "hex_plus", "octa_x", "octa_plus"])
        spec["arm_length"] = rnd.uniform(0.05, 1.0)
    if not str(spec.get("layout", "")).endswith("_cox"):
        spec.pop("coax_spacing", None)
    return spec


ODD_VALUES: list[Any] = [
    None, "", "x", "nan", ".nan", float("nan"), float("inf"), -float("inf"), 0, -1, 0.0, -0.0, 1e-320, 1e308,
    -1e308, 10**400, -(10**30), True, [], {}, [1, 2], {"a": 1}, "1e999", "0x10", [[]], "\x00", "a" * 5000,
    [0.0, 0.0, 0.0], [[1, 0, 0], [0, 1, 0], [0, 0, 1]], [1e-12, 1e-12, 1e-12], [1.0, 1.0, 5.0],
]


def _paths(value: Any, prefix: tuple = ()) -> list[tuple]:
    out = [prefix]
    if isinstance(value, dict):
        for k, v in value.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            out += _paths(v, (*prefix, i))
    return out


def mutate(rnd: random.Random, spec: dict) -> Any:
    """``spec`` with one to four random edits."""
    spec = copy.deepcopy(spec)
    for _ in range(rnd.randint(1, 4)):
        paths = [p for p in _paths(spec) if p]
        if not paths:
            return rnd.choice(ODD_VALUES)
        path = rnd.choice(paths)
        parent: Any = spec
        for key in path[:-1]:
            parent = parent[key]
        key = path[-1]
        op = rnd.random()
        if op < 0.2 and isinstance(parent, dict):
            del parent[key]
        elif op < 0.3 and isinstance(parent, dict):
            parent[rnd.choice(["extra", "mass ", "Mass", "rotors2", "propeller"])] = rnd.choice(ODD_VALUES)
        elif op < 0.4 and isinstance(parent, list):
            parent.append(copy.deepcopy(parent[key]))
        elif op < 0.55 and isinstance(parent[key], (int, float)) and not isinstance(parent[key], bool):
            try:
                parent[key] = parent[key] * rnd.choice([-1, 0, 1e-9, 1e9, 1e155, 1e300, 3.0, 0.5])
            except OverflowError:  # an integer beyond a float times a float
                parent[key] = -parent[key]
        else:
            parent[key] = copy.deepcopy(rnd.choice(ODD_VALUES))
    return spec


def _alias_bomb(levels: int) -> str:
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for k in range(1, levels):
        lines.append(f"a{k}: &a{k} [" + ", ".join([f"*a{k - 1}"] * 9) + "]")
    return "\n".join(lines) + "\n"


def raw_text(rnd: random.Random) -> bytes:
    """Text that is not a spec (or barely one)."""
    shipped = (ROOT / "airframes" / rnd.choice(sorted(os.listdir(ROOT / "airframes")))).read_bytes()
    choice = rnd.randrange(12)
    if choice == 0:
        return bytes(rnd.randrange(256) for _ in range(rnd.randint(0, 400)))
    if choice == 1:
        return "".join(chr(rnd.randrange(32, 0x2FFF)) for _ in range(rnd.randint(0, 300))).encode("utf-8", "replace")
    if choice == 2:  # a shipped file with bytes flipped
        data = bytearray(shipped)
        for _ in range(rnd.randint(1, 10)):
            data[rnd.randrange(len(data))] = rnd.randrange(256)
        return bytes(data)
    if choice == 3:  # cut short
        return shipped[: rnd.randrange(len(shipped))]
    if choice == 4:
        return _alias_bomb(rnd.randint(3, 10)).encode()
    if choice == 5:
        depth = rnd.choice([50, 200, 1000, 5000])
        return ("mass: " + "[" * depth + "]" * depth + "\n").encode()
    if choice == 6:
        tag = rnd.choice(["!!python/object/apply:os.system ['true']", "!!binary aGVsbG8=", "!custom 1", "!!set {a}",
                          "!!timestamp 2001-12-14", "!!float nan", "!!int 0x1F"])
        return f"name: t\nmass: {tag}\n".encode()
    if choice == 7:
        return b"name: t\x00\nmass: 1\n"
    if choice == 8:
        return ("name: " + "x" * rnd.choice([100, 10_000, 1_000_000]) + "\n").encode()
    if choice == 9:
        return "\ufeffname: t\nmass: 1\n".encode() + b"\xff\xfe\n"
    if choice == 10:  # duplicate keys, anchors and merges
        return b"a: &a {mass: 1}\n<<: *a\nmass: 2\nmass: 3\n"
    return yaml.safe_dump(rnd.choice(ODD_VALUES[:20]), allow_unicode=True).encode()


_SPECIAL = ("dir", "fifo", "dev_zero", "dev_null", "loop", "missing", "empty", "proc_status", "etc_passwd",
            "dangling", "sparse")


def special_file(rnd: random.Random, tmp: Path) -> Path:
    """A path that is not a plain spec file."""
    choice = rnd.randrange(len(_SPECIAL))
    return special_path(_SPECIAL[choice], tmp / f"special{rnd.randrange(10**9)}.yaml", tmp)


# ---------------------------------------------------------------------------------------------
# the property


def check_airframe_file(path: Path, *, crosscheck: bool = True, timeout: float = 20.0) -> tuple[str, str]:
    """(outcome, detail) of one airframe file: load, CAS, MJCF, compile, fly 0.1 s."""

    def run() -> tuple[str, str]:
        import numpy as np

        from mjrotor import load_airframe
        from mjrotor.model.cas import cas_matrix
        from mjrotor.model.mjcf import to_mjcf
        from mjrotor.scenarios.flight import fly
        from mjrotor.util.jsonable import nonfinite

        af = load_airframe(path)
        cas_matrix(af)
        to_mjcf(af)
        result = fly(af, "hover", duration=0.1, with_crosscheck=crosscheck)
        traj = result.trajectory
        values = {
            "metrics": result.metrics,
            "crosscheck": None if result.crosscheck is None else result.crosscheck.as_dict(),
            "final": [traj.position[-1], traj.velocity[-1], traj.quaternion[-1], traj.omega[-1]],
        }
        bad = nonfinite(values)
        if bad or not np.isfinite(traj.position).all():
            return "nan", f"non-finite {[p for p, _ in bad][:5]}"
        return "accepted", ""

    def named(msg: str) -> bool:
        return msg.startswith(str(path)) or msg.startswith(f"unknown airframe {str(path)!r}")

    return guarded(run, timeout, named, diverges=True)


def warm_up(crosscheck: bool) -> None:
    """Import everything and compile what is compiled once (numba, MuJoCo) before the clock runs:
    the first example would otherwise pay for it and could pass for a hang."""
    from mjrotor import load_airframe
    from mjrotor.scenarios.flight import fly

    fly(load_airframe("x4"), "hover", duration=0.1, with_crosscheck=crosscheck)


def make_example(family: str, rnd: random.Random, tmp: Path, index: int) -> Path:
    """Write example ``index`` of ``family`` under ``tmp``; its path."""
    if family == "special":
        return special_file(rnd, tmp)
    p = tmp / f"ex{index}.yaml"
    if family == "raw":
        p.write_bytes(raw_text(rnd))
        return p
    spec = valid_spec(rnd)
    data = mutate(rnd, spec) if family == "mutation" else spec
    try:
        text = yaml.safe_dump(data, allow_unicode=True, sort_keys=False)
    except (yaml.YAMLError, OverflowError, ValueError):
        text = repr(data)
    p.write_text(text, encoding="utf-8", errors="surrogatepass")
    return p


def _print(line: str) -> None:
    print(line, flush=True)


def fuzz(examples: int, seed: int = 0, *, crosscheck: bool = True, timeout: float = 20.0,
         keep: Path | None = None, log: Callable[[str], None] = _print, progress_every: float = 30.0,
         families: tuple[str, ...] = FAMILIES) -> Counter:
    """Run ``examples`` examples (the families in turn); Counter of (family, outcome).

    Every ``progress_every`` seconds it logs how many are done, the counts so far and the rate."""
    rnd = random.Random(seed)
    counts: Counter = Counter()
    shown = 0
    warm_up(crosscheck)
    t0 = last = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="mjrotor-fuzz-") as tmpdir:
        tmp = Path(tmpdir)
        for i in range(examples):
            family = families[i % len(families)]
            if family in AIRFRAME_FAMILIES:
                path = make_example(family, rnd, tmp, i)
                outcome, detail = check_airframe_file(path, crosscheck=crosscheck, timeout=timeout)
            else:
                fam = fuzz_families.FAMILIES[family]
                example = fam.make(rnd, tmp, i)
                outcome, detail = fam.check(example, max(timeout, fam.timeout))
                path = example if isinstance(example, Path) else tmp / f"env{i}.json"
                if not isinstance(example, Path) and outcome in DEFECTS:
                    path.write_text(json.dumps(example, default=repr))
            counts[family, outcome] += 1
            if outcome in DEFECTS:
                kept = path
                if keep is not None and path.is_file() and tmp in path.parents:
                    keep.mkdir(parents=True, exist_ok=True)
                    kept = keep / f"{outcome}_{i}{path.suffix}"
                    shutil.copyfile(path, kept)
                if shown < 30:
                    log(f"  {outcome} [{family} #{i}] {kept}: {detail}")
                    shown += 1
            now = time.perf_counter()
            if progress_every and now - last >= progress_every:
                last = now
                totals: Counter = Counter()
                for (_, outcome_), n in counts.items():
                    totals[outcome_] += n
                log(f"  [{i + 1}/{examples}, {now - t0:.0f} s, {(i + 1) / (now - t0):.1f}/s] "
                    + ", ".join(f"{o} {n}" for o, n in sorted(totals.items())))
            for left in list(tmp.iterdir()):
                if left.is_dir() and not left.is_symlink():
                    shutil.rmtree(left)
                else:
                    left.unlink(missing_ok=True)
    return counts


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--examples", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=20.0, help="seconds one example may take (default 20)")
    ap.add_argument("--no-crosscheck", action="store_true", help="fly without the analytic cross-check")
    ap.add_argument("--keep", type=Path, default=None, help="copy the files of defects here")
    ap.add_argument("--progress", type=float, default=30.0, help="seconds between progress lines (0: none)")
    ap.add_argument("--families", default=",".join(FAMILIES),
                    help=f"comma-separated families, taken in turn (default: all: {', '.join(FAMILIES)})")
    args = ap.parse_args()
    families = tuple(f.strip() for f in args.families.split(",") if f.strip())
    unknown = [f for f in families if f not in FAMILIES]
    if unknown or not families:
        ap.error(f"unknown families {unknown}; known: {', '.join(FAMILIES)}")
    t0 = time.perf_counter()
    counts = fuzz(args.examples, args.seed, crosscheck=not args.no_crosscheck, timeout=args.timeout, keep=args.keep,
                  progress_every=args.progress, families=families)
    wall = time.perf_counter() - t0
    outcomes = ["accepted", "refused", "diverged", *DEFECTS]
    print(f"{'family':<10}" + "".join(f"{o:>12}" for o in outcomes) + f"{'total':>8}")
    for family in families:
        row = [counts[family, o] for o in outcomes]
        print(f"{family:<10}" + "".join(f"{n:>12}" for n in row) + f"{sum(row):>8}")
    totals = [sum(counts[f, o] for f in families) for o in outcomes]
    print(f"{'all':<10}" + "".join(f"{n:>12}" for n in totals) + f"{sum(totals):>8}")
    defects = sum(counts[f, o] for f in families for o in DEFECTS)
    print(f"{args.examples} examples (seed {args.seed}) in {wall:.1f} s wall; defects: {defects}")
    return 1 if defects else 0


if __name__ == "__main__":
    sys.exit(main())
