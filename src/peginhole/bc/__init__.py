"""Behavioural cloning: augmented datasets and the MLP policy (docs/method.md)."""
