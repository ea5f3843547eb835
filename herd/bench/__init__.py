"""Throughput benchmarks (python -m herd.bench.env, ...): measured side by side with a baseline."""
