"""benchmarks.reproduction.flights."""
