"""A log exactly as the firmware writes it, from the golden model: for tests and benchmarks."""

from __future__ import annotations

from fractions import Fraction

from scpg.codegen import __version__
from scpg.codegen.controller import Controller
from scpg.codegen.robot import Robot

from .logformat import PROTOCOL, device_line


def golden_lines(robot: Robot, readings, start_us: int = 0):
    """The header, then one step record per mean FSR reading, with ideal timestamps."""
    yield device_line(f"H,{PROTOCOL},{__version__},{robot.digest}")
    model, now = Controller(robot), Fraction(start_us)
    for reading in readings:
        e = model.emitted()
        terrain = model.sense(reading)
        spikes = "".join(map(str, e.spikes))
        yield device_line(f"S,{e.step},{e.gait},{e.phase},{spikes},{reading},{terrain},"
                          f"{int(e.transition)},{int(now) % 2**32}")
        gait = robot.gaits[e.gait]
        now += Fraction(gait.cycle_us, gait.period)
        model.advance()


def golden_log(robot: Robot, readings, start_us: int = 0) -> bytes:
    return "".join(golden_lines(robot, readings, start_us)).encode("ascii")
