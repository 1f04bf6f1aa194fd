"""Figures: every picture the package writes (matplotlib, Agg backend, PNG).

- :mod:`.common`    the backend, new axes and :func:`~.common.save_figure`
- :mod:`.sweep`     the t-sweep bar chart (``qlattice-plan sweep --plot``)
- :mod:`.noise`     the noise-sweep figure (``qlattice-plan noise-sweep --plot``)
- :mod:`.map_plan`  a whole-map plan on its map (``qlattice-plan plan --map ... --plot``)
- :mod:`.demo`      the demo picture (``qlattice_planner_demo``), from plain arrays
- :mod:`.advantage` Grover vs classical search as problems grow (``qlattice-plan advantage``)

The figures draw finished results; nothing below this package imports it, and importing
the package itself loads no matplotlib (each figure module does, when it is imported).

May import: noise, maps, mapplan, studies
"""
