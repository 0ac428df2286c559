"""Scoring any controller against the analytical optimum: rollouts, the benchmark suite, the
policy map and its acceptance, the statistics, the report and its figures."""
