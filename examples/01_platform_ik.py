"""Load a platform, solve inverse and forward kinematics, and read its exact workspace.

    python examples/01_platform_ik.py
"""

import numpy as np

from rss_pin import ForwardKinematics, aux_interval, leg_lengths, load_platform

slide = load_platform("slide")
p, R = slide.pose_from_offset([0.1, 0.0, 0.05, 0.0, np.radians(10), 0.0])  # x y z [m], roll pitch yaw [rad]
legs = leg_lengths(slide, p, R)
print("leg lengths [m]:", np.round(legs, 6))
p2, R2 = ForwardKinematics(slide).solve(legs)
print(f"forward kinematics back to the pose: {np.abs(p2 - p).max():.1e} m, {np.abs(R2 - R).max():.1e}")
iv = aux_interval(slide, p, R)
print(f"x may move from {iv.lo:+.4f} m ({iv.lo_limit}) to {iv.hi:+.4f} m ({iv.hi_limit}) at this pose")
