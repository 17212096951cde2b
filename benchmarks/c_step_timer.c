/* Host timing of an exported controller (benchmarks/bench_c_export.py): legsim_ctrl_step over
   256 prepared input structs (a 2.5 Hz trot-like reference about the standing pose and a measurement
   lagging it by 10 ms), fastest of 5 repeats of STEPS steps; prints ns per step and a checksum. */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "legsim_ctrl.h"

#define RECORDS 256
#define REPEATS 5

static legsim_inputs_t inputs[RECORDS];
static legsim_state_t state;
static legsim_outputs_t outputs;

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int main(int argc, char **argv)
{
    const long steps = (argc > 1) ? atol(argv[1]) : 200000L;
    const double stance[3] = {0.0, 0.7, -1.4};
    double best = 1e300, checksum = 0.0;
    int k, j, r;
    for (k = 0; k < RECORDS; ++k) {
        const double t = 0.001 * k;
        for (j = 0; j < LEGSIM_N_JOINTS; ++j) {
            const double phase = 0.5 * j, w = 2.0 * 3.141592653589793 * 2.5;
            inputs[k].q_ref[j] = (legsim_real_t)(stance[j % 3] + 0.2 * sin(w * t + phase));
            inputs[k].qd_ref[j] = (legsim_real_t)(0.2 * w * cos(w * t + phase));
            inputs[k].qdd_ref[j] = (legsim_real_t)(-0.2 * w * w * sin(w * t + phase));
            inputs[k].q[j] = (legsim_real_t)(stance[j % 3] + 0.2 * sin(w * (t - 0.01) + phase));
            inputs[k].qd[j] = (legsim_real_t)(0.2 * w * cos(w * (t - 0.01) + phase));
            inputs[k].tau_ff[j] = (legsim_real_t)0.5;
#ifdef LEGSIM_WITH_MASS
            {
                int i;
                for (i = 0; i < LEGSIM_N_JOINTS; ++i) {
                    inputs[k].mass[j][i] = (legsim_real_t)((i == j) ? 0.02 : 0.001);
                }
            }
#endif
        }
    }
    for (r = 0; r < REPEATS; ++r) {
        long s;
        double start;
        legsim_ctrl_init(&state);
        start = now_s();
        for (s = 0; s < steps; ++s) {
            legsim_ctrl_step(&state, &inputs[s % RECORDS], &outputs);
            checksum += (double)outputs.torque[s % LEGSIM_N_JOINTS];
        }
        if (now_s() - start < best) {
            best = now_s() - start;
        }
    }
    printf("%.1f ns/step tripped=%d checksum=%.6g\n", 1e9 * best / (double)steps, (int)outputs.tripped, checksum);
    return 0;
}
