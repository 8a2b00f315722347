// The FSR on a leg: a step's mean reading and the terrain it means.
#pragma once

#include <stdint.h>

#include "robot.h"

// The mean (floor) of SCPG_FSR_SAMPLES ADC readings.
uint16_t scpg_fsr_read_mean();

// The terrain for a mean reading on the ladder of `gait`. With a previous terrain the reading
// must cross a boundary by the hysteresis band; with SCPG_TERRAIN_NONE (the first step) it is
// classified plainly.
uint8_t scpg_terrain_classify(uint16_t mean, uint8_t previous, uint8_t gait);

// The terrain after a step's reading, taken just after the servo writes of the step that shows
// `shown`: the servos still hold the previous step's pose. The reading counts only when the FSR's
// foot is down (SCPG_FSR_LIFT_NEURONS rest) in that pose and in `shown`, and both poses are of
// `gait` (not when the step `jumped` from another gait: the foot's load share is the gait's).
// When the stance ends (a reading that does not count), the mean of its counting readings is
// classified on the ladder of `gait` (the first readings of a stance read low, as the foot
// takes its load); a stance cut short by a jump is dropped, and one of SCPG_STANCE_READINGS
// (paused) is classified and begun anew. The first reading after reset (SCPG_TERRAIN_NONE) is
// classified at once.
uint8_t scpg_terrain_sense(uint16_t mean, uint8_t previous, scpg_spikes_t shown, uint8_t gait,
                           bool jumped);
