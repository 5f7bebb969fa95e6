"""Configuration, formulas, run directories, field output and checkpoints."""
