"""The model layer: the child, the device, parameter sets, URDFs, Pinocchio and D–H dynamics."""
