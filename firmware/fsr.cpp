#include "fsr.h"

#include <Arduino.h>

#include "robot.h"

uint16_t scpg_fsr_read_mean() {
  uint16_t sum = 0;
  for (uint8_t i = 0; i < SCPG_FSR_SAMPLES; ++i) sum += analogRead(A0 + SCPG_FSR_ADC_CHANNEL);
  return sum / SCPG_FSR_SAMPLES;
}

uint8_t scpg_terrain_classify(uint16_t mean, uint8_t previous, uint8_t gait) {
  const uint16_t* const boundary = scpg_terrain_boundary[gait];
  const uint16_t* const up = scpg_terrain_up[gait];
  const uint16_t* const down = scpg_terrain_down[gait];
  uint8_t terrain = 0;
  if (previous == SCPG_TERRAIN_NONE) {
    while (terrain < SCPG_TERRAINS - 1 && mean < pgm_read_word(&boundary[terrain])) ++terrain;
    return terrain;
  }
  terrain = previous;
  while (terrain > 0 && mean >= pgm_read_word(&up[terrain - 1])) --terrain;
  while (terrain < SCPG_TERRAINS - 1 && mean < pgm_read_word(&down[terrain])) ++terrain;
  return terrain;
}

uint8_t scpg_terrain_sense(uint16_t mean, uint8_t previous, scpg_spikes_t shown, uint8_t gait,
                           bool jumped) {
  static bool was_down;  // the foot was down in the previous step's pose
  static uint16_t sum;   // the current stance's counting readings
  static uint8_t count;
  const bool down = !(shown & SCPG_FSR_LIFT_NEURONS);
  uint8_t terrain = previous;
  if (previous == SCPG_TERRAIN_NONE) {
    terrain = scpg_terrain_classify(mean, previous, gait);
  } else if (was_down && down && !jumped) {
    sum += mean;
    if (++count == SCPG_STANCE_READINGS) {  // a stance this long (paused): classify, go on
      terrain = scpg_terrain_classify(sum / count, previous, gait);
      sum = count = 0;
    }
  } else {  // the stance ends: classify its readings, unless it was cut short by a jump
    if (count && !jumped) terrain = scpg_terrain_classify(sum / count, previous, gait);
    sum = count = 0;
  }
  was_down = down;
  return terrain;
}
