"""Thin I/O wrappers, one module per DVC stage of ``dvc.yaml``."""
