# How faithful the simulator is in a lab that is not what its compensation assumes: every delay
# compensation method over contact law x transport delay x servo lag x servo bandwidth x offset
# (make demo runs it: report/fidelity/, methods.md its table). The loop is told none of the lab's
# truths: it measures the delay and the servo, and learns the law.
#   rss-pin sweep examples/fidelity.yaml --out fidelity.parquet --figures fidelity
job: dock
base: {duration: 1.2, contact: {gap: 0.02, stiffness: 1.0e+6, damping: 3000.0}}
grid:
  compensation: [model, damping, passivity, none]
  contact.law: [linear, hunt-crossley]
  delay: [0.004, 0.010]
  servo_lag: [0.0, 0.005]
  servo_bandwidth: [null, 15.0]
  contact.offset: [[0.0, 0.0], [0.15, 0.1]]
