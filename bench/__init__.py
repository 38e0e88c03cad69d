"""Benchmarks, run by hand: `python -m bench.<name>`. Each prints its figures."""
