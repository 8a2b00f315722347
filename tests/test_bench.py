"""The performance targets, in simulated CPU cycles (deterministic, unlike wall time)."""

from __future__ import annotations

import pytest

from builds import ELF, HARNESS, ROOT, built
from scpg.host.bench import firmware_figures, sizes

BENCH_ELF = ROOT / "build" / "bench" / "bench.elf"


@pytest.fixture(scope="module")
def figures(tmp_path_factory, robot):
    return firmware_figures(robot, tmp_path_factory.mktemp("bench"), built(ELF), built(HARNESS),
                            built(BENCH_ELF)) | sizes(ELF)


def test_network_update_meets_the_cycle_target(figures):
    assert figures["snn_update_samples"] > 300  # across every gait of the scenario
    assert figures["snn_update_cycles"] <= 600
    assert figures["bench_elf_update_cycles"] <= 600  # the same code in the benchmark firmware


def test_speedup_over_the_papers_float_algorithm(figures):
    assert figures["baseline_samples"] == 600
    assert figures["speedup"] >= 50


def test_state_and_memory_budgets(figures):
    assert figures["state_bytes"] <= 32
    assert figures["flash_bytes"] <= 12 * 1024 and figures["sram_bytes"] <= 768


def test_a_step_is_mostly_fsr_sampling_and_servo_writes(figures):
    parts = figures["step_parts_cycles"]
    assert parts["fsr"] > 10 * 1600  # ten ADC conversions at 13 ADC clocks x 128
    assert parts["servos"] > 0 and parts["log"] > 0
    assert sum(parts.values()) <= figures["step_cycles"] * 1.2
