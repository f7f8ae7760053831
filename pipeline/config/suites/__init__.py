"""Batch suites shipped with the package (TOML files)."""
