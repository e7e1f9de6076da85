# The docking loop's stability map (make demo runs it: report/sweep/): restitution error against
# the continuous ideal over transport delay x contact stiffness, for no compensation, the default
# model-based one and time-domain passivity.  rss-pin sweep examples/sweep_stability.yaml --out r.parquet
job: dock
base: {duration: 1.2, contact: {gap: 0.02}}
grid:
  compensation: [none, model, passivity]
  delay: [0.0, 0.004, 0.008]
  contact.stiffness: {logspace: [5, 6, 2]}
