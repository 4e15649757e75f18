"""The Pepper-like MJCF: a ~28 kg, ~1.2 m robot on a three-wheel omnidirectional base.

Kinematic tree: ``base_frame`` (slide x, slide y, hinge yaw: moved by the traction forces the
physics loop applies, never teleported) carries the three wheels (hinges with motor inertia,
friction and torque-limited velocity actuators) and, through a spring-damped pitch/roll
compliance at floor level, the ``base`` body with the IMU site and the 17 upper-body joints held
by force-limited position servos. Contacts are off except the bumper against the obstacle of the
``collision`` scenario (one geom pair), which keeps a step at ~30 us.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from proprio_logs.profiles import JointStateSensor, load_profile
from proprio_logs.sim.params import PepperParams

WHEELS = ("WheelFL", "WheelFR", "WheelB")
WHEEL_ANGLES = (math.radians(60.0), math.radians(-60.0), math.radians(180.0))
WHEEL_RADIUS = 0.07  # m
WHEEL_DISTANCE = 0.19  # m, centre to wheel contact
TIMESTEP = 0.002  # s

# Nominal resting posture (rad; hands 0..1), by joint name.
REST = {
    "HeadYaw": 0.0,
    "HeadPitch": -0.2,
    "LShoulderPitch": 1.56,
    "LShoulderRoll": 0.14,
    "LElbowYaw": -1.22,
    "LElbowRoll": -0.52,
    "LWristYaw": 0.0,
    "LHand": 0.6,
    "RShoulderPitch": 1.56,
    "RShoulderRoll": -0.14,
    "RElbowYaw": 1.22,
    "RElbowRoll": 0.52,
    "RWristYaw": 0.0,
    "RHand": 0.6,
    "HipRoll": 0.0,
    "HipPitch": -0.03,
    "KneePitch": 0.0,
}

# Servo per joint kind: kp (N m/rad), kv (N m s/rad), torque limit (N m), armature (kg m^2),
# coulomb friction (N m).
SERVO = {
    "Head": (30.0, 1.0, 4.0, 0.01, 0.03),
    "ShoulderPitch": (60.0, 2.0, 8.0, 0.02, 0.05),
    "ShoulderRoll": (40.0, 1.5, 6.0, 0.015, 0.04),
    "ElbowYaw": (20.0, 0.6, 3.0, 0.008, 0.02),
    "ElbowRoll": (25.0, 0.8, 4.0, 0.008, 0.02),
    "WristYaw": (5.0, 0.1, 0.6, 0.002, 0.005),
    "Hand": (2.0, 0.05, 0.3, 0.001, 0.003),
    "Hip": (800.0, 30.0, 60.0, 0.3, 0.4),
    "Knee": (1200.0, 40.0, 90.0, 0.4, 0.5),
}
WHEEL_TORQUE_LIMIT = 3.0  # N m at the wheel, i.e. ~43 N at the rim
WHEEL_KV = 8.0  # N m per rad/s of wheel speed error
WHEEL_ARMATURE = 0.012  # kg m^2, rotor inertia reflected through the gearbox


def servo_kind(joint: str) -> str:
    """Which `SERVO` row drives a joint."""
    for key in ("ShoulderPitch", "ShoulderRoll", "ElbowYaw", "ElbowRoll", "WristYaw", "Hand", "Knee"):
        if key in joint:
            return key
    return "Hip" if joint.startswith("Hip") else "Head"


def joint_sensor() -> JointStateSensor:
    """The shipped pepper profile's joint sensor: the names and limits the model uses."""
    s = load_profile("pepper").sensor("joint")
    assert isinstance(s, JointStateSensor)
    return s


def _arm(p: str, y: float, ja: Callable[[str], str]) -> str:
    return f"""
      <body name="{p}_shoulder" pos="0 {y} 0.33">
        <joint name="{p}ShoulderPitch" {ja(p + "ShoulderPitch")} axis="0 1 0"/>
        <geom type="sphere" size="0.045" mass="0.3"/>
        <body name="{p}_upperarm">
          <joint name="{p}ShoulderRoll" {ja(p + "ShoulderRoll")} axis="0 0 1"/>
          <geom type="capsule" fromto="0 0 0 0.18 0 0" size="0.04" mass="0.8"/>
          <body name="{p}_elbow" pos="0.18 0 0">
            <joint name="{p}ElbowYaw" {ja(p + "ElbowYaw")} axis="1 0 0"/>
            <geom type="sphere" size="0.035" mass="0.2"/>
            <body name="{p}_forearm">
              <joint name="{p}ElbowRoll" {ja(p + "ElbowRoll")} axis="0 0 1"/>
              <geom type="capsule" fromto="0 0 0 0.15 0 0" size="0.032" mass="0.5"/>
              <body name="{p}_wrist" pos="0.15 0 0">
                <joint name="{p}WristYaw" {ja(p + "WristYaw")} axis="1 0 0"/>
                <geom type="sphere" size="0.025" mass="0.2"/>
                <body name="{p}_hand">
                  <joint name="{p}Hand" {ja(p + "Hand")} axis="0 1 0"/>
                  <geom type="box" pos="0.04 0 0" size="0.04 0.01 0.02" mass="0.1"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>"""


def pepper_mjcf(p: PepperParams, *, obstacle_x: float | None = None) -> str:
    """The MJCF text of one Pepper instance (``p`` sets friction and load distribution).

    ``obstacle_x``: put a wall across the path at that x (m, world), for the collision scenario.
    """
    sensor = joint_sensor()
    limits = dict(zip(sensor.names, zip(sensor.lo, sensor.hi, strict=True), strict=True))
    fs = p.joint_friction_scale
    joint_defaults = "\n".join(
        f'    <default class="{k}"><joint armature="{a}" frictionloss="{f * fs:.4f}" damping="{kv * 0.1:.4f}"/>'
        f'<position kp="{kp * p.servo_gain}" kv="{kv * p.servo_gain}" forcelimited="true" forcerange="{-t} {t}"/></default>'
        for k, (kp, kv, t, a, f) in SERVO.items()
    )
    wheels = []
    for name, ang in zip(WHEELS, WHEEL_ANGLES, strict=True):
        c, s = math.cos(ang), math.sin(ang)
        wheels.append(
            f'''    <body name="{name}" pos="{WHEEL_DISTANCE * c:.4f} {WHEEL_DISTANCE * s:.4f} {WHEEL_RADIUS}">
      <joint name="{name}" type="hinge" axis="{-c:.4f} {-s:.4f} 0" armature="{WHEEL_ARMATURE}"
             frictionloss="{p.wheel_friction:.4f}" damping="{p.wheel_damping:.4f}"/>
      <geom type="cylinder" size="{WHEEL_RADIUS} 0.02" zaxis="{c:.4f} {s:.4f} 0" mass="0.5"/>
    </body>'''
        )
    wall = ""
    if obstacle_x is not None:
        wall = (
            f'    <geom name="wall" type="box" pos="{obstacle_x + 0.05:.3f} 0 0.4" size="0.05 2 0.4" '
            'contype="0" conaffinity="1" rgba="0.6 0.3 0.3 1"/>'
        )
    cx, cy = p.com_shift
    actuators = (
        "\n".join(f'    <position name="{j}" joint="{j}" class="{servo_kind(j)}"/>' for j in sensor.names)
        + "\n"
        + "\n".join(
            f'    <velocity name="{w}" joint="{w}" kv="{WHEEL_KV}" forcelimited="true" '
            f'forcerange="{-WHEEL_TORQUE_LIMIT} {WHEEL_TORQUE_LIMIT}"/>'
            for w in WHEELS
        )
    )

    def ja(j: str) -> str:
        lo, hi = limits[j]
        return f'class="{servo_kind(j)}" range="{lo} {hi}" limited="true"'

    body = f"""
  <body name="base_frame">
    <joint name="base_x" type="slide" axis="1 0 0" damping="2"/>
    <joint name="base_y" type="slide" axis="0 1 0" damping="2"/>
    <joint name="base_yaw" type="hinge" axis="0 0 1" damping="0.5"/>
    <geom type="cylinder" size="0.05 0.01" mass="0.5"/>
{chr(10).join(wheels)}
    <body name="base">
      <joint name="base_pitch" type="hinge" axis="0 1 0" stiffness="2500" damping="120" range="-0.2 0.2" limited="true"/>
      <joint name="base_roll" type="hinge" axis="1 0 0" stiffness="2500" damping="120" range="-0.2 0.2" limited="true"/>
      <geom name="bumper" type="cylinder" pos="{cx:.4f} {cy:.4f} 0.14" size="0.24 0.13" mass="11" contype="1" conaffinity="0"/>
      <site name="imu" pos="0 0 0.12"/>
      <body name="tibia" pos="0 0 0.30">
        <joint name="KneePitch" axis="0 1 0" {ja("KneePitch")}/>
        <geom type="capsule" fromto="0 0 0 0 0 0.25" size="0.08" mass="3.5"/>
        <body name="pelvis" pos="0 0 0.27">
          <joint name="HipPitch" axis="0 1 0" {ja("HipPitch")}/>
          <geom type="sphere" size="0.06" mass="0.5"/>
          <body name="torso">
            <joint name="HipRoll" axis="1 0 0" {ja("HipRoll")}/>
            <geom type="box" pos="0 0 0.18" size="0.09 0.13 0.16" mass="5"/>
            <body name="neck" pos="0 0 0.40">
              <joint name="HeadYaw" axis="0 0 1" {ja("HeadYaw")}/>
              <geom type="cylinder" size="0.03 0.03" mass="0.3"/>
              <body name="head" pos="0 0 0.05">
                <joint name="HeadPitch" axis="0 1 0" {ja("HeadPitch")}/>
                <geom type="sphere" pos="0.02 0 0.09" size="0.1" mass="1.5"/>
              </body>
            </body>{_arm("L", 0.15, ja)}{_arm("R", -0.15, ja)}
          </body>
        </body>
      </body>
    </body>
  </body>"""
    return f"""<mujoco model="pepper_like">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{TIMESTEP}" integrator="implicitfast" gravity="0 0 -9.81"/>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.9 0.9 0.92 1"/>
{joint_defaults}
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="20 20 0.1" rgba="0.3 0.3 0.3 1"/>
{wall}
{body}
  </worldbody>
  <actuator>
{actuators}
  </actuator>
  <sensor>
    <accelerometer name="acc" site="imu"/>
    <gyro name="gyro" site="imu"/>
    <framequat name="quat" objtype="site" objname="imu"/>
  </sensor>
</mujoco>
"""
