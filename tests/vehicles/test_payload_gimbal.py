"""Payloads (mass properties with and without, the [payload] table of a vehicle file), the
gimbal's slew and range limits, and the ground footprint of a photo."""
import math

import numpy as np
import pytest

from skyloop.errors import VehicleConfigError
from vehicles import Aircraft, load_vehicle, make_model
from vehicles.gimbal import CameraSpec, Gimbal, GimbalSpec, euler_of_dcm, ground_footprint, joint_rotation
from vehicles.loader import DATA_DIR
from vehicles.payload import PayloadSpec, combined_mass_properties
from vehicles.rotation import euler_to_quat


def test_combined_mass_properties_add_the_payload_about_the_shared_centre_of_mass():
    inertia = np.diag([0.02, 0.03, 0.04])
    p = PayloadSpec(0.5, below_cg_m=0.2, inertia_kg_m2=(0.001, 0.001, 0.002))
    mass, j = combined_mass_properties(1.5, inertia, p)
    assert mass == pytest.approx(2.0)
    reduced = 1.5 * 0.5 / 2.0 * 0.2 ** 2            # parallel axis with the reduced mass
    assert j[0, 0] == pytest.approx(0.02 + 0.001 + reduced)
    assert j[1, 1] == pytest.approx(0.03 + 0.001 + reduced)
    assert j[2, 2] == pytest.approx(0.042)          # on the vertical axis: no lever arm in yaw
    with pytest.raises(ValueError, match="payload mass"):
        PayloadSpec(0.0)


def test_set_mass_properties_changes_the_physics_and_leaves_the_model_alone():
    model = make_model(load_vehicle("quad-x"))
    ac = Aircraft(model, seed=1)
    bare = model.params.copy()
    ac.set_mass_properties(2.0, np.diag([0.03, 0.03, 0.05]))
    assert ac.mass_kg == 2.0 and np.array_equal(model.params, bare)
    # falling with no thrust is the same whatever the mass; resting on the ground the
    # specific force is g either way -- what a heavier vehicle changes is the thrust it needs
    with pytest.raises(ValueError, match="mass properties"):
        ac.set_mass_properties(-1.0, np.eye(3))


def test_a_vehicle_file_may_carry_a_payload(tmp_path):
    text = (DATA_DIR / "quad-x.toml").read_text()
    f = tmp_path / "cargo.toml"
    f.write_text(text + "\n[payload]\nmass_kg = 0.4\ndrop_m = 1.5\nrelease_output = 10\n")
    spec = load_vehicle(str(f))
    assert spec.payload == PayloadSpec(0.4, drop_m=1.5, release_output=10)
    f.write_text(text + "\n[payload]\nmass_kg = 0.4\nrelease_outptu = 10\n")
    with pytest.raises(VehicleConfigError, match="payload.release_outptu"):
        load_vehicle(str(f))
    f.write_text(text + "\n[payload]\nmass_kg = -1\n")
    with pytest.raises(VehicleConfigError, match="payload.mass_kg"):
        load_vehicle(str(f))


def test_gimbal_joints_slew_at_most_their_rate_and_stop_at_their_range():
    g = Gimbal(GimbalSpec(rate_max_rad_s=math.radians(60), pitch_range_rad=(math.radians(-90), math.radians(20))))
    for _ in range(10):
        g.step(0.1, (0.0, math.radians(-120), 0.0))
    assert g.joints_rad[1] == pytest.approx(math.radians(-60))              # 1 s at 60 deg/s
    for _ in range(10):
        g.step(0.1, (0.0, math.radians(-120), 0.0))
    assert g.joints_rad[1] == pytest.approx(math.radians(-90))              # the end stop


def test_camera_attitude_is_the_vehicle_turned_by_the_joints():
    g = Gimbal(joints_rad=np.array([0.0, math.radians(-30), math.radians(90)]))
    cam = g.camera_dcm(euler_to_quat(0.0, 0.0, math.radians(45)))
    roll, pitch, yaw = euler_of_dcm(cam)
    assert (math.degrees(pitch), math.degrees(yaw)) == pytest.approx((-30.0, 135.0), abs=1e-9)
    assert np.allclose(joint_rotation((0, 0, 0)), np.eye(3))


def test_ground_footprint_of_a_nadir_photo():
    optics = CameraSpec()
    down = Gimbal(joints_rad=np.array([0.0, -math.pi / 2, 0.0])).camera_dcm(euler_to_quat(0, 0, 0))
    corners = ground_footprint(down, (10.0, 5.0, -40.0), 0.0, optics)
    width = 2 * 40 * math.tan(optics.hfov_rad / 2)                          # across the image: east
    height = 2 * 40 * math.tan(optics.vfov_rad / 2)                         # along it: north
    assert width == pytest.approx(40 * optics.sensor_width_mm / optics.focal_length_mm)
    assert np.ptp(corners[:, 1]) == pytest.approx(width) and np.ptp(corners[:, 0]) == pytest.approx(height)
    assert corners.mean(axis=0) == pytest.approx([10.0, 5.0])
    level = Gimbal().camera_dcm(euler_to_quat(0, 0, 0))
    assert ground_footprint(level, (0, 0, -40), 0.0, optics) is None        # looking at the horizon
