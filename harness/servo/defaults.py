"""The servo defaults the experiments, the matrix, the sweeps and the tuning share: one definition each."""
from __future__ import annotations

#: Loops: "semi" (motor encoder) and "full" (table encoder).
LOOPS = ("semi", "full")
#: Controller of each loop when none is named: the industrial servo (a CNC cascade at 125 us) in both.
DEFAULT_CONTROLLER = {"semi": "industrial", "full": "industrial"}
#: The 1 kHz baselines of each loop (release 0.2's defaults): a position PID semi-closed, the P-PI
#: cascade fully closed.
BASELINE_CONTROLLER = {"semi": "pid", "full": "cascade"}
#: Every controller: the industrial servo and the two 1 kHz baselines.
CONTROLLERS = ("industrial", "pid", "cascade")
#: Sample time [s] of the baselines (and their communication step): 1 kHz.
CONTROL_STEP = 1e-3
#: Servo clock [s] of the industrial servo (SINAMICS S120's speed-controller clock) and its
#: communication step; servo clocks per 1 ms IPO period.
SERVO_CLOCK = 125e-6
IPO_CYCLES = 8
#: Design margins, kept by the co-simulation refinement: phase margin [deg] and gain margin [dB].
PM_MIN, GM_MIN = 45.0, 6.0
#: Internal RK4 step of the plant for the experiments [s]: h omega_max ~ 0.6 for the stiffest (pinion
#: and worm) modes, inside RK4's stability limit 2.8; 32 steps per millisecond instead of 93.  It divides
#: every allowed servo clock (62.5 us ... 500 us) and the 1 ms baselines' step.
EXPERIMENT_STEP = 31.25e-6
#: Top speed of the drive motors [rad/s]: 3000 rpm, the rated speed of the AC servo motors a worm-driven
#: rotary table of this size uses; the table's top speed is this over the drive's total ratio.
MOTOR_TOP_SPEED = 3000.0 * 2.0 * 3.141592653589793 / 60.0
#: Largest reference amplitude [rad]: half a revolution either way of the start, one turn of travel.
MAX_AMPLITUDE = 3.141592653589793


def control_step(controller: str) -> float:
    """Communication step [s] of a controller: the servo clock of the industrial servo, else 1 ms."""
    return SERVO_CLOCK if controller == "industrial" else CONTROL_STEP


def default_controller(loop: str, controller: str | None = None) -> str:
    """``controller`` if given, else the loop's :data:`DEFAULT_CONTROLLER`."""
    if controller:
        return controller
    if loop not in DEFAULT_CONTROLLER:
        raise ValueError(f"loop must be one of {', '.join(LOOPS)}, not {loop!r}")
    return DEFAULT_CONTROLLER[loop]


#: Quadrant-error compensation commissioning (``tune --qec``): the grid of injections into the speed set
#: point [rad/s at the table] (0: none) and of decay times [s]; the commissioning sine (amplitude [rad],
#: frequency [Hz]) and the frequencies [Hz] the result is scored at.
QEC_AMPLITUDES = (0.0, 5e-4, 1e-3, 2e-3, 4e-3, 8e-3)
QEC_TIMES = (0.002, 0.005, 0.01, 0.02)
QEC_COMMISSION_AMPLITUDE = 0.5 * 3.141592653589793 / 180.0
QEC_COMMISSION_FREQUENCY = 0.5
QEC_SCORE_FREQUENCIES = (0.25, 1.0, 2.0)
