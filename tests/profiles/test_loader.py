"""Shipped profiles carry the reference method's attributes; bad profiles fail with clear errors."""

from __future__ import annotations

import copy
import tomllib

import pytest

from proprio_logs.errors import ProfileError
from proprio_logs.profiles import (
    ImuSensor,
    JointStateSensor,
    available_profiles,
    load_profile,
    match_profile,
    parse_profile,
    profile_path,
)

# Thesis table A.2, IDs 1..50 in order.
PEPPER_A2 = (
    "j_HeadYaw j_HeadPitch j_LShoulderPitch j_LShoulderRoll j_LElbowYaw j_LElbowRoll j_LWristYaw "
    "j_LHand j_HipRoll j_HipPitch j_KneePitch j_RShoulderPitch j_RShoulderRoll j_RElbowYaw "
    "j_RElbowRoll j_RWristYaw j_RHand BaseAngularVelocityX BaseAngularVelocityY BaseAngularVelocityZ "
    "BaseLinearAccelerationHighX BaseLinearAccelerationHighY BaseLinearAccelerationHighZ "
    "BaseLinearAccelerationLowX BaseLinearAccelerationLowY BaseLinearAccelerationLowZ "
    "BaseOrientationW BaseOrientationX BaseOrientationY BaseOrientationZ c_HeadPitch c_HeadYaw "
    "c_LShoulderPitch c_LShoulderRoll c_LElbowYaw c_LElbowRoll c_LWristYaw c_LHand c_HipRoll "
    "c_HipPitch c_KneePitch c_RShoulderPitch c_RShoulderRoll c_RElbowYaw c_RElbowRoll c_RWristYaw "
    "c_RHand c_WheelFR c_WheelB c_WheelFL"
).split()

# Thesis table A.3, IDs 1..65 in order.
_NAO_JOINTS = (
    "HeadYaw HeadPitch LShoulderPitch LShoulderRoll LElbowYaw LElbowRoll LWristYaw LHand "
    "RShoulderPitch RShoulderRoll RElbowYaw RElbowRoll RWristYaw RHand LHipYawPitch LHipRoll "
    "LHipPitch LKneePitch LAnklePitch LAnkleRoll RHipRoll RHipPitch RKneePitch RAnklePitch RAnkleRoll"
).split()
NAO_A3 = (
    [f"j_{j}" for j in _NAO_JOINTS]
    + [f"{g}{a}" for g in ("Accelerometer", "Angle", "BaseLinearAccelerationHigh",
                           "BaseLinearAccelerationLow", "Gyroscope") for a in "XYZ"]
    + [f"c_{j}" for j in _NAO_JOINTS]
)


def test_shipped_profiles_listed():
    assert {"pepper", "nao"} <= set(available_profiles())


def test_pepper_has_the_method_attributes_in_order():
    p = load_profile("pepper")
    assert p.attributes == tuple(PEPPER_A2)
    assert len(p.attributes) == 50
    assert p.rate_hz == 10
    assert len(p.classes) == 7


def test_nao_has_the_method_attributes_in_order():
    p = load_profile("nao")
    assert p.attributes == tuple(NAO_A3)
    assert len(p.attributes) == 65


@pytest.mark.parametrize("name", ["pepper", "nao"])
def test_joint_ranges_are_ordered_and_complete(name):
    p = load_profile(name)
    for s in p.sensors:
        if isinstance(s, JointStateSensor):
            assert len(s.lo) == len(s.hi) == len(s.names)
            assert all(a < b for a, b in zip(s.lo, s.hi))


def test_attribute_groups_cover_sensors_and_imu_parts():
    g = load_profile("pepper").attribute_groups()
    assert len(g["joint"]) == 17 and len(g["current"]) == 20 and len(g["imu"]) == 13
    assert g["angular_velocity"] == ("BaseAngularVelocityX", "BaseAngularVelocityY", "BaseAngularVelocityZ")
    assert len(g["acceleration"]) == 6 and len(g["orientation"]) == 4
    nao = load_profile("nao").attribute_groups()
    assert nao["orientation"] == ("AngleX", "AngleY", "AngleZ")


def test_imu_raw_fields_are_the_components_used():
    imu = load_profile("pepper").sensor("imu")
    assert isinstance(imu, ImuSensor)
    assert imu.raw_fields[:3] == ("angular_velocity.x", "angular_velocity.y", "angular_velocity.z")
    assert imu.raw_fields[-4:] == ("orientation.w", "orientation.x", "orientation.y", "orientation.z")


def _pepper_dict() -> dict:
    return tomllib.loads(profile_path("pepper").read_text())


def test_hash_follows_content_not_path(tmp_path):
    a = load_profile("pepper")
    copy_path = tmp_path / "mine.toml"
    copy_path.write_text(profile_path("pepper").read_text())
    assert load_profile(copy_path).hash == a.hash
    d = _pepper_dict()
    d["sensors"][0]["hi"][0] = 2.1
    assert parse_profile(d).hash != a.hash


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d.pop("classes"), "'classes' must be a list of strings, got 'nothing'"),
        (lambda d: d["sensors"][0].update(kind="camera"), "'sensors[0].kind' must be one of 'joint_state', 'imu', 'fields'"),
        (lambda d: d["sensors"][0]["lo"].pop(), "'sensors[0].lo' must be a list of 17 numbers (one per name)"),
        (lambda d: d["sensors"][0].update(field="torque"), "'sensors[0].field' must be 'position', 'velocity' or 'effort'"),
        (lambda d: d["sensors"][1]["outputs"][1].pop("cutoff_hz"), "'sensors[1].outputs[1].cutoff_hz' must be a positive number (Hz)"),
        (lambda d: d.update(rate_hz=0), "'rate_hz' must be a positive number (Hz), got 0"),
        (lambda d: d["sensors"][0].update(index=[0, 1]), "'sensors[0].index' must be a list of 17 non-negative integers"),
        (lambda d: d["sensors"][2].update(prefix="j_", names=d["sensors"][0]["names"] + ["A", "B", "C"]), "attribute names must be unique"),
        (lambda d: d.update(twist={"sideways": [0, 1, 0]}), "'twist.sideways' must be a key among the classes"),
        (lambda d: d.update(twist={"forward": [1, 0]}), "'twist.forward' must be [vx, vy, wz]: three numbers"),
        (lambda d: d.update(twist=[1, 0, 0]), "'twist' must be a table of class = [vx, vy, wz]"),
    ],
)
def test_invalid_profiles_say_what_is_wrong(edit, message):
    d = copy.deepcopy(_pepper_dict())
    edit(d)
    with pytest.raises(ProfileError, match="Profile <dict>: ") as e:
        parse_profile(d)
    assert message in str(e.value)


def test_explicit_index_mapping_is_kept():
    d = _pepper_dict()
    d["sensors"][0]["index"] = list(range(16, -1, -1))
    s = parse_profile(d).sensor("joint")
    assert isinstance(s, JointStateSensor) and s.index == tuple(range(16, -1, -1))


def test_unknown_profile_and_bad_toml(tmp_path):
    with pytest.raises(ProfileError, match="No profile named 'kuka'. Shipped profiles: .*nao.*pepper"):
        load_profile("kuka")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = [")
    with pytest.raises(ProfileError, match="is not valid TOML"):
        load_profile(bad)


def test_match_profile_by_topics():
    pepper = {"/joint_states": "JointState", "/joint_currents": "JointState", "/imu/base": "Imu"}
    assert match_profile(pepper) == "pepper"
    nao = {"/joint_states": "JointState", "/joint_currents": "JointState", "/imu/torso": "Imu"}
    assert match_profile(nao) == "nao"
    assert match_profile({"/chatter": "String"}) is None


def test_twist_table_names_the_base_motion_of_any_class_set():
    """Standard class names get the standard twist without a table; a profile with its own
    names declares [twist], which changes the hash (a profile without one keeps its old hash)."""
    pepper = load_profile("pepper")
    assert pepper.twist == () and pepper.base_twist["rotate_cw"] == (0.0, 0.0, -1.0)
    assert "twist" not in pepper.to_dict()
    d = _pepper_dict()
    d["classes"] = ["idle", "drive", "reverse", "spin_left"]
    d["standing_class"] = "idle"
    d["twist"] = {"idle": [0, 0, 0], "drive": [0.5, 0, 0], "reverse": [-0.5, 0, 0], "spin_left": [0, 0, 1.2]}
    mine = parse_profile(d)
    assert mine.base_twist["drive"] == (0.5, 0.0, 0.0) and mine.hash != pepper.hash
    d.pop("twist")
    assert parse_profile(d).base_twist == {}  # no standard names: nothing to check against
