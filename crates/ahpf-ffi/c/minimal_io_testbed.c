/* The I/O of minimal_loop.c on the testbed's S2 plant (test-only ABI, testbed.h). */
#include "testbed.h"

int read_sensors(AhpfMeasurement *m, AhpfReference *r);
void apply_torques(const double tau[6]);

static union {
  unsigned char bytes[AHPF_TESTBED_PLANT_SIZE];
  uint64_t align;
} plant_mem;
static AhpfTestbedPlant *plant;

int read_sensors(AhpfMeasurement *m, AhpfReference *r) {
  if (plant == NULL &&
      ahpf_testbed_plant_init(plant_mem.bytes, sizeof plant_mem.bytes, &plant).code != AHPF_CODE_OK)
    return 0;
  return ahpf_testbed_sample(plant, m, r).code == AHPF_CODE_OK;
}

void apply_torques(const double tau[6]) { (void)ahpf_testbed_apply(plant, tau); }
