"""The leaderboard: what to score (``config``), the flights (``flights``), their numbers
(``scoring``, ``oracle_scores``, ``seed_stats``), the driver (``runner``) and the outputs
(``report``)."""
