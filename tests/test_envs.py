"""Learning environments: Gymnasium's checker, vector = single bit for bit, randomisation, bad
input, and the fast engine's physics against the MuJoCo engine in free flight."""

from __future__ import annotations

import os
import subprocess
import sys

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import mjrotor
import mjrotor.envs
from mjrotor.control import CascadeController, Hold
from mjrotor.envs import ACTIONS, IDS, RotorVectorEnv
from mjrotor.physics import newton_euler as ne
from mjrotor.physics.analytic import AnalyticModel, parameter_row
from mjrotor.physics.engine import Simulator
from mjrotor.types.state import VehicleState
from mjrotor.util.errors import AirframeError, InputError
from mjrotor.util.rotations import rotation_angle_between

SHIPPED = ["x4", "h6", "o8", "y6", "x8", "quad_plus", "hex_plus", "octa_plus", "hex_tilted"]
RANDOM = {"mass": (0.8, 1.2), "inertia": (0.8, 1.2), "b": (0.9, 1.1), "d": (0.9, 1.1),
          "motor_time_constant": (0.7, 1.3), "wind": (0.0, 3.0)}  # fmt: skip


@pytest.mark.parametrize("env_id", sorted(IDS.values()))
@pytest.mark.parametrize("action", ACTIONS)
def test_gymnasium_env_checker_passes(env_id, action):
    env = gymnasium.make(env_id, airframe="x4", action=action)
    check_env(env.unwrapped, skip_render_check=True)
    assert env.unwrapped.metadata["action_hz"] == 100 and env.unwrapped.metadata["physics_hz"] == 500


def test_make_vec_returns_the_native_vector_env():
    envs = gymnasium.make_vec("mjrotor/Hover-v0", num_envs=8, airframe="x4", action="ctbr")
    assert isinstance(envs.unwrapped, RotorVectorEnv)
    assert envs.metadata["action_hz"] == 100 and envs.metadata["physics_hz"] == 500
    obs, info = envs.reset(seed=3)
    assert obs.shape == (8, 22) and obs.dtype == np.float32
    assert info["randomization"]["mass"].shape == (8,)


@pytest.mark.parametrize("env_id", sorted(IDS.values()))
@pytest.mark.parametrize("action", ACTIONS)
def test_vector_equals_single_envs_bit_for_bit(env_id, action):
    """B worlds seeded s equal B single environments seeded s, s + 1, ...: through crashes,
    truncations and autoresets (short episodes), with every parameter randomised."""
    B, seed, steps = 3, 11, 60
    kw = dict(airframe="h6", action=action, episode_s=0.2, randomize=RANDOM)
    vec = gymnasium.make_vec(env_id, num_envs=B, **kw)
    singles = [gymnasium.make(env_id, **kw) for _ in range(B)]
    rng = np.random.default_rng(0)
    obs, info = vec.reset(seed=seed)
    for i, env in enumerate(singles):
        o, inf = env.reset(seed=seed + i)
        assert np.array_equal(o, obs[i])
        assert inf["randomization"]["mass"] == info["randomization"]["mass"][i]
    resets = 0
    for _ in range(steps):
        a = rng.uniform(-1.0, 1.0, size=(B, vec.single_action_space.shape[0])).astype(np.float32)
        obs, reward, term, trunc, info = vec.step(a)
        for i, env in enumerate(singles):
            o, r, te, tr, _ = env.step(a[i])
            assert (r, te, tr) == (reward[i], term[i], trunc[i])
            if te or tr:
                assert np.array_equal(o, info["final_obs"][i])
                o, _ = env.reset()
                resets += 1
            assert np.array_equal(o, obs[i])
    assert resets >= B  # the episodes really ended and restarted


def test_randomization_is_reproducible_and_reported():
    def draw(seed):
        envs = RotorVectorEnv(num_envs=16, airframe="x4", randomize=RANDOM)
        _, info = envs.reset(seed=seed)
        return info["randomization"], envs

    a, envs = draw(5)
    b, _ = draw(5)
    c, _ = draw(6)
    for key in a:
        assert np.array_equal(a[key], b[key])
        assert not np.array_equal(a[key], c[key]) or key == "motor_time_constant_scale" and False
    af = envs.fleet.airframe
    assert np.all((a["mass"] >= 0.8 * af.mass) & (a["mass"] <= 1.2 * af.mass))
    assert np.all((a["b"] >= 0.9 * af.b) & (a["b"] <= 1.1 * af.b)) and np.ptp(a["b"]) > 0
    speed = np.linalg.norm(a["wind"], axis=1)
    assert np.all(speed <= 3.0) and speed.std() > 0
    # the drawn parameters are the ones flown: world 0's row against one built from the report
    from mjrotor.physics.analytic import parameter_rows

    row = parameter_rows(af, a["mass"][:1], np.diag(a["inertia"][0])[None], a["b"][:1], a["d"][:1],
                         a["motor_time_constant_scale"][:1])[0]
    assert np.array_equal(row, envs.fleet.prm[0])
    # reported in each step's info too, and again after an autoreset a new draw
    _, _, _, _, info = envs.step(np.zeros((16, 4), np.float32))
    assert np.array_equal(info["randomization"]["mass"], a["mass"])
    nominal = RotorVectorEnv(num_envs=2, airframe="x4")
    _, info = nominal.reset(seed=1)
    assert np.all(info["randomization"]["mass"] == af.mass) and not np.any(info["randomization"]["wind"])


@pytest.mark.parametrize("kwargs, message", [
    ({"airframe": "no_such_frame"}, "no_such_frame"),
    ({"action": "rates"}, "unknown action mode 'rates'.*rotors, ctbr, cta"),
    ({"task": "hovr"}, "did you mean 'hover'"),
    ({"randomize": {"mass": (1.2, 0.8)}}, r"randomize.mass: low 1.2 is greater than high 0.8"),
    ({"randomize": {"mas": (0.9, 1.1)}}, "unknown parameter 'mas'.*did you mean 'mass'"),
    ({"randomize": {"b": (0.0, 1.1)}}, "factors must be > 0"),
    ({"randomize": {"wind": (0.0, float("nan"))}}, "finite"),
    ({"physics_hz": 333}, "not a whole multiple"),
])  # fmt: skip
def test_bad_configuration_is_a_clear_error(kwargs, message):
    with pytest.raises((InputError, AirframeError), match=message):
        RotorVectorEnv(num_envs=2, **kwargs)


def test_bad_actions_are_errors_not_clips():
    envs = RotorVectorEnv(num_envs=2, airframe="x4", action="ctbr")
    envs.reset(seed=0)
    with pytest.raises(InputError, match=r"expected shape \(2, 4\).*got \(2, 3\)"):
        envs.step(np.zeros((2, 3)))
    bad = np.zeros((2, 4))
    bad[1, 2] = np.nan
    with pytest.raises(InputError, match="world 1 component 2 is nan"):
        envs.step(bad)
    env = gymnasium.make("mjrotor/Hover-v0", airframe="x4", action="rotors")
    env.reset(seed=0)
    with pytest.raises(InputError, match="inf"):
        env.step(np.array([0.0, np.inf, 0.0, 0.0]))
    # out of range is clipped to the box (documented), not an error
    obs, *_ = envs.step(np.full((2, 4), 7.0))
    assert np.isfinite(obs).all()


def free_flight(af, dt=0.002, integrator="rk4"):
    """2 s of closed-loop flight in MuJoCo from a tilted, moving, spinning start; its commands."""
    hover = mjrotor.hover_allocation(af).omega2
    init = VehicleState.at_rest(af.n_rotors, position=(0.4, -0.3, 0.7), euler=(0.3, -0.25, 0.5),
                                velocity=(0.8, 0.3, -0.4), omega_body=(1.5, -1.0, 0.8), rotor_omega2=hover)
    controller = CascadeController(af, Hold((0.0, 0.0, 1.0)), period=0.01)
    traj = Simulator(af, timestep=dt, integrator=integrator).run(controller, 2.0, init)
    return traj, AnalyticModel(af, dt).clamp(traj.omega2_cmd)


@pytest.mark.parametrize("name", SHIPPED)
def test_environment_physics_agrees_with_mujoco_to_1e9(name):
    """The environments' engine (quaternion RK4, 2 ms) on MuJoCo's commands: < 1e-9 m, < 1e-9 rad."""
    af = mjrotor.load_airframe(name)
    traj, cmd = free_flight(af)
    tilt = np.degrees(np.arccos(np.clip(mjrotor.util.rotations.quat_to_matrix(traj.quaternion)[:, 2, 2], -1, 1)))
    assert tilt.max() > 15 and np.linalg.norm(traj.velocity, axis=1).max() > 0.8  # it really manoeuvres
    y = np.concatenate([traj.position[0], traj.quaternion[0], traj.velocity[0], traj.omega_body[0],
                        traj.omega[0]])[None].copy()  # fmt: skip
    prm = parameter_row(af)[None]
    pos, att = [], []
    for i in range(traj.n_samples - 1):
        ne.advance_held_serial(y, np.ascontiguousarray(cmd[i][None]), np.zeros((1, 3)), prm, 0.002, 1, True)
        pos.append(np.linalg.norm(y[0, :3] - traj.position[i + 1]))
        att.append(rotation_angle_between(y[0, 3:7], traj.quaternion[i + 1]))
    assert max(pos) < 1e-9, max(pos)
    assert max(att) < 1e-9, max(att)


@pytest.mark.parametrize("name", ["x4", "hex_tilted"])
def test_environment_euler_is_mujocos_euler(name):
    """integrator="euler": MuJoCo's semi-implicit Euler, so the same flight to rounding error."""
    af = mjrotor.load_airframe(name)
    traj, cmd = free_flight(af, integrator="euler")
    y = np.concatenate([traj.position[0], traj.quaternion[0], traj.velocity[0], traj.omega_body[0],
                        traj.omega[0]])[None].copy()  # fmt: skip
    prm = parameter_row(af)[None]
    worst = 0.0
    for i in range(traj.n_samples - 1):
        ne.advance_held_serial(y, np.ascontiguousarray(cmd[i][None]), np.zeros((1, 3)), prm, 0.002, 1, False)
        worst = max(worst, float(np.linalg.norm(y[0, :3] - traj.position[i + 1])))
    assert worst < 1e-9, worst


def test_an_episode_is_written_as_a_rerun_recording(tmp_path):
    from rerun.chunk import RrdReader

    env = gymnasium.make("mjrotor/Track-v0", airframe="y6", action="cta")
    env.reset(seed=2)
    for _ in range(30):
        env.step(np.array([-0.3, 0.0, 0.0, 0.0], np.float32))
    path = env.unwrapped.save_recording(tmp_path / "episode.rrd")
    traj = env.unwrapped.trajectory()
    assert traj.n_samples == 31 and np.isclose(traj.time[-1], 0.3)
    paths = {c.entity_path for c in RrdReader(path).stream()}
    assert len(paths) > 5


RENDER = """
import gymnasium, mjrotor.envs, numpy as np
env = gymnasium.make("mjrotor/Hover-v0", airframe="h6", render_mode="rgb_array")
env.reset(seed=0)
frame = env.render()
print(frame.shape, frame.dtype, float(frame.std()))
"""


def test_render_rgb_array_headless_with_egl():
    out = subprocess.run([sys.executable, "-c", RENDER], capture_output=True, text=True, timeout=300,
                         env={**os.environ, "MUJOCO_GL": "egl"})
    if out.returncode != 0 and "OpenGL" in out.stderr:
        pytest.skip(f"no EGL on this machine: {out.stderr.strip().splitlines()[-1]}")
    shape, dtype, std = out.stdout.split(") ")[0] + ")", *out.stdout.split(") ")[1].split()
    assert shape == "(360, 480, 3)" and dtype == "uint8" and float(std) > 1.0, out.stdout


def test_run_policy_bad_input_exits_2(tmp_path, capsys):
    from mjrotor.cli.run import main

    assert main(["h6", "--policy", str(tmp_path / "missing.zip")]) == 2
    assert "missing.zip: no such file" in capsys.readouterr().err
    junk = tmp_path / "junk.zip"
    junk.write_text("not a policy")
    assert main(["h6", "--policy", str(junk), "--no-record"]) == 2
    err = capsys.readouterr().err
    assert "not a stable-baselines3 PPO policy" in err or "needs stable-baselines3" in err
