"""The benchmarks behind ``pipelines/benchmark.py``."""
