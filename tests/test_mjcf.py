import subprocess
import sys

import mujoco
import numpy as np
import pytest
from conftest import ROOT, SHIPPED

import mjrotor


@pytest.mark.parametrize("name", SHIPPED)
def test_model_structure(name):
    af = mjrotor.load_airframe(name)
    model = mjrotor.build_model(af)
    assert model.nbody == 2 and model.nv == 6 and model.nu == af.n_rotors
    assert model.body_mass[1] == af.mass  # exact: floats are written with repr
    assert np.all(model.body_ipos[1] == 0)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert np.allclose(model.actuator_ctrlrange[:, 1], af.omega_max**2, rtol=0, atol=0)
    for i, rotor in enumerate(af.rotors):
        assert np.array_equal(model.site_pos[i], rotor.position)
        assert model.actuator_gear[i, 2] == rotor.propulsion.b
        assert model.actuator_gear[i, 5] == rotor.spin * rotor.propulsion.d
        assert model.actuator_dynprm[i, 0] == rotor.propulsion.motor_time_constant
    # no geom adds mass; alone (free flight) the vehicle makes no contacts; only the motors and the
    # nose are visual only, the gear, hub, arms and discs are collision geometry (used in a world)
    assert model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    names = [model.geom(i).name for i in range(model.ngeom)]
    visual = [i for i, n in enumerate(names) if n.startswith(("motor", "nose"))]
    assert visual and np.all(model.geom_contype[visual] == 0) and np.all(model.geom_conaffinity[visual] == 0)
    colliding = [i for i, n in enumerate(names) if n.startswith(("gear_", "hub", "arm", "disc"))]
    assert len(colliding) == model.ngeom - len(visual) and np.all(model.geom_contype[colliding] == 1)


def test_names_are_a_safe_set_that_reaches_xml_unescaped():
    """Names are restricted to letters, digits and _ - . (mjrotor.model.schema.limits): a quote,
    &, <, ]]> or NUL is refused with the field path instead of being escaped into the XML."""
    def spec(name, rotor_name):
        return {
            "name": name, "mass": 0.5, "inertia": [1e-3, 1e-3, 2e-3],
            "rotors": [{"name": f"{rotor_name}{i}", "angle_deg": a, "arm": 0.1, "spin": s}
                       for i, (a, s) in enumerate([(45, "ccw"), (135, "cw"), (225, "ccw"), (315, "cw")])],
            "propulsion": {"b": 1e-6, "d": 1e-8, "omega_max": 2000},
        }

    model = mjrotor.build_model(mjrotor.parse_airframe(spec("quad-1.b_2", "motor.front-")))
    assert mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, 0) == "motor.front-0"
    for bad in ('quote"', "a&b", "x<y>", "end]]>", "nul\x00", "two words", "../up", "-x"):
        with pytest.raises(mjrotor.AirframeError, match="rotors\\[0\\].name: expected a string \\(letters, digits"):
            mjrotor.parse_airframe(spec("ok", bad))
        with pytest.raises(mjrotor.AirframeError, match="name: expected a string \\(letters"):
            mjrotor.parse_airframe(spec(bad, "r"))


def test_cli_writes_file(tmp_path):
    out = tmp_path / "h6.xml"
    r = subprocess.run([sys.executable, "-m", "mjrotor.mjcf", "h6", "-o", str(out)], cwd=ROOT,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    model = mujoco.MjModel.from_xml_path(str(out))
    assert model.nu == 6


def test_cli_bad_airframe_exit_2(tmp_path):
    r = subprocess.run([sys.executable, "-m", "mjrotor.mjcf", "nosuch"], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr and "known airframes" in r.stderr and "h6" in r.stderr
