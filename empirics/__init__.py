"""Empirics on MuJoCo MJX: arenas, channels, the PPO trainer, experiments and analysis.

Importing this package is cheap: JAX and MuJoCo are imported by the submodules that need them.
"""
