"""Experiments: whole evaluations that train, measure and write reports and figures.

Each is a subpackage behind one ``run_*`` function that a ``phmm`` command
calls: ``paper`` (``phmm reproduce``, the paper's evaluation on the built-in
data), ``lasa`` (``phmm benchmark lasa``), ``robot`` (``phmm robot-demo``,
needs pybullet). ``training`` and ``timing`` hold what they share (one PHMM
per movement type; stage timing). Experiments use the library's public API
and ``plots``; nothing in the library imports them.
"""
