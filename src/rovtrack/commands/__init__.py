"""The top-level commands (``run``, ``check``, ``vehicle``, ``scenarios``, ``reproduce``) and
the options several commands share.

Each command is a thin layer over a library function (:mod:`rovtrack.runs` and friends); the
commands of a package (``mc``, ``tune``, ``plot``, ``compile``, ...) live in that package's
``commands`` module. :mod:`rovtrack.cli` gathers them all into one ``rovtrack`` app.
"""
