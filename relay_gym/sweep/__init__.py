"""``relay-sweep``: grids of relay-train runs and their evaluations, on this machine or on Ray.

Modules: :mod:`~relay_gym.sweep.grid` (grid files), :mod:`~relay_gym.sweep.cells` (cells, their
folders and command lines), :mod:`~relay_gym.sweep.execute` (one cell's commands),
:mod:`~relay_gym.sweep.local` and :mod:`~relay_gym.sweep.ray_scheduler` (the backends),
:mod:`~relay_gym.sweep.cell_state` (how far a cell got), :mod:`~relay_gym.sweep.run` (a
sweep), :mod:`~relay_gym.sweep.report` (tables and figures; its parts ``report_cells``,
``report_groups``, ``report_markdown``, ``report_figures``, ``report_interop``),
:mod:`~relay_gym.sweep.cli` (the command).
"""
