/*
 * testbed.h: the test-only ABI of libahpf_ffi built with the cargo feature `testbed`
 * (src/testbed.rs): the testbed's S2 plant, for a control loop written in C, and a reference
 * loop that runs the same closed loop through the Rust API. Not part of ahpf.h.
 */
#ifndef AHPF_TESTBED_H
#define AHPF_TESTBED_H

#include "ahpf.h"

#define AHPF_TESTBED_PLANT_SIZE 4096
#define AHPF_TESTBED_REFERENCE_SIZE 20480

/* The reference loop's laws. */
#define AHPF_TESTBED_LAW_PAPER_TUNED 0      /* paper preset, AHPF, gamma/beta/kappa x10 */
#define AHPF_TESTBED_LAW_FULL_WRENCH_AHPF 1 /* the default law */
#define AHPF_TESTBED_LAW_FULL_WRENCH_CHPF 2

typedef struct AhpfTestbedPlant AhpfTestbedPlant;
typedef struct AhpfTestbedReference AhpfTestbedReference;

#ifdef __cplusplus
extern "C" {
#endif

AhpfStatus ahpf_testbed_plant_init(void *storage, size_t storage_size, AhpfTestbedPlant **out);
/* The plant's measurement now and the S2 reference at the plant's time. */
AhpfStatus ahpf_testbed_sample(const AhpfTestbedPlant *plant, AhpfMeasurement *m, AhpfReference *r);
/* Applies tau (N*m, ordered as q) for one 1 ms period. */
AhpfStatus ahpf_testbed_apply(AhpfTestbedPlant *plant, const double *tau);
/* The true contact force on the tip, N. */
double ahpf_testbed_contact_force(const AhpfTestbedPlant *plant);

AhpfStatus ahpf_testbed_reference_init(void *storage, size_t storage_size, uint32_t law,
                                       uint32_t use_f32, AhpfTestbedReference **out);
/* One period of the Rust loop; the torque it applied. */
AhpfStatus ahpf_testbed_reference_step(AhpfTestbedReference *reference, double *tau);

#ifdef __cplusplus
}
#endif

#endif
