"""The benchmark matrix (algorithms × tasks × seeds) run as Ray Tune trials, its ledger of
finished trials, and the leaderboard gathered from it."""
