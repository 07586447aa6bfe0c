/*
 * minimal_loop.c: the smallest complete control loop against ahpf.h (docs/c-abi.md shows
 * it): configure, initialise in static storage, step every period, apply a safe command on
 * any error, reset. The I/O is the application's (read_sensors, apply_torques); CI links it
 * with minimal_io_testbed.c, which reads and drives the testbed's S2 plant.
 */
#include <stdio.h>

#include "ahpf.h"

/* The application's I/O: one sample of every sensor and the reference for this period;
 * the torques to apply (N*m, arm 1 joints 1-3 then arm 2). */
int read_sensors(AhpfMeasurement *m, AhpfReference *r);
void apply_torques(const double tau[6]);

/* Periods the last good torque may be held after a rejected step, then brake. */
#define HOLD_PERIODS 3

static AhpfControllerStorage controller_mem; /* caller-owned, no heap */
static AhpfStateStorage state_mem;

static void report(const char *what, AhpfStatus s) {
  fprintf(stderr, "%s: %s (%s, %s, index %d%s%s)\n", what, ahpf_code_name(s.code),
          ahpf_arg_name(s.arg), ahpf_input_name(s.input), (int)s.index,
          s.field ? ", field " : "", s.field ? s.field : "");
}

int main(void) {
  AhpfConfigSpec spec;
  AhpfController *ctrl;
  AhpfState *state;
  AhpfCommand cmd;
  double hold[6] = {0, 0, 0, 0, 0, 0};
  int rejected = 0, k;

  /* The default law for the adaptive scheme; gains may be edited before init. */
  AhpfStatus s = ahpf_config_default(AHPF_PRESET_FULL_WRENCH, AHPF_SCHEME_AHPF, &spec);
  if (s.code == AHPF_CODE_OK)
    s = ahpf_controller_init(&controller_mem, sizeof controller_mem, &spec, &ctrl);
  if (s.code == AHPF_CODE_OK)
    s = ahpf_state_init(ctrl, &state_mem, sizeof state_mem, &state);
  if (s.code != AHPF_CODE_OK) {
    report("init", s);
    return 1;
  }

  for (k = 0; k < 2000; k++) {
    AhpfMeasurement m;
    AhpfReference r;
    if (!read_sensors(&m, &r)) break;
    s = ahpf_step(ctrl, state, &m, &r, 1e-3, &cmd, NULL);
    if (s.code == AHPF_CODE_OK) {
      int j;
      for (j = 0; j < 6; j++) hold[j] = cmd.tau[j];
      rejected = 0;
      apply_torques(cmd.tau);
    } else {
      /* Nothing changed in the state: hold the last good torque a few periods, then brake
       * (zero torque here; a gravity-only torque or disabled drives on a real robot). */
      static const double brake[6] = {0, 0, 0, 0, 0, 0};
      report("step", s);
      apply_torques(++rejected <= HOLD_PERIODS ? hold : brake);
    }
  }

  /* A new task from the initial estimates (e.g. after a re-grasp). */
  s = ahpf_state_reset(ctrl, state);
  if (s.code != AHPF_CODE_OK) {
    report("reset", s);
    return 1;
  }
  printf("minimal_loop: %d periods, last tau[0] = %.6f N*m\n", k, hold[0]);
  return 0;
}
