"""The simulation layer: gait, control, actuators, plants, the passive and active scenarios."""
