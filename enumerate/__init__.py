"""Named finite families and the exhaustive sweeps over them.

Never ``import enumerate`` bare in a module that also uses the builtin: write
``from enumerate import families``.
"""
