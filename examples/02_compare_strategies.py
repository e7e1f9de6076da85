"""Compare two allocation strategies on the paper's constant-velocity test (Figs. 4 and 8).

    python examples/02_compare_strategies.py
"""

from rss_pin import load_platform, run

slide = load_platform("slide")
for strategy in ("equal", "workspace"):
    log = run(slide, "const-velocity", strategy, dt=4e-3, check_fk=False)
    m = log.metrics
    print(f"{strategy:>10}: reach {m['reach']:.3f} m, {100 * m['reach_fraction']:.1f} % of the combined reach")
