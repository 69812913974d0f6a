"""Flight dynamics: the aircraft, flight conditions and trim, the six-degree-of-freedom equations of
motion batched over trajectories, their sensitivities, the sensors and turbulence."""
