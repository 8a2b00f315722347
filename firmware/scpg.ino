// scpg: a spiking central pattern generator drives the servos of a legged robot; an FSR on a
// leg picks the gait, and gait changes go through SPIKE-synchronization lookup tables.
//
// Every step: show the state on the servos, read the FSR, log the step, then advance the
// network (or jump to the requested gait) for the next step. The step clock's interrupt sets
// the pace; the work of a step takes a few milliseconds of the 200-300 ms it lasts.
#include <Arduino.h>

#include "fsr.h"
#include "gait.h"
#include "robot.h"
#include "serial_log.h"
#include "servos.h"
#include "step_clock.h"
#include "trace.h"

static Gait gait;
static uint8_t terrain = TERRAIN_NONE;
static uint32_t step;

void setup() {
  log_begin();
  servos_begin();
  gait_start(gait, SCPG_START_GAIT);
  step_clock_start(gait.gait);
}

void loop() {
  const uint32_t t_us = step_clock_wait();
  trace(TRACE_STEP_BEGIN);
  const uint8_t i2c_status = servos_show(gait.net.spikes);
  trace(TRACE_SERVOS_DONE);
  const uint16_t fsr = fsr_read_mean();
  terrain = terrain_classify(fsr, terrain);
  trace(TRACE_FSR_DONE);
  log_step(step, gait, fsr, terrain, t_us);
  if (i2c_status) log_error(step, "i2c", i2c_status);
  const uint8_t overruns = step_clock_take_overruns();
  if (overruns) log_error(step, "overrun", overruns);
  trace(TRACE_LOG_DONE);
  gait_advance(gait, pgm_read_byte(&scpg_terrain_gait[terrain]));
  step_clock_set_gait(gait.gait);
  ++step;
  trace(TRACE_STEP_END);
}
