// The gait controller: which gait and phase the robot is in, and the jump between gaits.
#pragma once

#include "robot.h"

struct Gait {
  uint8_t gait;
  uint8_t phase;
  bool transition;  // this state was reached through the lookup table
  NetworkState net;
};

// A gait's initial spike vector with V = 0, phase 0.
void gait_start(Gait &g, uint8_t gait);

// The next step: a network update, or, when another gait is requested, that gait's periodic
// state at the phase the lookup table selects for the current phase.
void gait_advance(Gait &g, uint8_t requested);
