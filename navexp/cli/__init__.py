"""Hydra glue of the entry points in ``pipelines/``: schemas, pre-flight, arguments and
one-line errors (the only package that imports hydra)."""
