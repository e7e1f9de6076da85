# The RSS lab: where the two platforms stand in the lab frame {L} and what each sensor carries.
# {L}: x along the slide track, pointing at the rotary platform; z up; gravity -9.81 m/s^2 along z.
# Lengths in metres, masses in kilograms, angles in degrees (keys ending in _deg). Read by
# rss_pin/simulator/lab.py, which checks every key and names the one at fault.
#
# At neutral the slide's probe tip stands at lab x = aux (0 at aux = 0) and the target's face at
# lab x = 1.80, both 3.70 m above the floor: the centres of the two carriages (3.8 m squares) are
# then 3.6 m + gap apart at first contact (carriage collisions are not modelled).
platforms:
  slide:
    base: {xyz: [-2.0, 0.0, 0.0], rpy_deg: [0.0, 0.0, 0.0]}     # the platform's {0} in {L}
    # encoder counts of each axis, aux first then legs 1..6: counts = zero_offset + counts_per_unit * position
    # (10 nm: differenced twice at 250 Hz, a coarser step would show as tens of newtons of inertia)
    counts_per_unit: [1.0e+8, 1.0e+8, 1.0e+8, 1.0e+8, 1.0e+8, 1.0e+8, 1.0e+8]     # counts per m
    zero_offset: [0, -2.0e+8, -2.0e+8, -2.0e+8, -2.0e+8, -2.0e+8, -2.0e+8]  # legs read 0 fully retracted
  rotary:
    base: {xyz: [3.4, 0.0, 0.0], rpy_deg: [0.0, 0.0, 180.0]}    # faces the slide
    counts_per_unit: [21361414.9, 1.0e+8, 1.0e+8, 1.0e+8, 1.0e+8, 1.0e+8, 1.0e+8]  # 2^27 counts per turn; per m
    zero_offset: [0, -2.0e+8, -2.0e+8, -2.0e+8, -2.0e+8, -2.0e+8, -2.0e+8]
chaser:                     # carried by the slide platform
  platform: slide
  hardware:                 # rigid bodies fixed to the force/torque sensor {S}; positions in {S}
    - {name: arm, shape: ur20}   # the UR20-like arm on its mount of rss_pin/zerog/synthetic.py (79.5 kg)
    - {name: probe, shape: rod, mass: 8.0, from: [0.30, 0.0, 0.80], to: [2.00, 0.0, 0.80], radius: 0.04}
  probe_tip: [2.00, 0.0, 0.80]      # the contact point, in {S}
  spacecraft_com: [0.0, 0.0, 0.80]  # the simulated spacecraft's centre of mass, in {S}
target:                     # carried by the rotary platform
  platform: rotary
  hardware:
    - {name: boom, shape: rod, mass: 12.0, from: [0.0, 0.0, 0.06], to: [1.575, 0.0, 0.80], radius: 0.05}
    - {name: plate, shape: box, mass: 40.0, centre: [1.5875, 0.0, 0.80], size: [0.025, 0.80, 0.80]}
  face:                     # the contact face, in {S}: a square of side 2 half_size about point
    point: [1.60, 0.0, 0.80]
    normal: [1.0, 0.0, 0.0] # outward: lab -x, towards the chaser
    half_size: 0.40
  spacecraft_com: [0.0, 0.0, 0.80]
