"""The force/torque sensor (paper Sec. III): compensation of the mounted hardware (:mod:`.payload`),
motion estimates from pose logs (:mod:`.estimation`), identification of the hardware's mass
properties and the sensor's biases (:mod:`.identification`), and synthetic logs (:mod:`.synthetic`)."""
