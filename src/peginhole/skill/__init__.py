"""The skill model: ProMP + time stages per representation, and the knowledge action."""
