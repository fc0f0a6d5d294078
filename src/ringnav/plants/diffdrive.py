"""Physical parameters of the paper's differential-drive robot and its MJCF model.

Section 6 gives the Qrobot's wheelbase (0.20 m), wheel radius (0.066 m) and
chassis (0.23 x 0.12 x 0.15 m). It gives no masses, motors or friction; the
defaults below are our choices for a robot of that size carrying a Jetson Nano,
an ESP32, two geared DC motors and a battery, and are documented in
``docs/ROBOT-INTERFACE.md``:

* chassis 1.4 kg (box, uniform), wheels 0.06 kg each, ball caster 0.02 kg;
* wheel speed limit 15 rad/s (143 rpm, 0.99 m/s at the rim), torque limit
  0.6 N m per wheel, velocity-servo gain 0.3 N m/(rad/s);
* rubber-on-floor sliding friction 0.9 with MuJoCo's elliptic friction cone
  (the default pyramidal cone is anisotropic: a robot driving straight drifted
  in heading depending on its direction), 1 cm wide tyres (wider cylinders
  scrub when turning); the caster is frictionless.

:func:`mjcf` turns the parameters into a MuJoCo model string. The wheels are
hinge joints driven by MuJoCo ``velocity`` actuators (a proportional speed
servo, the ESP32's wheel-speed loop) whose ``ctrlrange`` is the speed limit
and whose ``forcerange`` is the torque limit; the wheels touch the floor
through friction only, so they slip when the servo asks for more force than
friction gives.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ringnav.core.errors import ConfigError, require_fields, require_positive
from ringnav.plants.robot import DriveGeometry

#: Mass of the front anti-tip skid, kg.
SKID_MASS = 0.001


@dataclass(frozen=True, slots=True, kw_only=True)
class DiffDriveParams:
    """The simulated robot's physical parameters (SI units).

    Parameters
    ----------
    geometry : DriveGeometry
        Wheel separation and radius, m.
    chassis_size : (float, float, float)
        Length, width, height of the chassis box, m.
    chassis_mass, wheel_mass, caster_mass : float
        kg (> 0).
    wheel_width : float
        m (> 0).
    caster_radius : float
        Ball caster radius, m (> 0); it sits under the rear of the chassis.
    max_wheel_speed : float
        Actuator speed limit (MuJoCo ``ctrlrange``), rad/s (> 0).
    max_wheel_torque : float
        Actuator torque limit (MuJoCo ``forcerange``), N m (> 0).
    servo_gain : float
        Velocity-servo gain ``kv``, N m per rad/s (> 0).
    wheel_damping : float
        Viscous friction of the wheel bearings and gearbox, N m s/rad (>= 0).
    friction : float
        Wheel/floor sliding friction coefficient (> 0).
    timestep : float
        Physics step, s (in [1e-4, 5e-3]).
    """

    geometry: DriveGeometry = field(default_factory=DriveGeometry)
    chassis_size: tuple[float, float, float] = (0.23, 0.12, 0.15)
    chassis_mass: float = 1.4
    wheel_mass: float = 0.06
    caster_mass: float = 0.02
    wheel_width: float = 0.01
    caster_radius: float = 0.02
    max_wheel_speed: float = 15.0
    max_wheel_torque: float = 0.6
    servo_gain: float = 0.3
    wheel_damping: float = 0.002
    friction: float = 0.9
    timestep: float = 1e-3

    def __post_init__(self) -> None:
        for i, name in enumerate(("length", "width", "height")):
            require_positive(f"chassis_{name}", self.chassis_size[i])
        require_fields(
            self,
            positive=(
                *("chassis_mass", "wheel_mass", "caster_mass", "wheel_width", "caster_radius"),
                *("max_wheel_speed", "max_wheel_torque", "servo_gain", "friction", "timestep"),
            ),
            nonnegative=("wheel_damping",),
        )
        if not 1e-4 <= self.timestep <= 5e-3:
            raise ConfigError("timestep", f"must be in [0.0001, 0.005] s, got {self.timestep!r}")
        if self.caster_radius >= self.geometry.wheel_radius:
            raise ConfigError(
                "caster_radius",
                f"must be smaller than the wheel radius {self.geometry.wheel_radius}, "
                f"got {self.caster_radius!r}",
            )

    @property
    def mass(self) -> float:
        """Total mass, kg (the front skid adds 1 g)."""
        return self.chassis_mass + 2 * self.wheel_mass + self.caster_mass + SKID_MASS


def mjcf(p: DiffDriveParams) -> str:
    """The MuJoCo model (MJCF XML) of the robot on a flat floor.

    The robot's frame ``base_link`` sits on the floor under the wheel axle
    midpoint, x forward, z up (REP-103). The chassis centre is 3 cm behind the
    axle and the ball caster under its rear end, so about three quarters of the
    weight rests on the driven wheels; a frictionless skid 5 mm above the floor
    under the front catches the robot when hard braking pitches it forward
    (without it, an abrupt reversal from 0.66 m/s tipped the replica over).
    With the axle near the front and most of the weight on the frictionless
    caster, the replica spun out in the exp7 transient: the wheels had too
    little grip. Sensors: wheel joint positions and velocities, a gyro and an
    accelerometer at the axle midpoint; the runtime's
    sensor models add quantization, noise and bias to these.
    """
    r = p.geometry.wheel_radius
    half_track = 0.5 * p.geometry.wheel_separation
    length, width, height = p.chassis_size
    # Chassis bottom clears the floor by the caster's diameter; the axle is at z = r.
    bottom = 2.0 * p.caster_radius
    cz = bottom + 0.5 * height - r  # chassis centre relative to the axle
    cx = -0.03  # chassis centre 3 cm behind the axle
    caster_x = cx - 0.5 * length + p.caster_radius + 0.01
    caster_z = p.caster_radius - r
    # Anti-tip skid under the front: 5 mm above the floor, touches only when the
    # robot pitches forward (hard braking would otherwise tip it over the axle).
    skid_r = 0.01
    skid_x = cx + 0.5 * length - skid_r - 0.005
    skid_z = skid_r + 0.005 - r
    return f"""<mujoco model="qrobot">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{p.timestep!r}" integrator="implicitfast" cone="elliptic"/>
  <default>
    <geom condim="3" friction="{p.friction!r} 0.005 0.0001"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 0.05" friction="1 0.005 0.0001"/>
    <body name="base_link" pos="0 0 {r!r}">
      <freejoint name="root"/>
      <site name="imu" pos="0 0 0"/>
      <geom name="chassis" type="box" size="{0.5 * length!r} {0.5 * width!r} {0.5 * height!r}"
            pos="{cx!r} 0 {cz!r}" mass="{p.chassis_mass!r}" contype="0" conaffinity="0"/>
      <geom name="caster" type="sphere" size="{p.caster_radius!r}" pos="{caster_x!r} 0 {caster_z!r}"
            mass="{p.caster_mass!r}" condim="1" priority="1" friction="0 0 0"/>
      <geom name="skid" type="sphere" size="{skid_r!r}" pos="{skid_x!r} 0 {skid_z!r}"
            mass="{SKID_MASS!r}" condim="1" priority="1" friction="0 0 0"/>
      <body name="left_wheel" pos="0 {half_track!r} 0">
        <joint name="left" type="hinge" axis="0 1 0" damping="{p.wheel_damping!r}"/>
        <geom name="left_tyre" type="cylinder" size="{r!r} {0.5 * p.wheel_width!r}"
              zaxis="0 1 0" mass="{p.wheel_mass!r}" priority="1"/>
      </body>
      <body name="right_wheel" pos="0 {-half_track!r} 0">
        <joint name="right" type="hinge" axis="0 1 0" damping="{p.wheel_damping!r}"/>
        <geom name="right_tyre" type="cylinder" size="{r!r} {0.5 * p.wheel_width!r}"
              zaxis="0 1 0" mass="{p.wheel_mass!r}" priority="1"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <velocity name="left_motor" joint="left" kv="{p.servo_gain!r}"
              ctrlrange="{-p.max_wheel_speed!r} {p.max_wheel_speed!r}"
              forcerange="{-p.max_wheel_torque!r} {p.max_wheel_torque!r}"/>
    <velocity name="right_motor" joint="right" kv="{p.servo_gain!r}"
              ctrlrange="{-p.max_wheel_speed!r} {p.max_wheel_speed!r}"
              forcerange="{-p.max_wheel_torque!r} {p.max_wheel_torque!r}"/>
  </actuator>
  <sensor>
    <jointpos name="left_angle" joint="left"/>
    <jointpos name="right_angle" joint="right"/>
    <gyro name="gyro" site="imu"/>
    <accelerometer name="accel" site="imu"/>
  </sensor>
</mujoco>
"""
