"""Benchmarks: ``python -m bench`` runs every ``bench/bench_*.py`` with its defaults."""
