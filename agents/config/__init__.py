"""Configuration as data: the algorithm registry, the Zoo-format hyperparameters and their
safe expression parser, the PPO-Lagrangian settings, and the YAML files (``zoo/``)."""
