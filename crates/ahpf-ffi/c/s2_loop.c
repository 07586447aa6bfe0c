/*
 * s2_loop.c: the S2 closed loop written in C against ahpf.h (valid C11 and C++17).
 *
 * Every period: sample the testbed's plant, run ahpf_step (or ahpf_f32_step), apply the
 * torque. Side by side, a reference loop runs the same closed loop through the Rust API
 * (testbed.h); the two torques must be equal bit for bit at every one of the 10 000 steps.
 * On a target that counts instructions (QEMU with -icount shift=0) it also reports the
 * instructions per ahpf_step call.
 *
 * Exit status: 0 when every run matched, 1 otherwise.
 */
#include <float.h>
#include <stdint.h>
#include <string.h>

#include "ahpf.h"
#include "platform.h"
#include "testbed.h"

#define CYCLES 10000
#define DT 1e-3
#define HIST_BIN 256u
#define HIST_BINS 2048u

static AhpfControllerStorage controller_f64;
static AhpfStateStorage state_f64;
static AhpfF32ControllerStorage controller_f32;
static AhpfF32StateStorage state_f32;
static union {
  unsigned char bytes[AHPF_TESTBED_PLANT_SIZE];
  uint64_t align;
} plant_mem;
static union {
  unsigned char bytes[AHPF_TESTBED_REFERENCE_SIZE];
  uint64_t align;
} reference_mem;
static uint16_t histogram[HIST_BINS];

/* ---- Printing without stdio (the same text on every target). ----------------------------- */

static void print_u64(uint64_t v) {
  char buf[24];
  int i = 23;
  buf[i] = '\0';
  do {
    buf[--i] = (char)('0' + (int)(v % 10u));
    v /= 10u;
  } while (v != 0u && i > 0);
  platform_print(&buf[i]);
}

static void print_hex(uint64_t v) {
  static const char digits[] = "0123456789abcdef";
  char buf[19];
  int i;
  buf[0] = '0';
  buf[1] = 'x';
  for (i = 0; i < 16; i++) {
    buf[2 + i] = digits[(v >> (60 - 4 * i)) & 0xfu];
  }
  buf[18] = '\0';
  platform_print(buf);
}

static void print_status(const char *what, AhpfStatus s) {
  platform_print(what);
  platform_print(": ");
  platform_print(ahpf_code_name(s.code));
  platform_print(" (");
  platform_print(ahpf_arg_name(s.arg));
  platform_print(", ");
  platform_print(ahpf_input_name(s.input));
  if (s.field != NULL) {
    platform_print(", field ");
    platform_print(s.field);
  }
  platform_print(")\n");
}

static uint64_t bits(double x) {
  uint64_t b;
  memcpy(&b, &x, sizeof b);
  return b;
}

/* ---- Configuration: the same laws as the reference loop, built through the ABI. ----------- */

/* The spec of a reference-loop law; the paper preset's gains x10 as Gains::tuned() has them. */
static AhpfStatus spec_f64(uint32_t law, AhpfConfigSpec *spec) {
  uint32_t preset = law == AHPF_TESTBED_LAW_PAPER_TUNED ? AHPF_PRESET_PAPER : AHPF_PRESET_FULL_WRENCH;
  uint32_t scheme = law == AHPF_TESTBED_LAW_FULL_WRENCH_CHPF ? AHPF_SCHEME_CHPF : AHPF_SCHEME_AHPF;
  AhpfStatus s = ahpf_config_default(preset, scheme, spec);
  if (s.code == AHPF_CODE_OK && law == AHPF_TESTBED_LAW_PAPER_TUNED) {
    spec->gains.gamma *= 10.0;
    spec->gains.beta *= 10.0;
    spec->gains.kappa *= 10.0;
  }
  return s;
}

static AhpfStatus spec_f32(uint32_t law, AhpfF32ConfigSpec *spec) {
  uint32_t preset = law == AHPF_TESTBED_LAW_PAPER_TUNED ? AHPF_PRESET_PAPER : AHPF_PRESET_FULL_WRENCH;
  uint32_t scheme = law == AHPF_TESTBED_LAW_FULL_WRENCH_CHPF ? AHPF_SCHEME_CHPF : AHPF_SCHEME_AHPF;
  AhpfStatus s = ahpf_f32_config_default(preset, scheme, spec);
  if (s.code == AHPF_CODE_OK && law == AHPF_TESTBED_LAW_PAPER_TUNED) {
    spec->gains.gamma *= 10.0f;
    spec->gains.beta *= 10.0f;
    spec->gains.kappa *= 10.0f;
  }
  return s;
}

/* ---- f32: the plant's f64 samples rounded to the controller's scalar. --------------------- */

static void to_f32(const double *src, float *dst, int n) {
  int i;
  for (i = 0; i < n; i++) {
    dst[i] = (float)src[i];
  }
}

static void measurement_f32(const AhpfMeasurement *m, AhpfF32Measurement *out) {
  to_f32(m->q, out->q, 6);
  to_f32(m->qd, out->qd, 6);
  to_f32(m->x_e, out->x_e, 6);
  to_f32(m->xd_e, out->xd_e, 6);
  to_f32(m->x_t, out->x_t, 3);
  to_f32(m->xd_t, out->xd_t, 3);
  to_f32(m->f_e, out->f_e, 6);
  out->vision_fresh = m->vision_fresh;
}

static void reference_f32(const AhpfReference *r, AhpfF32Reference *out) {
  to_f32(r->x_td, out->x_td, 3);
  to_f32(r->xd_td, out->xd_td, 3);
  to_f32(r->xdd_td, out->xdd_td, 3);
  out->lambda_id = (float)r->lambda_id;
  out->lambda_td = (float)r->lambda_td;
  out->surface.kind = r->surface.kind;
  to_f32(r->surface.point, out->surface.point, 2);
  to_f32(r->surface.normal, out->surface.normal, 2);
  out->surface.radius = (float)r->surface.radius;
}

/* ---- One run. ------------------------------------------------------------------------------ */

typedef struct Counts {
  uint64_t total, min, max;
} Counts;

static void count(Counts *c, uint64_t n) {
  uint64_t bin = n / HIST_BIN;
  c->total += n;
  if (n < c->min) c->min = n;
  if (n > c->max) c->max = n;
  if (bin >= HIST_BINS) bin = HIST_BINS - 1u;
  if (histogram[bin] < UINT16_MAX) histogram[bin]++;
}

/* Upper edge of the bin holding the rank-th smallest count (as ahpf-testbed reports). */
static uint64_t quantile(uint64_t rank) {
  uint64_t seen = 0;
  uint32_t b;
  for (b = 0; b < HIST_BINS; b++) {
    seen += histogram[b];
    if (seen > rank) return (uint64_t)(b + 1u) * HIST_BIN;
  }
  return (uint64_t)HIST_BINS * HIST_BIN;
}

/* One 10 s run of `law` with the f64 (use_f32 = 0) or f32 controller; 0 when every torque
 * matched the Rust loop's bit for bit. With `perturb` (a control run) k_p is one ulp off
 * the Rust loop's, and the run passes only when the torques differ. */
static int run(uint32_t law, int use_f32, int perturb, const char *name) {
  AhpfTestbedPlant *plant = NULL;
  AhpfTestbedReference *ref = NULL;
  AhpfController *c64 = NULL;
  AhpfState *s64 = NULL;
  AhpfF32Controller *c32 = NULL;
  AhpfF32State *s32 = NULL;
  AhpfStatus s;
  Counts counts = {0, UINT64_MAX, 0};
  uint64_t mismatches = 0, first_mismatch = 0;
  int k, j;

  memset(histogram, 0, sizeof histogram);
  s = ahpf_testbed_plant_init(plant_mem.bytes, sizeof plant_mem.bytes, &plant);
  if (s.code != AHPF_CODE_OK) { print_status("plant", s); return 1; }
  s = ahpf_testbed_reference_init(reference_mem.bytes, sizeof reference_mem.bytes, law,
                                  use_f32 ? 1u : 0u, &ref);
  if (s.code != AHPF_CODE_OK) { print_status("reference loop", s); return 1; }
  if (use_f32) {
    AhpfF32ConfigSpec spec;
    s = spec_f32(law, &spec);
    if (s.code == AHPF_CODE_OK) s = ahpf_f32_controller_init(&controller_f32, sizeof controller_f32, &spec, &c32);
    if (s.code == AHPF_CODE_OK) s = ahpf_f32_state_init(c32, &state_f32, sizeof state_f32, &s32);
  } else {
    AhpfConfigSpec spec;
    s = spec_f64(law, &spec);
    if (perturb) spec.gains.k_p *= 1.0 + DBL_EPSILON;
    if (s.code == AHPF_CODE_OK) s = ahpf_controller_init(&controller_f64, sizeof controller_f64, &spec, &c64);
    if (s.code == AHPF_CODE_OK) s = ahpf_state_init(c64, &state_f64, sizeof state_f64, &s64);
  }
  if (s.code != AHPF_CODE_OK) { print_status("controller", s); return 1; }

  for (k = 0; k < CYCLES; k++) {
    AhpfMeasurement m;
    AhpfReference r;
    double tau[6], tau_rust[6];
    uint64_t before, after;
    s = ahpf_testbed_sample(plant, &m, &r);
    if (s.code != AHPF_CODE_OK) { print_status("sample", s); return 1; }
    if (use_f32) {
      AhpfF32Measurement m32;
      AhpfF32Reference r32;
      AhpfF32Command cmd;
      measurement_f32(&m, &m32);
      reference_f32(&r, &r32);
      before = platform_instructions();
      s = ahpf_f32_step(c32, s32, &m32, &r32, (float)DT, &cmd, NULL);
      after = platform_instructions();
      for (j = 0; j < 6; j++) tau[j] = (double)cmd.tau[j];
    } else {
      AhpfCommand cmd;
      before = platform_instructions();
      s = ahpf_step(c64, s64, &m, &r, DT, &cmd, NULL);
      after = platform_instructions();
      for (j = 0; j < 6; j++) tau[j] = cmd.tau[j];
    }
    if (s.code != AHPF_CODE_OK) { print_status("step", s); return 1; }
    count(&counts, after - before);
    s = ahpf_testbed_reference_step(ref, tau_rust);
    if (s.code != AHPF_CODE_OK) { print_status("reference step", s); return 1; }
    for (j = 0; j < 6; j++) {
      if (bits(tau[j]) != bits(tau_rust[j])) {
        if (mismatches == 0) {
          first_mismatch = (uint64_t)k;
          platform_print(name);
          platform_print(": first difference at step ");
          print_u64((uint64_t)k);
          platform_print(", joint ");
          print_u64((uint64_t)j);
          platform_print(": C ");
          print_hex(bits(tau[j]));
          platform_print(" Rust ");
          print_hex(bits(tau_rust[j]));
          platform_print("\n");
        }
        mismatches++;
      }
    }
    s = ahpf_testbed_apply(plant, tau);
    if (s.code != AHPF_CODE_OK) { print_status("plant step", s); return 1; }
  }

  platform_print(name);
  platform_print(": ");
  print_u64(CYCLES);
  platform_print(" steps, torques ");
  if (mismatches == 0) {
    platform_print("equal to the Rust loop's bit for bit");
  } else {
    platform_print("DIFFER from the Rust loop's (");
    print_u64(mismatches);
    platform_print(" values, first at step ");
    print_u64(first_mismatch);
    platform_print(")");
  }
  platform_print("; contact force at the end (mN) ");
  print_u64((uint64_t)(ahpf_testbed_contact_force(plant) * 1000.0 + 0.5));
  platform_print("\n");
  if (platform_counts_instructions()) {
    platform_print(name);
    platform_print(": RESULT instr_mean=");
    print_u64(counts.total / CYCLES);
    platform_print(" instr_median=");
    print_u64(quantile(CYCLES / 2));
    platform_print(" instr_p99=");
    print_u64(quantile(CYCLES * 99 / 100));
    platform_print(" instr_min=");
    print_u64(counts.min);
    platform_print(" instr_max=");
    print_u64(counts.max);
    platform_print(" (per ahpf_step call, the call included)\n");
  }
  if (perturb) {
    platform_print(name);
    platform_print(mismatches != 0 ? ": differs, as it must\n" : ": did NOT differ\n");
    return mismatches != 0 ? 0 : 1;
  }
  return mismatches == 0 ? 0 : 1;
}

#if defined(S2_MCU_F64)
/* On a Cortex-M: the law firmware/ and mcu/ run, one scalar per build. */
#define S2_RUNS X(AHPF_TESTBED_LAW_PAPER_TUNED, 0, 0, "C loop [f64]")
#elif defined(S2_MCU_F32)
#define S2_RUNS X(AHPF_TESTBED_LAW_PAPER_TUNED, 1, 0, "C loop [f32]")
#else
/* Every law with both scalars. */
#define S2_RUNS \
  X(AHPF_TESTBED_LAW_PAPER_TUNED, 0, 0, "paper+tuned AHPF f64") \
  X(AHPF_TESTBED_LAW_PAPER_TUNED, 1, 0, "paper+tuned AHPF f32") \
  X(AHPF_TESTBED_LAW_FULL_WRENCH_AHPF, 0, 0, "full-wrench AHPF f64") \
  X(AHPF_TESTBED_LAW_FULL_WRENCH_AHPF, 1, 0, "full-wrench AHPF f32") \
  X(AHPF_TESTBED_LAW_FULL_WRENCH_CHPF, 0, 0, "full-wrench CHPF f64") \
  X(AHPF_TESTBED_LAW_PAPER_TUNED, 0, 1, "control: paper+tuned f64 with k_p one ulp off")
#endif

int main(void) {
  int failed = 0;
#define X(law, f32, perturb, name) failed |= run(law, f32, perturb, name);
  S2_RUNS
#undef X
  platform_print(failed ? "s2_loop: FAILED\n" : "s2_loop: OK\n");
  return failed;
}
