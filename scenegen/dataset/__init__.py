"""Datasets of many sequences, pure Python: the plan (TOML), its task list, splits, variants, the manifest."""
