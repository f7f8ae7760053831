"""Built-in scenario files (``*.toml``), shipped as package data; see :func:`pipeline.config.scenario.builtin_names`."""
