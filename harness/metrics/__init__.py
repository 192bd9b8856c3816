"""Metrics as pure functions on arrays: ISO 230-2 and tracking (reversal, step, limit cycle)."""
