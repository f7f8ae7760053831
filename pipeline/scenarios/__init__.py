"""Built-in scenario files (``*.toml``), shipped as package data; see :func:`pipeline.scenario.builtin_names`."""
