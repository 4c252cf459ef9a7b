"""The water around the vehicle: currents, navigation sensors, thruster faults, disturbances.

Each module holds the compiled laws of one effect (called by both engines through
:mod:`rovtrack.sim.step`) and the small Python shells that pack their parameters:

- :mod:`.disturbance`: the TMS cable, sinusoids and constants, body frame (docs/spec.md §3);
- :mod:`.currents`: constant or Gauss-Markov water velocity, inertial frame;
- :mod:`.sensors`: noise, bias, rate and delay of each measured channel;
- :mod:`.faults`: dead, stuck or weak thrusters from a time on.
"""
