"""Reliability: the soak run (``puppet soak``) and fault injection (a lossy transport link).

See docs/reliability.md for what each test does and its latest figures.
"""
