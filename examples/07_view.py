"""A docking in 3-D: its log replayed as one self-contained HTML page, and served with a timeline.

    python examples/07_view.py          # writes docking.parquet and docking.html here
    rss-pin view docking.parquet        # then open http://127.0.0.1:8080 (Ctrl-C stops)
"""

from rss_pin.simulator.loop import dock
from rss_pin.viz import Frames, export_html, read_run

log = dock({"duration": 1.2, "contact": {"gap": 0.02}})
log.save("docking.parquet")
run = read_run("docking.parquet")
frames = Frames(run)
page = export_html(run, "docking.html")
print(f"{run.kind} run of {run.t[-1]:.2f} s, {len(frames)} frames, peak contact force {run.force.max():.0f} N")
print(f"replay page: {page} ({page.stat().st_size / 1e6:.1f} MB, no server needed)")
