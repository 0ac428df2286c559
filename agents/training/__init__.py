"""Training any registered algorithm into a locked run folder, with checkpoints that resume
bit for bit, the held-out evaluation, and each algorithm's training hooks."""
