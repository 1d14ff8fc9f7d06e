"""Behavioural cloning: augmented datasets and the MLP policy (SPEC §4)."""
