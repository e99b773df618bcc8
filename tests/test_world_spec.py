"""The vehicle and world built with MjSpec: the same model as the MJCF text it replaced, an exact
export, massless collision geometry, a ground plane with contacts.

tests/data/mjcf_reference/ holds the MJCF text the string generator wrote before the model was
built with MjSpec (mjrotor 0.x, ``to_mjcf(af)`` and the engine's form), frozen as the reference.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from conftest import ROOT, SHIPPED

import mjrotor
from mjrotor.model.airframe import parse_airframe_text
from mjrotor.model.collision import gear_dimensions
from mjrotor.model.spec import VEHICLE_BODY, compile_spec, vehicle_spec, world_spec, world_spec_and_children
from mjrotor.model.xmlwriter import write_mjcf
from mjrotor.physics import forcemodel as fm
from mjrotor.physics.engine import Simulator

REFERENCE = ROOT / "tests" / "data" / "mjcf_reference"
# what the collision geometry changes in a compiled model: geoms and what is derived from them
GEOMETRY = ("geom_", "bvh_", "body_bvh", "body_geom", "body_contype", "body_conaffinity", "name", "nbvh", "ngeom",
            "oct_", "body_margin")


def model_arrays(m: mujoco.MjModel, skip=()) -> dict:
    out = {}
    for k in dir(m):
        if k.startswith("_") or k.startswith(skip):
            continue
        a = getattr(m, k)
        if isinstance(a, np.ndarray):
            out[k] = a
    return out


def differing(a: mujoco.MjModel, b: mujoco.MjModel, skip=()) -> list[str]:
    x, y = model_arrays(a, skip), model_arrays(b, skip)
    return [k for k in x if x[k].shape != y[k].shape or not np.array_equal(x[k], y[k], equal_nan=True)]


def engine_size(af) -> tuple[int, int]:
    return fm.block_size([fm.vehicle_forces(af)]), fm.userdata_size(1)


@pytest.mark.parametrize("name", SHIPPED)
def test_the_spec_compiles_to_the_model_of_the_old_mjcf_text(name):
    af = mjrotor.load_airframe(name)
    for suffix, engine in (("", None), ("_engine", engine_size(af))):
        old = mujoco.MjModel.from_xml_path(str(REFERENCE / f"{name}{suffix}.xml"))
        new = compile_spec(vehicle_spec(af, engine=engine), af)
        assert differing(old, new, GEOMETRY) == []
        assert new.ngeom > old.ngeom  # the landing gear came in


@pytest.mark.parametrize("name", ["h6", "x8", "hex_tilted", "quad_plus"])
def test_free_flight_is_bit_identical_to_the_old_model(name):
    af = mjrotor.load_airframe(name)
    sim = Simulator(af)  # installs mjrotor's callbacks; its model is compiled from the spec
    old = mujoco.MjModel.from_xml_path(str(REFERENCE / f"{name}_engine.xml"))
    old.numeric(fm.NUMERIC_NAME).data[:] = sim.model.numeric(fm.NUMERIC_NAME).data
    rng = np.random.default_rng(3)
    w = np.sqrt(af.weight / af.b.sum())
    ctrl = (w * rng.uniform(0.8, 1.25, size=(300, af.n_rotors))) ** 2
    runs = []
    for m in (sim.model, old):
        d = mujoco.MjData(m)
        d.qpos[:3] = [0.0, 0.0, 1.0]
        d.qpos[3] = 1.0
        d.act[:] = w
        out = []
        for c in ctrl:
            d.ctrl[:] = c
            d.userdata[0] = d.time
            mujoco.mj_step(m, d)
            out.append(np.r_[d.qpos, d.qvel, d.act])
        runs.append(np.array(out))
    assert np.abs(runs[0][:, 3:7] - runs[0][0, 3:7]).max() > 1e-3  # it really turned
    np.testing.assert_array_equal(runs[0], runs[1])


@pytest.mark.parametrize("name", SHIPPED)
def test_the_export_is_exact(name):
    af = mjrotor.load_airframe(name)
    for ground in (None, 0.0, -0.25):
        for engine in (None, engine_size(af)):
            spec = world_spec(af, ground=ground, engine=engine)
            assert differing(compile_spec(spec, af), mujoco.MjModel.from_xml_string(write_mjcf(spec))) == []
    # MuJoCo's own writer rounds to 6 significant digits: what the exact writer is for
    rounded = mujoco.MjModel.from_xml_string(vehicle_spec(af).to_xml())
    assert rounded.body_mass[1] != af.mass or not np.array_equal(rounded.actuator_gear, compile_spec(
        vehicle_spec(af), af).actuator_gear)


def test_the_builders_children_give_the_same_text_and_a_changed_body_is_walked_whole():
    """to_mjcf walks the vehicle body through the children its builder added (MuJoCo's own lists of
    a body's children are quadratic): the same text as the walk through MuJoCo's lists, sensors and
    camera included; a geom, site or camera added after the builder is written too (MuJoCo's lists)."""
    from test_sensors import ALL_EXACT

    text = (ROOT / "airframes" / "h6.yaml").read_text(encoding="utf-8")
    camera = "camera: {position: [0.05, 0, 0.01], orientation: [0, 15, 0]}"
    af = parse_airframe_text(text + "\n" + ALL_EXACT + "\n" + camera + "\n", "h6.yaml")
    for ground in (None, 0.0):
        spec, children = world_spec_and_children(af, ground=ground)
        kids = children[VEHICLE_BODY]
        assert (len(kids.geoms), len(kids.sites), len(kids.cameras)) == (len(spec.body(VEHICLE_BODY).geoms), 12, 1)
        assert write_mjcf(spec, children) == write_mjcf(spec) == mjrotor.to_mjcf(af, ground=ground)
    body = spec.body(VEHICLE_BODY)
    body.add_geom(name="late_geom", size=[0.01, 0.0, 0.0])
    body.add_site(name="late_site")
    body.add_camera(name="late_camera")
    late = write_mjcf(spec, children)
    assert late == write_mjcf(spec)
    assert all(f'name="late_{kind}"' in late for kind in ("geom", "site", "camera"))


@pytest.mark.parametrize("name", SHIPPED)
def test_collision_geometry_adds_no_mass(name):
    af = mjrotor.load_airframe(name)
    old = mujoco.MjModel.from_xml_path(str(REFERENCE / f"{name}.xml"))
    for ground in (None, 0.0):
        m = compile_spec(world_spec(af, ground=ground), af)
        assert m.body_mass[1] == af.mass
        np.testing.assert_array_equal(m.body_inertia[1], old.body_inertia[1])
        np.testing.assert_array_equal(m.body_iquat[1], old.body_iquat[1])
        np.testing.assert_array_equal(m.body_ipos[1], np.zeros(3))
        assert m.body_subtreemass[0] == af.mass


@pytest.mark.parametrize("name", SHIPPED)
def test_the_world_has_a_ground_with_contacts_and_the_feet_are_lowest(name):
    af = mjrotor.load_airframe(name)
    m = compile_spec(world_spec(af), af)
    assert not m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    ground = m.geom("ground")
    assert ground.type[0] == mujoco.mjtGeom.mjGEOM_PLANE and ground.contype[0] == 1
    # resting level on the ground, only the landing gear touches it, at its height exactly
    h = gear_dimensions(af)["height"]
    d = mujoco.MjData(m)
    d.qpos[:3] = [0.0, 0.0, h - 1e-4]
    d.qpos[3] = 1.0
    mujoco.mj_forward(m, d)
    touching = {m.geom(int(c.geom[1] if c.geom[0] == ground.id else c.geom[0])).name for c in d.contact[: d.ncon]}
    assert touching and all(n.startswith("gear_") for n in touching), touching
    assert np.allclose([c.dist for c in d.contact[: d.ncon]], -1e-4, atol=1e-12)
    free = compile_spec(world_spec(af, ground=None), af)
    assert free.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT and "ground" not in [
        free.geom(i).name for i in range(free.ngeom)]
