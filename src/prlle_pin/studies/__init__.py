"""The studies layer: the paper's reproduction and sweeps over children and assist levels."""
