"""The servo defaults the experiments, the matrix, the sweeps and the tuning share: one definition each."""
from __future__ import annotations

#: Loops: "semi" (motor encoder) and "full" (table encoder).
LOOPS = ("semi", "full")
#: Controller of each loop when none is named: a position PID semi-closed, the P-PI cascade fully closed.
DEFAULT_CONTROLLER = {"semi": "pid", "full": "cascade"}
#: Controller (and communication) sample time [s]: 1 kHz.
CONTROL_STEP = 1e-3
#: Design margins, kept by the co-simulation refinement: phase margin [deg] and gain margin [dB].
PM_MIN, GM_MIN = 45.0, 6.0
#: Internal RK4 step of the plant for the experiments [s]: h omega_max ~ 0.75 for the stiffest (pinion
#: and worm) modes, inside RK4's stability limit 2.8; 25 steps per millisecond instead of 93.
EXPERIMENT_STEP = 4e-5
#: Top speed of the drive motors [rad/s]: 3000 rpm, the rated speed of the AC servo motors a worm-driven
#: rotary table of this size uses; the table's top speed is this over the drive's total ratio.
MOTOR_TOP_SPEED = 3000.0 * 2.0 * 3.141592653589793 / 60.0
#: Largest reference amplitude [rad]: half a revolution either way of the start, one turn of travel.
MAX_AMPLITUDE = 3.141592653589793


def default_controller(loop: str, controller: str | None = None) -> str:
    """``controller`` if given, else the loop's :data:`DEFAULT_CONTROLLER`."""
    if controller:
        return controller
    if loop not in DEFAULT_CONTROLLER:
        raise ValueError(f"loop must be one of {', '.join(LOOPS)}, not {loop!r}")
    return DEFAULT_CONTROLLER[loop]
