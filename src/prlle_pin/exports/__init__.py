"""Exports of the models to other tools: MuJoCo MJCF, OpenSim .osim, biorbd .bioMod, URDF files."""
