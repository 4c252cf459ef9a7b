"""Thrusters: the configuration matrix ``B_T``, allocation, saturation, lag and thrust curves.

:mod:`.thrusters` holds the compiled laws (docs/spec.md §2.2, §8) and their shells.
"""
