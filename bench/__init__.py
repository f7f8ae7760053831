"""Benchmarks: they report measured numbers and never assert times."""
