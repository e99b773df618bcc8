"""Sensors: the airframe's ``sensors:`` section, MuJoCo's sensors on the vehicle, mjrotor's noise.

Noise off, the readings are exact (1e-9 against closed forms); the timestamps lag the truth by
the latency exactly; the noise processes have the Allan deviation (inertial), the standard deviation
and correlation time (GPS), the drift (barometer) and the sizes they are configured with, each within
a tolerance of about four standard errors of the statistic over the record it is drawn from."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from mjrotor.model.airframe import parse_airframe_text
from mjrotor.model.mjcf import to_mjcf
from mjrotor.model.paper import with_model
from mjrotor.model.schema.sensors import (
    BarometerSection,
    GpsSection,
    InertialAxis,
    MagnetometerSection,
    MocapSection,
)
from mjrotor.physics import forcemodel as fm
from mjrotor.physics.engine import Simulator
from mjrotor.scenarios.registry import hover_start
from mjrotor.sensors import InertialErrors, SensorProbe, SensorSuite, allan_deviation
from mjrotor.sensors.measurement import BarometerModel, GpsModel, MagnetometerModel, MocapModel
from mjrotor.types.commands import HeldCommands
from mjrotor.util.constants import GRAVITY
from mjrotor.util.errors import AirframeError
from mjrotor.util.rotations import euler_to_matrix, quat_to_matrix


@pytest.fixture(scope="module")
def h6_text() -> str:
    from pathlib import Path

    return (Path(__file__).resolve().parents[1] / "airframes" / "h6.yaml").read_text(encoding="utf-8")


def with_sensors(text: str, sensors: str) -> object:
    return parse_airframe_text(text + "\n" + sensors + "\n", "h6.yaml")


ALL_EXACT = (
    "sensors: {noise: false, imu: {position: [0.01, -0.02, 0.03], orientation: [10, -20, 30]}, gps: {}, mocap: {},"
    " magnetometer: {}, barometer: {}, rangefinder: {}}"
)


def fly_with_suite(af, initial, omega2, duration, ground=None, **suite_kw):
    sim = Simulator(af, ground=ground)
    suite = SensorSuite(af, sim.model, sim.dt, **suite_kw)
    traj = sim.run(HeldCommands.constant(omega2, duration), duration, initial, observers=[suite])
    return sim, traj, suite.streams()


def at(traj, times):
    i = np.searchsorted(traj.time, times - 1e-12)
    assert np.allclose(traj.time[i], times, atol=1e-12, rtol=0)
    return i


# --- the schema -----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("sensors", "message"),
    [
        ("sensors: {imu: {rate: -5}}", "sensors.imu.rate: expected a positive number (Hz), got -5"),
        ("sensors: {lidar: {}}", "sensors.lidar: unknown sensor kind 'lidar'"),
        ("sensors: {gps: {rate: 7}}", "sensors.gps.rate: 7 Hz is not a whole number of 0.001 s physics steps"),
        ("sensors: {imu: {gyroscope: {noise_density: -1}}}", "sensors.imu.gyroscope.noise_density: expected a non-neg"),
        ("sensors: {barometer: {noise: -0.1}}", "sensors.barometer.noise: expected a non-negative number"),
        ("sensors: {rangefinder: {max_range: 0.01}}", "sensors.rangefinder.max_range: expected a max_range above"),
        ("camera: {rate: 0}", "camera.rate: expected a positive number (Hz), got 0"),
    ],
)
def test_bad_sensor_fields_name_the_field(h6_text, sensors, message):
    with pytest.raises(AirframeError) as info:
        with_sensors(h6_text, sensors)
    text = str(info.value)
    assert message in text and "\n" not in text and text.startswith("h6.yaml:")


def test_defaults_are_the_datasheets(h6_text):
    af = with_sensors(h6_text, "sensors: {imu: {}, gps: {}}")
    imu = af.sensors.imu
    assert imu.gyroscope.noise_density == pytest.approx(0.0028 * np.pi / 180, rel=1e-12)  # ICM-42688-P
    assert imu.accelerometer.noise_density == pytest.approx(70e-6 * 9.80665, rel=1e-12)
    assert af.sensors.gps.rate == 10.0 and af.sensors.kinds() == ("imu", "gps")


def test_mjcf_has_mujoco_sensors_on_sites(h6_text):
    af = with_sensors(h6_text, ALL_EXACT)
    xml = to_mjcf(af)
    m = mujoco.MjModel.from_xml_string(xml)
    names = [m.sensor(i).name for i in range(m.nsensor)]
    assert names == ["imu_accel", "imu_gyro", "mag_field", "baro_pos", "gps_pos", "gps_vel", "mocap_pos", "mocap_quat",
                     "range"]
    assert np.allclose(m.opt.magnetic, [2.1e-5, 0.0, -4.3e-5])
    assert to_mjcf(parse_airframe_text(h6_text, "h6.yaml")).count("<sensor>") == 0  # nothing without the section


def test_sensors_and_camera_are_in_the_spec_and_its_exact_export(h6_text):
    """The sites, MuJoCo's sensors, the camera, the field and the offscreen buffer come from the
    MjSpec; the exact writer's text compiles to the same model, array for array; without the
    sections the free-flight text is the frozen reference (tests/test_world_spec.py)."""
    from pathlib import Path

    from mjrotor.model.spec import compile_spec, vehicle_spec
    from mjrotor.model.xmlwriter import write_mjcf

    camera = "camera: {width: 1600, height: 900, fovy: 75, position: [0.05, 0, 0.01], orientation: [0, 15, 0]}"
    af = with_sensors(h6_text, ALL_EXACT + "\n" + camera)
    for engine in (None, (fm.block_size([fm.vehicle_forces(af)]), fm.userdata_size(1))):
        spec = vehicle_spec(af, engine=engine)
        built, text = compile_spec(spec, af), write_mjcf(spec)
        exported = mujoco.MjModel.from_xml_string(text)
        for k in dir(built):
            a = getattr(built, k)
            if not k.startswith("_") and isinstance(a, np.ndarray):
                assert np.array_equal(a, getattr(exported, k), equal_nan=True), k
    assert (built.nsensor, built.ncam) == (9, 1)
    assert (built.vis.global_.offwidth, built.vis.global_.offheight) == (1600, 900)
    assert built.cam_fovy[0] == 75.0
    # the camera looks along body +x pitched down 15 deg (MuJoCo's camera looks along its -z)
    R = built.cam_mat0[0].reshape(3, 3)
    down = np.radians(15.0)
    assert np.allclose(-R[:, 2], [np.cos(down), 0.0, -np.sin(down)], atol=1e-12)
    reference = Path(__file__).resolve().parent / "data" / "mjcf_reference" / "h6.xml"
    plain = mujoco.MjModel.from_xml_string(to_mjcf(parse_airframe_text(h6_text, "h6.yaml")))
    old = mujoco.MjModel.from_xml_path(str(reference))
    assert (plain.nsensor, plain.ncam, plain.nsite) == (old.nsensor, old.ncam, old.nsite) == (0, 0, 6)
    assert np.array_equal(plain.opt.magnetic, old.opt.magnetic)


# --- exact readings (noise off) -------------------------------------------------------------------


def test_accelerometer_in_hover_reads_thrust_over_mass_and_gyro_reads_body_rates(h6_text):
    # the paper's model: the specific force is the thrust alone (no induced inflow or body drag)
    af = with_model(with_sensors(h6_text, "sensors: {noise: false, imu: {rate: 1000}}"), "paper")
    start = hover_start(af, 1.0)
    omega2 = start.rotor_omega2 * np.linspace(0.97, 1.05, af.n_rotors)  # uneven: the vehicle turns and climbs
    sim, traj, st = fly_with_suite(af, start, omega2, 0.3)
    i = at(traj, st["imu.truth_time"])
    thrust = (af.b * traj.omega[i] ** 2).sum(axis=1) / af.mass
    # a site at the COG, axes = body axes: specific force is sum(b w^2)/m along body z, exactly
    assert np.abs(st["imu.accel"][:, 2] - thrust).max() < 1e-9
    assert np.abs(st["imu.accel"][:, :2]).max() < 1e-9
    assert np.abs(st["imu.gyro"] - traj.omega_body[i]).max() < 1e-9
    assert np.abs(traj.omega_body[i]).max() > 0.1  # it did turn


def test_mounted_imu_reads_specific_force_identity_and_rotated_rates(h6_text):
    af = with_sensors(h6_text, ALL_EXACT)
    start = hover_start(af, 1.0)
    omega2 = start.rotor_omega2 * np.linspace(0.95, 1.06, af.n_rotors)
    sim, traj, st = fly_with_suite(af, start, omega2, 0.3)
    i = at(traj, st["imu.truth_time"])
    Rm = euler_to_matrix(np.radians([10.0, -20.0, 30.0]))  # sensor -> body
    r = np.array([0.01, -0.02, 0.03])
    assert np.abs(st["imu.gyro"] - traj.omega_body[i] @ Rm).max() < 1e-9
    # specific force at an offset site r: R_m^T (R^T (a - g) + w_dot x r + w x (w x r)), with a, w_dot
    # MuJoCo's qacc at the same state (the probe's MjData after its mj_forward)
    probe = SensorProbe(sim.model)
    L = sim.layout
    for j in i[5::20]:
        row = np.zeros(L.size)
        row[L.time] = traj.time[j]
        row[L.position], row[L.quaternion] = traj.position[j], traj.quaternion[j]
        row[L.velocity], row[L.omega_body] = traj.velocity[j], traj.omega_body[j]
        row[L.act] = traj.omega[j] if sim.mode == fm.MODE_OMEGA else traj.omega[j] ** 2
        sd = probe.read(row, omega2)
        d = probe.data
        R = quat_to_matrix(traj.quaternion[j])
        w, wdot = d.qvel[3:6], d.qacc[3:6]
        f_body = R.T @ (d.qacc[:3] + np.array([0.0, 0.0, GRAVITY])) + np.cross(wdot, r) + np.cross(w, np.cross(w, r))
        assert np.abs(sd[probe.slices["imu_accel"]] - Rm.T @ f_body).max() < 1e-9
        assert np.abs(wdot).max() > 0.1  # the terms at the offset are not zero
    assert np.abs(st["mocap.position"] - traj.position[at(traj, st["mocap.truth_time"])]).max() < 1e-12


def test_accelerometer_at_rest_reads_plus_g_in_the_body_frame(h6_text):
    """Held by a weld to the world (test only: the vehicle has no ground contact here), tilted."""
    af = with_sensors(h6_text, "sensors: {noise: false, imu: {}}")
    xml = to_mjcf(af)
    body = '<body name="vehicle" pos="0 0 1.0">'
    assert body in xml
    xml = xml.replace(body, '<body name="vehicle" pos="0 0 1" euler="0.3 -0.2 0.1">')
    xml = xml.replace("  <sensor>", '  <equality><weld body1="vehicle"/></equality>\n  <sensor>')
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    for _ in range(3000):  # the soft weld settles
        mujoco.mj_step(m, d)
    mujoco.mj_forward(m, d)
    R = d.xmat[m.body("vehicle").id].reshape(3, 3)
    accel = d.sensor("imu_accel").data
    assert np.abs(accel - R.T @ np.array([0.0, 0.0, GRAVITY])).max() < 1e-9
    assert abs(np.linalg.norm(accel) - GRAVITY) < 1e-9


def test_accelerometer_at_rest_on_the_ground_of_a_world_reads_plus_g(h6_text):
    """Standing on its landing gear on the room's floor, rotors stopped (takeoff_land's idle phase), through
    the world engine and the SensorSuite of a world, the IMU mounted tilted and off the COG: after the gear
    settles (0.3 s) it reads R_m^T R^T (0, 0, +g) and the gyro zero, each to 1e-9. At rest the contact holds
    the vehicle still (|v| ~ 1e-12 m/s) and MuJoCo's contact solver leaves a residual acceleration of
    ~2e-15 m/s^2 (measured); during the first 0.1 s, while the gear settles, it is up to 0.05 m/s^2."""
    from mjrotor.scenarios.in_world import fly_in_world
    from mjrotor.world.scene import Pose

    imu = "imu: {position: [0.01, -0.02, 0.03], orientation: [10, -20, 30]}"
    af = with_sensors(h6_text, f"sensors: {{noise: false, {imu}}}")
    r = fly_in_world("room", [af], [Pose((1.0, 0.5, 0.0), 30.0)], "takeoff_land", duration=1.0,
                     params={"idle_time": 5.0}, with_crosscheck=False)
    traj, st = r.trajectory, r.trajectory.streams
    settled = st["imu.truth_time"] >= 0.3
    i = at(traj, st["imu.truth_time"][settled])
    Rm = euler_to_matrix(np.radians([10.0, -20.0, 30.0]))  # sensor -> body
    expected = np.einsum("ji,njk,k->ni", Rm, quat_to_matrix(traj.quaternion[i]), np.array([0.0, 0.0, GRAVITY]))
    assert np.abs(st["imu.accel"][settled] - expected).max() < 1e-9
    assert np.abs(st["imu.gyro"][settled]).max() < 1e-9
    assert np.abs(np.linalg.norm(st["imu.accel"][settled], axis=1) - GRAVITY).max() < 1e-9
    assert np.abs(traj.velocity[i]).max() < 1e-9 and traj.position[i, 2].max() < 0.1  # on its gear, still
    assert np.abs(expected[:, :2]).max() > 1.0  # the tilted mount: the check is not (0, 0, g) by chance


def test_samples_lag_the_truth_by_their_latency_exactly_on_their_own_rates(h6_text):
    text = (
        "sensors: {noise: false, gps: {rate: 5, latency: 0.137}, mocap: {rate: 250, latency: 0.0031},"
        " barometer: {rate: 20, latency: 0.02}, imu: {rate: 500, latency: 0.0017},"
        " magnetometer: {rate: 25, latency: 0.013}, rangefinder: {rate: 40, latency: 0.029}}"
    )
    af = with_sensors(h6_text, text)
    start = hover_start(af, 1.0)
    omega2 = start.rotor_omega2 * np.linspace(1.0, 1.04, af.n_rotors)  # it climbs and turns
    sim, traj, st = fly_with_suite(af, start, omega2, 1.0, ground=0.0)
    lags = (("gps", 5, 0.137), ("mocap", 250, 0.0031), ("barometer", 20, 0.02), ("imu", 500, 0.0017),
            ("magnetometer", 25, 0.013), ("rangefinder", 40, 0.029))
    for kind, rate, latency in lags:
        truth, stamp = st[f"{kind}.truth_time"], st[f"{kind}.time"]
        assert np.array_equal(stamp, truth + latency)
        assert np.allclose(truth, np.arange(1, len(truth) + 1) / rate, atol=1e-12, rtol=0)
        assert len(truth) == int(round(rate * 1.0))
    i = at(traj, st["gps.truth_time"])
    assert np.abs(st["gps.position"] - traj.position[i]).max() < 1e-12
    assert np.abs(st["gps.velocity"] - traj.velocity[i]).max() < 1e-12
    assert np.abs(st["barometer.altitude"][:, 0] - traj.position[at(traj, st["barometer.truth_time"]), 2]).max() < 1e-12
    # the values are the truth at the truth time (not at the stamp): the gyro, the field, the height
    assert np.abs(st["imu.gyro"] - traj.omega_body[at(traj, st["imu.truth_time"])]).max() < 1e-9
    j = at(traj, st["magnetometer.truth_time"])
    field = np.einsum("nji,j->ni", quat_to_matrix(traj.quaternion[j]), np.array([2.1e-5, 0.0, -4.3e-5]))
    assert np.abs(st["magnetometer.field"] - field).max() < 1e-9 * np.linalg.norm(field[0])
    k = at(traj, st["rangefinder.truth_time"])  # the beam (body -z) tilted with the body: height / cos(tilt)
    slant = traj.position[k, 2] / quat_to_matrix(traj.quaternion[k])[:, 2, 2]
    assert np.abs(st["rangefinder.distance"][:, 0] - slant).max() < 1e-9
    assert traj.position[-1, 2] - traj.position[0, 2] > 0.05  # it moved: the comparison means something
    assert np.abs(traj.omega_body).max() > 0.1  # and turned: a field or a rate a step late would differ


def test_rangefinder_reads_the_height_above_the_ground(h6_text):
    text = h6_text
    af = with_sensors(text, "sensors: {noise: false, rangefinder: {max_range: 4.0}}")
    start = hover_start(af, 1.3)
    sim, traj, st = fly_with_suite(af, start, start.rotor_omega2, 0.2, ground=0.0)
    k = at(traj, st["rangefinder.truth_time"])  # the beam (body -z) tilted with the body: height / cos(tilt)
    slant = traj.position[k, 2] / quat_to_matrix(traj.quaternion[k])[:, 2, 2]
    assert np.abs(st["rangefinder.distance"][:, 0] - slant).max() < 1e-9
    af_short = with_sensors(text, "sensors: {noise: false, rangefinder: {max_range: 1.0}}")
    _, _, st2 = fly_with_suite(af_short, start, start.rotor_omega2, 0.1, ground=0.0)
    assert np.all(st2["rangefinder.distance"] == -1.0)  # beyond its range: no return


# --- noise ----------------------------------------------------------------------------------------


def test_noise_is_seeded_per_run_and_per_vehicle(h6_text):
    af = with_sensors(h6_text, "sensors: {imu: {}, gps: {}, barometer: {}}")
    start = hover_start(af, 1.0)
    runs = [fly_with_suite(af, start, start.rotor_omega2, 0.3, seed=s, vehicle=v)[2] for s, v in ((3, 0), (3, 0),
                                                                                                  (4, 0), (3, 1))]
    for key in ("imu.accel", "imu.gyro", "gps.position", "barometer.altitude"):
        assert np.array_equal(runs[0][key], runs[1][key])
        assert not np.array_equal(runs[0][key], runs[2][key])
        assert not np.array_equal(runs[0][key], runs[3][key])


def test_inertial_error_model_terms():
    spec = InertialAxis(noise_density=0.0, bias_random_walk=0.0, bias_turn_on=0.1, scale_factor=0.01,
                        misalignment=0.02, range=2.0, resolution=0.001)
    e = InertialErrors(spec, 100.0, np.random.default_rng(0))
    x = np.array([[0.3, -0.4, 0.5], [10.0, 0.0, -10.0]])
    y = e.apply(x)
    expected = np.round(np.clip(np.array([e.matrix @ v for v in x]) + e.bias0, -2.0, 2.0) / 0.001) * 0.001
    assert np.array_equal(y, expected)
    assert y[1, 0] == 2.0 and y[1, 2] == -2.0  # saturated
    assert np.count_nonzero(e.matrix - np.eye(3)) == 9 and np.abs(e.bias0).max() > 0


def test_allan_deviation_of_a_static_gyro():
    """4 h at 100 Hz, three axes: the white noise's -1/2 line gives N at 1 s (5 %), the bias random
    walk's +1/2 line gives K (10 %)."""
    N, K = 0.0028 * np.pi / 180, 3.8785e-5
    spec = InertialAxis(noise_density=N, bias_random_walk=K, bias_turn_on=0.0, scale_factor=0.0, misalignment=0.0,
                        range=1e9, resolution=0.0)
    rate, hours = 100.0, 4.0
    y = InertialErrors(spec, rate, np.random.default_rng(2026)).apply(np.zeros((int(3600 * rate * hours), 3)))
    taus = np.logspace(np.log10(2 / rate), np.log10(3600 * hours / 30), 40)  # up to T/30: enough clusters
    var = np.mean([allan_deviation(y[:, a], rate, taus)[1] ** 2 for a in range(3)], axis=0)
    t = allan_deviation(y[:, 0], rate, taus)[0]
    s = np.sqrt(var)
    short = t <= 0.2  # well below the crossover (~2 s)
    slope, icpt = np.polyfit(np.log(t[short]), np.log(s[short]), 1)
    assert abs(slope + 0.5) < 0.02
    assert abs(np.exp(icpt) / N - 1) < 0.05  # sigma(1 s) on the -1/2 line
    crossover = np.sqrt(3) * N / K  # N / sqrt(tau) = K sqrt(tau / 3)
    longest = t >= 20 * crossover
    slope_long = np.polyfit(np.log(t[longest]), np.log(s[longest]), 1)[0]
    assert abs(slope_long - 0.5) < 0.1
    # sigma^2 = N^2 / tau + K^2 tau / 3 fitted (relative weights) past the crossover
    long = t >= 5 * crossover
    A = np.c_[1 / t[long], t[long] / 3] / var[long, None]
    coef = np.linalg.lstsq(A, np.ones(long.sum()), rcond=None)[0]
    assert abs(np.sqrt(coef[1]) / K - 1) < 0.10


def test_magnetometer_reads_the_world_field_in_its_frame_with_hard_and_soft_iron(h6_text):
    """Noise off: the world field B rotated into the (tilted) sensor frame, R_m^T R^T B, to 1e-9 of |B|
    while the vehicle turns. With the white noise and the quantisation set to zero but the noise models on,
    the hard and soft iron as documented: y = S (R_m^T R^T B) + b_hard, to 1e-9 of |B|."""
    mount = "orientation: [5, 10, -40], position: [0.02, 0.0, 0.01]"
    iron = "hard_iron: [3.0e-6, -2.0e-6, 1.5e-6], soft_iron: [1.05, 0.02, -0.01, 0.02, 0.97, 0.03, -0.01, 0.03, 1.01]"
    Rm = euler_to_matrix(np.radians([5.0, 10.0, -40.0]))
    B = np.array([2.1e-5, 0.0, -4.3e-5])
    S = np.array([1.05, 0.02, -0.01, 0.02, 0.97, 0.03, -0.01, 0.03, 1.01]).reshape(3, 3)
    h = np.array([3.0e-6, -2.0e-6, 1.5e-6])
    for sensors, with_iron in ((f"sensors: {{noise: false, magnetometer: {{{mount}, {iron}}}}}", False),
                               (f"sensors: {{magnetometer: {{{mount}, {iron}, noise: 0, resolution: 0}}}}", True)):
        af = with_sensors(h6_text, sensors)
        start = hover_start(af, 1.0)
        sim, traj, st = fly_with_suite(af, start, start.rotor_omega2 * np.linspace(0.96, 1.05, af.n_rotors), 0.5)
        R = quat_to_matrix(traj.quaternion[at(traj, st["magnetometer.truth_time"])])
        exact = np.einsum("ji,nkj,k->ni", Rm, R, B)  # R_m^T R^T B
        expected = exact @ S.T + h if with_iron else exact
        assert np.abs(st["magnetometer.field"] - expected).max() < 1e-9 * np.linalg.norm(B)
        assert np.abs(exact - exact[0]).max() > 0.1 * np.linalg.norm(B)  # it turned: the field moved in its frame


def test_magnetometer_noise_and_quantisation():
    """200 000 samples of a static field: the white noise's standard deviation is the configured 0.3 uT
    within 1 % (its standard error 0.16 %); with the BMM150's 0.3 uT resolution every reading is a
    whole number of steps."""
    b = np.tile([2.1e-5, 0.0, -4.3e-5], (200_000, 1))
    model = MagnetometerModel(MagnetometerSection(resolution=0.0), np.random.default_rng(5), True)
    err = model.measure({"field": b})["field"] - b
    assert np.abs(err.std(axis=0) / 3e-7 - 1).max() < 0.01
    assert np.abs(err.mean(axis=0)).max() < 4 * 3e-7 / np.sqrt(len(b))  # unbiased: 4 standard errors
    steps = MagnetometerModel(MagnetometerSection(), np.random.default_rng(5), True).measure({"field": b[:1000]})
    k = steps["field"] / 3e-7
    assert np.abs(k - np.rint(k)).max() < 1e-6


def test_gps_error_is_gauss_markov_of_its_sigma_and_correlation_time():
    """A static receiver, 200 000 fixes at 10 Hz (5.6 h), white noise off, tau = 5 s (the same code as the
    default 60 s, whose record would be 12 times longer for the same tolerance): per axis the correlated
    error's standard deviation is sigma (0.5, 0.5, 1.0) m within 3 % (pooled standard error ~0.65 %:
    (2/N)(1 + a^2)/(1 - a^2) for an AR(1) of a = exp(-T/tau)), its lag-one correlation gives tau within 5 %
    (standard error ~1.3 %), and it is correlated over tau: exp(-1) at a lag of tau (within 0.05). Started
    stationary: over 4000 receivers the first error's spread is sigma within 6 % (standard error 1.1 %).
    The velocity's white noise is 0.05 m/s within 1 %."""
    sigma, tau, rate, n = np.array([0.5, 0.5, 1.0]), 5.0, 10.0, 200_000
    spec = GpsSection(rate=rate, correlation_time=tau, position_noise=0.0)
    zeros = np.zeros((n, 3))
    out = GpsModel(spec, np.random.default_rng(11), True).measure({"position": zeros, "velocity": zeros})
    x = out["position"] / sigma  # each axis in units of its sigma
    assert np.abs(x.std(axis=0) - 1).max() < 0.045  # each axis: 4 standard errors of one axis (1.1 %)
    assert abs(np.sqrt(np.mean(x**2)) - 1) < 0.03  # pooled
    a = float(np.sum(x[1:] * x[:-1]) / np.sum(x[:-1] ** 2))
    assert abs(-1.0 / (rate * np.log(a)) / tau - 1) < 0.05
    lag = int(tau * rate)
    rho = float(np.sum(x[lag:] * x[:-lag]) / np.sum(x**2))
    assert abs(rho - np.exp(-1.0)) < 0.05
    assert np.abs(out["velocity"].std(axis=0) / 0.05 - 1).max() < 0.01
    first = np.array([GpsModel(GpsSection(), np.random.default_rng(s), True).error for s in range(4000)])
    assert np.abs(first.std(axis=0) / sigma - 1).max() < 0.06


def test_barometer_drift_noise_and_offset():
    """A static barometer at 50 Hz, 200 000 samples (67 min): with the white noise off the altitude error is
    a random walk of the configured 0.01 m/sqrt(s) (its steps' standard deviation 0.01/sqrt(50) m within 1 %,
    standard error 0.16 %, and uncorrelated: lag-one correlation of the steps within 4/sqrt(N) = 0.009 of 0);
    with the drift off the white noise is 0.1 m within 1 %; the turn-on offset's spread over 4000
    barometers is the configured 0.66 m within 6 % (standard error 1.1 %), constant through a record."""
    n, rate = 200_000, 50.0
    z = np.zeros((n, 1))
    walk = BarometerModel(BarometerSection(noise=0.0), np.random.default_rng(3), True).measure({"altitude": z})
    steps = np.diff(walk["altitude"][:, 0])
    assert abs(steps.std() / (0.01 / np.sqrt(rate)) - 1) < 0.01
    assert abs(np.corrcoef(steps[1:], steps[:-1])[0, 1]) < 4 / np.sqrt(n)
    white = BarometerModel(BarometerSection(drift=0.0), np.random.default_rng(3), True).measure({"altitude": z})
    assert abs(white["altitude"].std() / 0.1 - 1) < 0.01
    offsets = []
    for s in range(4000):
        m = BarometerModel(BarometerSection(drift=0.0, noise=0.0, bias_turn_on=0.66), np.random.default_rng(s), True)
        y = m.measure({"altitude": np.full((3, 1), 10.0)})["altitude"][:, 0] - 10.0
        assert np.abs(y - m.offset).max() < 1e-12
        offsets.append(m.offset)
    assert abs(np.std(offsets) / 0.66 - 1) < 0.06


def test_mocap_noise_size():
    """200 000 poses of a still marker: the position noise is the configured 0.5 mm and the attitude noise
    0.1 deg per axis (the rotation vector of the measured attitude relative to the true one), each within
    1 % (standard error 0.16 %)."""
    n = 200_000
    q_true = np.tile([np.cos(0.3), 0.0, 0.0, np.sin(0.3)], (n, 1))  # turned 34 deg about z
    out = MocapModel(MocapSection(), np.random.default_rng(9), True).measure(
        {"position": np.zeros((n, 3)), "quaternion": q_true})
    assert np.abs(out["position"].std(axis=0) / 5e-4 - 1).max() < 0.01
    R_true, R_meas = quat_to_matrix(q_true), quat_to_matrix(out["quaternion"])
    D = np.einsum("nji,njk->nik", R_true, R_meas)  # R_true^T R_meas: the error in the marker frame
    dtheta = 0.5 * np.stack([D[:, 2, 1] - D[:, 1, 2], D[:, 0, 2] - D[:, 2, 0], D[:, 1, 0] - D[:, 0, 1]], axis=1)
    assert np.abs(np.degrees(dtheta).std(axis=0) / 0.1 - 1).max() < 0.01
    assert np.allclose(np.linalg.norm(out["quaternion"], axis=1), 1.0, atol=1e-12)


def test_each_vehicle_of_a_batch_reads_its_own_state_and_draws_its_own_noise(h6_text):
    """Two vehicles in one batch, 0.5 m apart: noise off, each one's GPS and barometer read its own
    truth (1e-9); noise on, the two draw different streams from the same run seed."""
    from mjrotor.physics.engine import BatchSimulator
    from mjrotor.sensors import SensorObserver

    exact = with_sensors(h6_text, "sensors: {noise: false, gps: {latency: 0.0}, barometer: {}}")
    noisy = with_sensors(h6_text, "sensors: {gps: {}, barometer: {}}")
    for af in (exact, noisy):
        start = hover_start(af, 1.0).batched(2)
        start.position[1] = [0.5, 0.0, 1.5]
        sim = BatchSimulator(af, 2)
        suites = [SensorSuite(af, sim.model, sim.dt, seed=7, vehicle=v) for v in range(2)]
        held = HeldCommands.constant(start.rotor_omega2[0], 0.3)
        traj = sim.run(held, 0.3, start, observers=[SensorObserver(suites)])
        st = [s.streams() for s in suites]
        if af is exact:
            for v in range(2):
                one = traj.vehicle(v)
                i = at(one, st[v]["gps.truth_time"])
                assert np.abs(st[v]["gps.position"] - one.position[i]).max() < 1e-9
                j = at(one, st[v]["barometer.truth_time"])
                assert np.abs(st[v]["barometer.altitude"][:, 0] - one.position[j, 2]).max() < 1e-9
            assert np.abs(st[1]["gps.position"][0] - st[0]["gps.position"][0] - [0.5, 0.0, 0.5]).max() < 1e-9
        else:
            assert not np.array_equal(st[0]["barometer.altitude"], st[1]["barometer.altitude"])


@pytest.mark.parametrize("kind", ["imu", "gps", "barometer", "mocap", "magnetometer", "rangefinder"])
def test_measurements_do_not_depend_on_how_the_samples_come(kind):
    """A flight's samples come in blocks as long as its chunks: every sensor model gives the same
    numbers for one block, for pieces of it (across a block of its drawn normals) and one by one."""
    from mjrotor.model.schema import sensors as S
    from mjrotor.sensors.measurement import FIELDS, MODELS

    sections = {"imu": S.ImuSection(), "gps": S.GpsSection(), "barometer": S.BarometerSection(),
                "mocap": S.MocapSection(), "magnetometer": S.MagnetometerSection(),
                "rangefinder": S.RangefinderSection()}
    width = {"accel": 3, "gyro": 3, "position": 3, "velocity": 3, "altitude": 1, "quaternion": 4, "field": 3,
             "distance": 1}
    r = np.random.default_rng(1)
    n = 4200  # past a block of normals (4096 samples)
    exact = {f: r.normal(size=(n, width[f])) for f in FIELDS[kind]}
    if kind == "mocap":
        exact["quaternion"] /= np.linalg.norm(exact["quaternion"], axis=1, keepdims=True)
    if kind == "rangefinder":
        exact["distance"] = np.abs(exact["distance"]) + 1.0
    whole = MODELS[kind](sections[kind], np.random.default_rng(5), True).measure(exact)
    model = MODELS[kind](sections[kind], np.random.default_rng(5), True)
    cuts = [0, 1, 3, 300, 4097, 4098, n]
    parts = [model.measure({f: v[a:b] for f, v in exact.items()}) for a, b in zip(cuts, cuts[1:], strict=False)]
    single = MODELS[kind](sections[kind], np.random.default_rng(5), True)
    ones = [single.measure({f: v[i : i + 1] for f, v in exact.items()}) for i in range(n)]
    for f in whole:
        assert np.array_equal(whole[f], np.concatenate([p[f] for p in parts])), f
        assert np.array_equal(whole[f], np.concatenate([p[f] for p in ones])), f
