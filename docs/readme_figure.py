"""Draw the README's picture: one docking's contact force and energy, with and without compensation.

    .venv/bin/python docs/readme_figure.py     # writes docs/_static/docking.png
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from rss_pin.simulator.loop import dock  # noqa: E402

OUT = Path(__file__).resolve().parent / "_static" / "docking.png"


def main() -> None:
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.2))
    for method, style in (("model", "-"), ("none", "--")):
        log = dock({"compensation": method, "delay": 0.008, "duration": 3.0, "contact": {"gap": 0.02}})
        t, f = log.column("t"), log.column("contact_force")
        on = f > 0
        w = slice(max(0, on.argmax() - 15), len(on) - on[::-1].argmax() + 25)
        e = log.summary["restitution"]
        ax[0].plot(t[w], f[w], style, label=f"{method}: e = {e:.3f}")
        ax[1].plot(t, log.column("energy"), style, label=method)
    ideal = log.summary["restitution_ideal"]
    ax[0].set(xlabel="t [s]", ylabel="contact force [N]", title=f"8 ms delay, ideal e = {ideal:.3f}")
    ax[1].set(xlabel="t [s]", ylabel="kinetic energy [J]", title="the spacecraft's energy")
    ax[0].legend()
    ax[1].legend()
    fig.tight_layout()
    OUT.parent.mkdir(exist_ok=True)
    fig.savefig(OUT, dpi=110)


if __name__ == "__main__":
    main()
