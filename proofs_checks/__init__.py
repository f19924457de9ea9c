"""One module per theorem (t1, t2, t3) plus the assumption registry A1-A10.

Every check returns a result object carrying its numbers and, on failure, a witness.
"""
