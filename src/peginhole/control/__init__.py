"""Controllers and their common action convention (SPEC §2)."""
