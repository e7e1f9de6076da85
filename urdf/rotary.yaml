# Geometry of the RSS rotary platform: a 6-UPS motion-simulator hexapod on a yaw turntable.
# Lengths in metres, masses in kilograms, angles in degrees (keys ending in _deg); the xacro
# macro converts to radians. The hexapod numbers are a plausible large motion-simulator design
# chosen so that the exact workspace at neutral orientation contains the paper's reduced volume
# +-[0.45, 0.45, 0.30] m and every roll, pitch, yaw combination in {-30, -15, 0, 15, 30} deg (the
# paper's identification program) is reachable at the neutral position
# (tests/test_workspace.py holds both).
name: rotary
aux:
  type: revolute           # the turntable turns the carriage about world z
  axis: [0, 0, 1]
  lower_deg: -360.0        # two full turns end to end
  upper_deg: 360.0
  velocity_deg: 30.0       # deg/s
  effort: 20000.0          # N m
carriage:
  height: 0.40             # base-joint plane above the world origin
  mass: 1500.0
  size: [3.8, 3.8, 0.35]
hexapod:
  base_radius: 1.60
  base_half_angle_deg: 10.0
  top_radius: 0.90
  top_half_angle_deg: 10.0
  neutral_height: 2.40     # top-anchor plane above the base-joint plane at neutral
  leg_length_min: 2.00     # universal centre to spherical centre, fully retracted
  leg_length_max: 3.45     # fully extended: stroke 1.45 m, and 2.00 >= 1.45 + 0.25 (buildable)
  leg_velocity: 0.8        # m/s
  leg_effort: 30000.0      # N
  universal_cone_deg: 35.0 # largest angle of the leg from its neutral direction at the base
  spherical_cone_deg: 70.0 # ... and at the top plate, measured in the plate frame
  yaw_limit_deg: 45.0      # plate yaw from neutral: stands in for leg-leg interference (not modelled)
                           # and keeps clear of this hexapod's singularity at 90 deg of yaw
  cylinder: {mass: 48.0, radius: 0.09}
  rod: {mass: 22.0, radius: 0.05}
plate:
  mass: 480.0
  size: [2.30, 2.30, 0.16]
sensor:                    # force/torque sensor frame {S} in {P}
  xyz: [0.0, 0.0, 0.10]
  rpy_deg: [0.0, 0.0, 0.0]
  mass: 6.0
mount:                     # payload mount flange in {S}
  xyz: [0.0, 0.0, 0.06]
  rpy_deg: [0.0, 0.0, 0.0]
