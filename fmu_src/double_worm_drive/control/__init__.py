"""The industrial servo axis as a readable specification: filters, feed-forward and the CNC cascade.

Standard library only, like the plant model, so that it runs inside an FMU and
is the text the compiled twin follows line for line:

* :mod:`.filters`: discrete filters (Tustin with prewarping) stepped on floats;
* :mod:`.feedforward`: the drive's inverse model, motor torques for a table
  speed and acceleration, with the worm efficiencies by power-flow direction;
* :mod:`.industrial`: the servo itself (interpolator, fine interpolation,
  position and speed loops, relative-angle loop of the double drive, per-motor
  limits, quadrant-error and backlash compensation, current-loop lag);
* :mod:`.schema`: the settings' units and meanings, one definition each.

The controller FMU's parameter values become a stepped axis (baselines or the industrial
servo) in :mod:`double_worm_drive.controller_axis`, one layer above, beside the FMU's interface.
"""
