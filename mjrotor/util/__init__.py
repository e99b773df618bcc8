"""Utilities every layer may use: errors, constants, YAML reading, atomic files, rotations, JSON.

The lowest layer of mjrotor: nothing here imports another mjrotor package.
"""
