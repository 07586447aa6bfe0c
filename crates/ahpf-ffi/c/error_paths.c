/*
 * error_paths.c: bad input through the ABI from C (valid C11 and C++17). Every call must
 * return its named status with the offending argument and field, and write nothing: no
 * storage, no output, no state (the state's bytes are compared, and a twin state that
 * never saw the bad inputs must give the same next torque bit for bit).
 *
 * Exit status: 0 when every check passed.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "ahpf.h"
#include "testbed.h"

static int failures;

#define CHECK(cond)                                                     \
  do {                                                                  \
    if (!(cond)) {                                                      \
      fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); \
      failures++;                                                       \
    }                                                                   \
  } while (0)

static void expect(AhpfStatus s, AhpfCode code, AhpfArg arg, const char *what) {
  if (s.code != code || s.arg != arg) {
    fprintf(stderr, "%s: got %s/%s, expected %s/%s\n", what, ahpf_code_name(s.code),
            ahpf_arg_name(s.arg), ahpf_code_name(code), ahpf_arg_name(arg));
    failures++;
  }
}

static AhpfControllerStorage ctrl_mem;
static AhpfStateStorage state_mem, twin_mem, snapshot;
static AhpfF32ControllerStorage ctrl32_mem;
static AhpfF32StateStorage state32_mem;
static uint64_t scratch[AHPF_STATE_SIZE / 8 + 1];
static union {
  unsigned char bytes[AHPF_TESTBED_PLANT_SIZE];
  uint64_t align;
} plant_mem;

static void config_errors(void) {
  AhpfConfigSpec spec;
  AhpfStatus s = ahpf_config_default(7, AHPF_SCHEME_AHPF, &spec);
  expect(s, AHPF_CODE_INVALID_ENUM, AHPF_ARG_SPEC, "unknown preset");
  CHECK(s.field != NULL && strcmp(s.field, "preset") == 0);
  expect(ahpf_config_default(AHPF_PRESET_PAPER, AHPF_SCHEME_AHPF, NULL), AHPF_CODE_NULL_POINTER,
         AHPF_ARG_OUT, "NULL out");
  expect(ahpf_config_default(AHPF_PRESET_PAPER, AHPF_SCHEME_AHPF, &spec), AHPF_CODE_OK,
         AHPF_ARG_NONE, "paper");
  spec.gains.k_p = NAN;
  s = ahpf_config_validate(&spec);
  expect(s, AHPF_CODE_CONFIG_NON_FINITE, AHPF_ARG_SPEC, "NaN k_p");
  CHECK(s.field != NULL && strcmp(s.field, "k_p") == 0);
  spec.gains.k_p = 20.0;
  spec.gains.sigma = -1.0;
  s = ahpf_config_validate(&spec);
  expect(s, AHPF_CODE_CONFIG_NEGATIVE, AHPF_ARG_SPEC, "negative sigma");
  CHECK(s.field != NULL && strcmp(s.field, "sigma") == 0);
  CHECK(strcmp(ahpf_code_name(9999), "AHPF_CODE_UNKNOWN") == 0);
  CHECK(strcmp(ahpf_code_name(AHPF_CODE_NON_FINITE), "AHPF_CODE_NON_FINITE") == 0);
}

static void storage_errors(const AhpfConfigSpec *spec) {
  AhpfController *ctrl = NULL;
  unsigned char *odd = (unsigned char *)scratch + 4;
  memset(scratch, 0, sizeof scratch);
  expect(ahpf_controller_init(NULL, AHPF_CONTROLLER_SIZE, spec, &ctrl), AHPF_CODE_NULL_POINTER,
         AHPF_ARG_STORAGE, "NULL storage");
  expect(ahpf_controller_init(odd, AHPF_CONTROLLER_SIZE, spec, &ctrl), AHPF_CODE_MISALIGNED,
         AHPF_ARG_STORAGE, "misaligned storage");
  expect(ahpf_controller_init(scratch, 64, spec, &ctrl), AHPF_CODE_STORAGE_TOO_SMALL,
         AHPF_ARG_STORAGE, "small storage");
  expect(ahpf_controller_init(scratch, sizeof scratch, NULL, &ctrl), AHPF_CODE_NULL_POINTER,
         AHPF_ARG_SPEC, "NULL spec");
  expect(ahpf_controller_init(scratch, sizeof scratch, spec, NULL), AHPF_CODE_NULL_POINTER,
         AHPF_ARG_OUT, "NULL out");
  CHECK(ctrl == NULL);
  {
    size_t i;
    for (i = 0; i < sizeof scratch / sizeof scratch[0]; i++) CHECK(scratch[i] == 0);
  }
  /* Never-initialised storage is no controller. */
  {
    AhpfState *st = NULL;
    expect(ahpf_state_init((const AhpfController *)(void *)scratch, &state_mem, sizeof state_mem, &st),
           AHPF_CODE_NOT_INITIALISED, AHPF_ARG_CONTROLLER, "uninitialised controller");
  }
}

static uint64_t bits(double x) {
  uint64_t b;
  memcpy(&b, &x, sizeof b);
  return b;
}

static void step_errors(const AhpfConfigSpec *spec) {
  AhpfController *ctrl;
  AhpfState *state, *twin;
  AhpfTestbedPlant *plant;
  AhpfMeasurement m, bad;
  AhpfReference r, badr;
  AhpfCommand cmd, sentinel, twin_cmd;
  AhpfStatus s;
  int j;

  expect(ahpf_controller_init(&ctrl_mem, sizeof ctrl_mem, spec, &ctrl), AHPF_CODE_OK, AHPF_ARG_NONE, "init");
  expect(ahpf_state_init(ctrl, &state_mem, sizeof state_mem, &state), AHPF_CODE_OK, AHPF_ARG_NONE, "state");
  expect(ahpf_state_init(ctrl, &twin_mem, sizeof twin_mem, &twin), AHPF_CODE_OK, AHPF_ARG_NONE, "twin");
  expect(ahpf_testbed_plant_init(plant_mem.bytes, sizeof plant_mem.bytes, &plant), AHPF_CODE_OK,
         AHPF_ARG_NONE, "plant");
  /* One good step on both. */
  expect(ahpf_testbed_sample(plant, &m, &r), AHPF_CODE_OK, AHPF_ARG_NONE, "sample");
  expect(ahpf_step(ctrl, state, &m, &r, 1e-3, &cmd, NULL), AHPF_CODE_OK, AHPF_ARG_NONE, "step");
  expect(ahpf_step(ctrl, twin, &m, &r, 1e-3, &twin_cmd, NULL), AHPF_CODE_OK, AHPF_ARG_NONE, "twin step");
  expect(ahpf_testbed_apply(plant, cmd.tau), AHPF_CODE_OK, AHPF_ARG_NONE, "apply");
  expect(ahpf_testbed_sample(plant, &m, &r), AHPF_CODE_OK, AHPF_ARG_NONE, "sample");

  memcpy(&snapshot, &state_mem, sizeof snapshot);
  memset(&sentinel, 0x5a, sizeof sentinel);
  cmd = sentinel;

  bad = m;
  bad.q[2] = NAN;
  s = ahpf_step(ctrl, state, &bad, &r, 1e-3, &cmd, NULL);
  expect(s, AHPF_CODE_NON_FINITE, AHPF_ARG_MEASUREMENT, "NaN q[2]");
  CHECK(s.input == AHPF_INPUT_JOINT_ANGLES);
  bad = m;
  bad.f_e[4] = INFINITY;
  s = ahpf_step(ctrl, state, &bad, &r, 1e-3, &cmd, NULL);
  expect(s, AHPF_CODE_NON_FINITE, AHPF_ARG_MEASUREMENT, "inf f_e[4]");
  CHECK(s.input == AHPF_INPUT_WRIST_WRENCH && s.index == 1);
  bad = m;
  bad.vision_fresh = 2;
  expect(ahpf_step(ctrl, state, &bad, &r, 1e-3, &cmd, NULL), AHPF_CODE_INVALID_FLAG,
         AHPF_ARG_MEASUREMENT, "vision_fresh 2");
  badr = r;
  badr.surface.kind = 42;
  expect(ahpf_step(ctrl, state, &m, &badr, 1e-3, &cmd, NULL), AHPF_CODE_INVALID_ENUM,
         AHPF_ARG_REFERENCE, "surface kind 42");
  expect(ahpf_step(ctrl, state, &m, &r, 0.0, &cmd, NULL), AHPF_CODE_INVALID_TIME_STEP, AHPF_ARG_DT, "dt 0");
  expect(ahpf_step(ctrl, state, &m, &r, NAN, &cmd, NULL), AHPF_CODE_NON_FINITE, AHPF_ARG_DT, "dt NaN");
  expect(ahpf_step(ctrl, state, NULL, &r, 1e-3, &cmd, NULL), AHPF_CODE_NULL_POINTER,
         AHPF_ARG_MEASUREMENT, "NULL m");
  expect(ahpf_step(ctrl, state, &m, &r, 1e-3, NULL, NULL), AHPF_CODE_NULL_POINTER, AHPF_ARG_COMMAND,
         "NULL cmd");
  expect(ahpf_step(ctrl, (AhpfState *)(void *)((unsigned char *)state + 4), &m, &r, 1e-3, &cmd, NULL),
         AHPF_CODE_MISALIGNED, AHPF_ARG_STATE, "misaligned state");
  expect(ahpf_step(ctrl, (AhpfState *)(void *)ctrl, &m, &r, 1e-3, &cmd, NULL),
         AHPF_CODE_NOT_INITIALISED, AHPF_ARG_STATE, "controller as state");
  /* An f32 state is no f64 state. */
  {
    AhpfF32ConfigSpec spec32;
    AhpfF32Controller *c32;
    AhpfF32State *s32;
    expect(ahpf_f32_config_default(AHPF_PRESET_FULL_WRENCH, AHPF_SCHEME_AHPF, &spec32), AHPF_CODE_OK,
           AHPF_ARG_NONE, "f32 spec");
    expect(ahpf_f32_controller_init(&ctrl32_mem, sizeof ctrl32_mem, &spec32, &c32), AHPF_CODE_OK,
           AHPF_ARG_NONE, "f32 init");
    expect(ahpf_f32_state_init(c32, &state32_mem, sizeof state32_mem, &s32), AHPF_CODE_OK,
           AHPF_ARG_NONE, "f32 state");
    expect(ahpf_step(ctrl, (AhpfState *)(void *)s32, &m, &r, 1e-3, &cmd, NULL),
           AHPF_CODE_NOT_INITIALISED, AHPF_ARG_STATE, "f32 state to f64 step");
  }

  {
    const double bad_start[3] = {0.0, NAN, 0.0};
    expect(ahpf_tare_begin(ctrl, state, bad_start), AHPF_CODE_NON_FINITE, AHPF_ARG_START,
           "NaN tare start");
    expect(ahpf_tare_begin(NULL, state, NULL), AHPF_CODE_NULL_POINTER, AHPF_ARG_CONTROLLER,
           "tare without controller");
  }

  CHECK(memcmp(&cmd, &sentinel, sizeof cmd) == 0);
  CHECK(memcmp(&snapshot, &state_mem, sizeof snapshot) == 0);
  /* The next good step: the same torque as the twin that saw none of the above. */
  expect(ahpf_step(ctrl, state, &m, &r, 1e-3, &cmd, NULL), AHPF_CODE_OK, AHPF_ARG_NONE, "step after");
  expect(ahpf_step(ctrl, twin, &m, &r, 1e-3, &twin_cmd, NULL), AHPF_CODE_OK, AHPF_ARG_NONE, "twin after");
  for (j = 0; j < 6; j++) CHECK(bits(cmd.tau[j]) == bits(twin_cmd.tau[j]));
  {
    uint64_t n = 0;
    expect(ahpf_state_steps(state, &n), AHPF_CODE_OK, AHPF_ARG_NONE, "steps");
    CHECK(n == 2);
    expect(ahpf_state_reset(ctrl, state), AHPF_CODE_OK, AHPF_ARG_NONE, "reset");
    expect(ahpf_state_steps(state, &n), AHPF_CODE_OK, AHPF_ARG_NONE, "steps after reset");
    CHECK(n == 0);
  }
  /* The tare: begun, reported by the diagnostics, ended. */
  {
    AhpfDiagnostics d;
    expect(ahpf_tare_begin(ctrl, state, NULL), AHPF_CODE_OK, AHPF_ARG_NONE, "tare begin");
    expect(ahpf_step(ctrl, state, &m, &r, 1e-3, &cmd, &d), AHPF_CODE_OK, AHPF_ARG_NONE, "tare step");
    CHECK(d.tare_active && d.tare_remaining_s > 0.0);
    expect(ahpf_tare_end(ctrl, state), AHPF_CODE_OK, AHPF_ARG_NONE, "tare end");
    expect(ahpf_step(ctrl, state, &m, &r, 1e-3, &cmd, &d), AHPF_CODE_OK, AHPF_ARG_NONE, "after tare");
    CHECK(!d.tare_active);
  }
}

int main(void) {
  AhpfConfigSpec spec;
  config_errors();
  expect(ahpf_config_default(AHPF_PRESET_FULL_WRENCH, AHPF_SCHEME_AHPF, &spec), AHPF_CODE_OK,
         AHPF_ARG_NONE, "full-wrench");
  storage_errors(&spec);
  step_errors(&spec);
  printf("error_paths: %s (%d failed)\n", failures ? "FAILED" : "OK", failures);
  return failures ? 1 : 0;
}
