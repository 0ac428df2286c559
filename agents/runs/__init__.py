"""A run folder: its file names and paths (:mod:`~agents.runs.files`), its lock, its
``config.yml``, its normalisation statistics, and loading a trained agent from it as data."""
