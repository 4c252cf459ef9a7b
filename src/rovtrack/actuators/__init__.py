"""Thrusters: the configuration matrix ``B_T``, allocation, saturation, lag and thrust curves.

:mod:`.configuration` (``B_T``, ``tau_T = B_T u``, saturation), :mod:`.allocation` (the
pseudo-inverse allocators) and :mod:`.dynamics` (lag, rate limit, dead band, thrust curves)
hold the compiled laws (docs/spec.md §2.2, §8) and their shells.
"""
