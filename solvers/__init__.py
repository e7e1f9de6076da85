"""Allocation strategies (installed as ``rss_pin.solvers``): the split of each commanded
payload twist between the aux axis and the hexapod. Filled by the allocation issue."""
