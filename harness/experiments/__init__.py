"""Experiments that return data: positioning (lost motion, ISO 230-2), tracking, preload, demo, comparison matrix."""
