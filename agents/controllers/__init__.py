"""Controllers with SB3's ``predict``: the baselines the benchmark scores against, and
:class:`~agents.controllers.custom.FunctionAgent` for a controller written as a function."""
