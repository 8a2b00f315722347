"""Proof that a description is safe to build: the fixed-point model the firmware implements
equals the exact model on every gait and after every transition, and every transition lands in
its target gait's orbit. `scpg check` prints this; rendering refuses a description that fails.
"""

from __future__ import annotations

from dataclasses import dataclass

from . import hardware
from .network import exact_step, fixed_step, potential_bounds, run, start_state, steady_orbit, to_fixed
from .robot import Robot, RobotError
from .transitions import transition_tables

PERIODS = 64  # how long each gait and each transition is followed


@dataclass(frozen=True)
class GaitProof:
    name: str
    period: int
    settled_at: int  # first step of the periodic orbit
    steps: int


@dataclass(frozen=True)
class TransitionProof:
    source: str
    phase: int
    target: str
    selected: int
    steps: int


@dataclass(frozen=True)
class Proof:
    robot: Robot
    gaits: tuple[GaitProof, ...]
    transitions: tuple[TransitionProof, ...]


def _same(robot: Robot, start_exact, steps: int, what: str, phase0: int, gait) -> None:
    """Run both models from one state; the fixed-point one must be the exact one times 2^F and
    the spikes must follow the gait's raster from ``phase0``."""
    net = robot.network
    exact = run(net, start_exact, steps, exact_step)
    fixed = run(net, to_fixed(net, start_exact), steps, fixed_step)
    for k, (e, f) in enumerate(zip(exact, fixed)):
        if to_fixed(net, e) != f:
            neuron = next(i for i in range(net.size)
                          if (e.spikes[i], e.potentials[i] * (1 << net.frac_bits)) !=
                          (f.spikes[i], f.potentials[i]))
            raise RobotError("network.frac_bits", f"{what}, step {k}: neuron {net.labels[neuron]} "
                             f"has V = {e.potentials[neuron]} exactly but "
                             f"{f.potentials[neuron]}/2^{net.frac_bits} in fixed point")
        if e.spikes != gait.raster[(phase0 + k) % gait.period]:
            raise RobotError(f"gaits.{gait.name}", f"{what}, step {k}: the spikes leave the raster")


def prove(robot: Robot, periods: int = PERIODS) -> Proof:
    net = robot.network
    gaits = []
    for gait in robot.gaits:
        _, settled = steady_orbit(net, gait)
        steps = settled + periods * gait.period
        _same(robot, start_state(net, gait), steps, f"gait {gait.name} from V = 0", 0, gait)
        gaits.append(GaitProof(gait.name, gait.period, settled, steps))
    transitions = []
    for table in transition_tables(robot).values():
        target = robot.gait(table.target)
        orbit = steady_orbit(net, target)[0]
        for phase, selected in enumerate(table.selected):
            steps = periods * target.period
            _same(robot, orbit[selected], steps,
                  f"transition {table.source}@{phase} -> {table.target}@{selected}", selected, target)
            transitions.append(TransitionProof(table.source, phase, table.target, selected, steps))
    # the hardware derivations refuse what the firmware could not do
    hardware.terrain_ladder(robot)
    hardware.servo_ticks(robot)
    for gait in robot.gaits:
        hardware.step_period(robot, gait.name)
    return Proof(robot, tuple(gaits), tuple(transitions))


def report(proof: Proof, source: str) -> str:
    robot, net = proof.robot, proof.robot.network
    bounds = potential_bounds(net)
    synapses = sum(1 for row in net.weights for w in row if w)
    lines = [
        f"{source}: robot {robot.name!r}, description hash {robot.digest}",
        f"network: {net.size} neurons, {synapses} synapses, theta {net.theta}, "
        f"gamma 1/{2 ** net.gamma_shift} (>> {net.gamma_shift}), int16 potentials x 2^-{net.frac_bits} "
        f"within {min(b[0] for b in bounds)}..{max(b[1] for b in bounds)}",
    ]
    for g in proof.gaits:
        lines.append(f"gait {g.name}: period {g.period}, generated from V = 0, potentials periodic "
                     f"from step {g.settled_at}; fixed point == exact for {g.steps} steps")
    per_pair = {}
    for t in proof.transitions:
        per_pair.setdefault(f"{t.source}->{t.target}", []).append(t.selected)
    if proof.transitions:
        lines.append(f"transitions: {len(proof.transitions)}, each lands in its target's orbit; "
                     f"fixed point == exact for at least {min(t.steps for t in proof.transitions)} "
                     "steps after each")
    for key, selected in per_pair.items():
        lines.append(f"  {key}: selected {' '.join(map(str, selected))}")
    ladder = hardware.terrain_ladder(robot)
    names = [t.name for t in robot.terrains]
    lines.append("terrain boundaries (mean ADC): " + ", ".join(
        f"{a}|{b} at {x} (+-{robot.fsr.hysteresis_counts})"
        for a, b, x in zip(names, names[1:], ladder.boundary)))
    lines.append("OK")
    return "\n".join(lines)
