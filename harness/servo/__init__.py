"""The servo loop around the plant: controllers, torque-distribution laws, encoders, references, loop, design, drives."""
