"""benchmarks.leaderboard.runner."""
