"""One platform's loop (paper Sec. II): the spacecraft's zero-g dynamics (:mod:`.spacecraft`), the
allocation tick (:mod:`.controller`, over the strategies of :mod:`rss_pin.solvers`), the paper's
test motions (:mod:`.scenarios`), closed-loop runs (:mod:`.sim`) and their comparison
(:mod:`.compare`)."""
