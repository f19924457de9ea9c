"""Exact theory on finite two-agent Dec-POMDPs with a rate-limited broadcast channel.

Pure numpy / scipy / cvxpy code; nothing here imports JAX.
"""
