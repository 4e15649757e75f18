"""The Nao-like MJCF: a ~5.3 kg, ~0.57 m biped with the 25 joints of the ``nao`` profile.

Less faithful than the Pepper model on purpose: the torso is carried along the path by stiff
servos on six torso joints (x, y, z, yaw, roll, pitch) rather than balanced by its legs, and the
floor is replaced by an upward force on each stance foot. The right hip has no yaw-pitch joint
(on the real robot it is coupled to LHipYawPitch and not in the profile).
"""

from __future__ import annotations

from collections.abc import Callable

from proprio_logs.profiles import JointStateSensor, load_profile

TIMESTEP = 0.002
TORSO_JOINTS = ("torso_x", "torso_y", "torso_z", "torso_yaw", "torso_roll", "torso_pitch")
TORSO_HEIGHT = 0.33  # m, torso origin above the floor when standing

REST = {
    "HeadYaw": 0.0,
    "HeadPitch": 0.0,
    "LShoulderPitch": 1.4,
    "LShoulderRoll": 0.3,
    "LElbowYaw": -1.39,
    "LElbowRoll": -1.0,
    "LWristYaw": 0.0,
    "LHand": 0.25,
    "RShoulderPitch": 1.4,
    "RShoulderRoll": -0.3,
    "RElbowYaw": 1.39,
    "RElbowRoll": 1.0,
    "RWristYaw": 0.0,
    "RHand": 0.25,
    "LHipYawPitch": 0.0,
    "LHipRoll": 0.0,
    "LHipPitch": -0.45,
    "LKneePitch": 0.7,
    "LAnklePitch": -0.35,
    "LAnkleRoll": 0.0,
    "RHipRoll": 0.0,
    "RHipPitch": -0.45,
    "RKneePitch": 0.7,
    "RAnklePitch": -0.35,
    "RAnkleRoll": 0.0,
}

# Servo per joint kind: kp, kv, torque limit (N m), armature, friction.
SERVO = {
    "Head": (10.0, 0.3, 1.5, 0.004, 0.01),
    "Shoulder": (15.0, 0.4, 2.0, 0.004, 0.01),
    "Elbow": (10.0, 0.3, 1.5, 0.003, 0.008),
    "Wrist": (2.0, 0.05, 0.4, 0.0008, 0.002),
    "Hand": (0.5, 0.02, 0.2, 0.0005, 0.001),
    "Leg": (80.0, 2.0, 8.0, 0.01, 0.03),
}


def servo_kind(joint: str) -> str:
    for key in ("Head", "Shoulder", "Elbow", "Wrist", "Hand"):
        if key in joint:
            return key
    return "Leg"


def joint_sensor() -> JointStateSensor:
    s = load_profile("nao").sensor("joint")
    assert isinstance(s, JointStateSensor)
    return s


TORQUE_LIMIT = {j: SERVO[servo_kind(j)][2] for j in REST}


def _arm(p: str, y: float, ja: Callable[[str], str]) -> str:
    return f"""
      <body name="{p}_shoulder" pos="0 {y} 0.1">
        <joint name="{p}ShoulderPitch" {ja(p + "ShoulderPitch")} axis="0 1 0"/>
        <geom type="sphere" size="0.03" mass="0.07"/>
        <body name="{p}_biceps">
          <joint name="{p}ShoulderRoll" {ja(p + "ShoulderRoll")} axis="0 0 1"/>
          <geom type="capsule" fromto="0 0 0 0.105 0 0" size="0.025" mass="0.16"/>
          <body name="{p}_elbow" pos="0.105 0 0">
            <joint name="{p}ElbowYaw" {ja(p + "ElbowYaw")} axis="1 0 0"/>
            <geom type="sphere" size="0.02" mass="0.06"/>
            <body name="{p}_forearm">
              <joint name="{p}ElbowRoll" {ja(p + "ElbowRoll")} axis="0 0 1"/>
              <geom type="capsule" fromto="0 0 0 0.056 0 0" size="0.02" mass="0.08"/>
              <body name="{p}_wrist" pos="0.056 0 0">
                <joint name="{p}WristYaw" {ja(p + "WristYaw")} axis="1 0 0"/>
                <geom type="box" pos="0.03 0 0" size="0.03 0.015 0.02" mass="0.17"/>
                <body name="{p}_finger" pos="0.06 0 0">
                  <joint name="{p}Hand" {ja(p + "Hand")} axis="0 1 0"/>
                  <geom type="box" pos="0.015 0 0" size="0.015 0.01 0.005" mass="0.02"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>"""


def _leg(p: str, y: float, ja: Callable[[str], str]) -> str:
    yaw = f'<joint name="LHipYawPitch" {ja("LHipYawPitch")} axis="0 0.7071 -0.7071"/>' if p == "L" else ""
    return f"""
      <body name="{p}_pelvis" pos="0 {y} -0.085">
        {yaw}
        <geom type="sphere" size="0.02" mass="0.07"/>
        <body name="{p}_hip">
          <joint name="{p}HipRoll" {ja(p + "HipRoll")} axis="1 0 0"/>
          <geom type="sphere" size="0.02" mass="0.14"/>
          <body name="{p}_thigh">
            <joint name="{p}HipPitch" {ja(p + "HipPitch")} axis="0 1 0"/>
            <geom type="capsule" fromto="0 0 0 0 0 -0.1" size="0.03" mass="0.39"/>
            <body name="{p}_tibia" pos="0 0 -0.1">
              <joint name="{p}KneePitch" {ja(p + "KneePitch")} axis="0 1 0"/>
              <geom type="capsule" fromto="0 0 0 0 0 -0.103" size="0.028" mass="0.29"/>
              <body name="{p}_ankle" pos="0 0 -0.103">
                <joint name="{p}AnklePitch" {ja(p + "AnklePitch")} axis="0 1 0"/>
                <geom type="sphere" size="0.02" mass="0.13"/>
                <body name="{p}_foot">
                  <joint name="{p}AnkleRoll" {ja(p + "AnkleRoll")} axis="1 0 0"/>
                  <geom type="box" pos="0.02 0 -0.04" size="0.08 0.045 0.01" mass="0.16"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>"""


def nao_mjcf(joint_friction_scale: float = 1.0) -> str:
    """The MJCF text of the Nao-like model (joint limits from the nao profile)."""
    sensor = joint_sensor()
    limits = dict(zip(sensor.names, zip(sensor.lo, sensor.hi, strict=True), strict=True))

    def ja(j: str) -> str:
        lo, hi = limits[j]
        return f'class="{servo_kind(j)}" range="{lo} {hi}" limited="true"'

    defaults = "\n".join(
        f'    <default class="{k}"><joint armature="{a}" frictionloss="{f * joint_friction_scale:.5f}" '
        f'damping="{kv * 0.1:.4f}"/><position kp="{kp}" kv="{kv}" forcelimited="true" '
        f'forcerange="{-t} {t}"/></default>'
        for k, (kp, kv, t, a, f) in SERVO.items()
    )
    torso_act = "\n".join(
        f'    <position name="{j}" joint="{j}" kp="{kp}" kv="{kv}"/>'
        for j, kp, kv in zip(TORSO_JOINTS, (8000, 8000, 8000, 200, 200, 200), (400, 400, 400, 8, 8, 8), strict=True)
    )
    joint_act = "\n".join(f'    <position name="{j}" joint="{j}" class="{servo_kind(j)}"/>' for j in sensor.names)
    return f"""<mujoco model="nao_like">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{TIMESTEP}" integrator="implicitfast" gravity="0 0 -9.81"/>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.85 0.85 0.9 1"/>
{defaults}
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="20 20 0.1"/>
    <body name="torso" pos="0 0 {TORSO_HEIGHT}">
      <joint name="torso_x" type="slide" axis="1 0 0"/>
      <joint name="torso_y" type="slide" axis="0 1 0"/>
      <joint name="torso_z" type="slide" axis="0 0 1"/>
      <joint name="torso_yaw" type="hinge" axis="0 0 1"/>
      <joint name="torso_roll" type="hinge" axis="1 0 0"/>
      <joint name="torso_pitch" type="hinge" axis="0 1 0"/>
      <geom type="box" pos="0 0 0.04" size="0.04 0.07 0.09" mass="1.2"/>
      <site name="imu" pos="-0.008 0.006 0.027"/>
      <body name="neck" pos="0 0 0.1265">
        <joint name="HeadYaw" {ja("HeadYaw")} axis="0 0 1"/>
        <geom type="cylinder" size="0.015 0.02" mass="0.07"/>
        <body name="head">
          <joint name="HeadPitch" {ja("HeadPitch")} axis="0 1 0"/>
          <geom type="sphere" pos="0 0 0.06" size="0.065" mass="0.6"/>
        </body>
      </body>{_arm("L", 0.098, ja)}{_arm("R", -0.098, ja)}{_leg("L", 0.05, ja)}{_leg("R", -0.05, ja)}
    </body>
  </worldbody>
  <actuator>
{torso_act}
{joint_act}
  </actuator>
  <sensor>
    <accelerometer name="acc" site="imu"/>
    <gyro name="gyro" site="imu"/>
    <framequat name="quat" objtype="site" objname="imu"/>
  </sensor>
</mujoco>
"""
