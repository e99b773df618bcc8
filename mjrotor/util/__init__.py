"""Utilities (the lowest layer): errors, constants, YAML reading, atomic files, rotations."""
