"""Geometry and closed chains (paper Sec. I-II): the URDF/xacro description (:mod:`.urdf`), the
Pinocchio model with its loop closures (:mod:`.model`), kinematics (:mod:`.kinematics`) and the
exact workspace (:mod:`.workspace`)."""
