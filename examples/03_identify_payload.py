"""Identify the mounted hardware and the sensor's biases from a sensor log, then compensate it.

    python examples/03_identify_payload.py
"""

import warnings

import numpy as np

from rss_pin import compensate_log, identify_log, load_platform
from rss_pin.zerog.synthetic import dynamic_program, make_log, ur20_payload

slide = load_platform("slide")
truth = ur20_payload(slide)  # the paper's 79.5 kg UR20 and mount
log = make_log(slide, truth, dynamic_program(slide), seed=1)  # 60 s at 250 Hz
with warnings.catch_warnings():
    warnings.simplefilter("error")  # the dynamic program identifies all 16 unknowns: no warning expected
    res = identify_log(log, slide.sensor_placement, "consistent")
print(f"mass {res.payload.mass:.3f} kg (true {truth.mass:.3f}), "
      f"centre of mass off by {1e3 * np.linalg.norm(res.payload.com - truth.com):.3f} mm")
F_ext = compensate_log(log, res.payload, slide.sensor_placement, res.force_bias, res.torque_bias)
err = F_ext - log.truth["F_ext"]
print(f"external force error {np.sqrt((err[:, :3] ** 2).mean()):.2f} N rms "
      f"(uncompensated: {np.sqrt(((log.wrench - log.truth['F_ext'])[:, :3] ** 2).mean()):.0f} N)")
