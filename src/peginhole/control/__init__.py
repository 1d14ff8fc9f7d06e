"""Controllers and their common action convention (docs/conventions.md)."""
