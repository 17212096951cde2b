/* PIL firmware: legsim_ctrl_step over recorded inputs, read and written by semihosting (files in
   QEMU's working folder). inputs.bin: legsim_inputs_t records; outputs.bin: one uint32 pair
   (sizeof inputs, sizeof outputs), then one legsim_outputs_t per input record. */
#include <stdint.h>
#include <stdio.h>
#include "legsim_ctrl.h"

static legsim_state_t state;
static legsim_inputs_t inputs;
static legsim_outputs_t outputs;

int main(void)
{
    FILE *in = fopen("inputs.bin", "rb");
    FILE *out = fopen("outputs.bin", "wb");
    const uint32_t sizes[2] = {(uint32_t)sizeof(legsim_inputs_t), (uint32_t)sizeof(legsim_outputs_t)};
    uint32_t steps = 0u;
    if ((in == NULL) || (out == NULL)) {
        return 2;
    }
    (void)fwrite(sizes, sizeof sizes, 1u, out);
    legsim_ctrl_init(&state);
    while (fread(&inputs, sizeof inputs, 1u, in) == 1u) {
        legsim_ctrl_step(&state, &inputs, &outputs);
        (void)fwrite(&outputs, sizeof outputs, 1u, out);
        ++steps;
    }
    (void)fclose(in);
    (void)fclose(out);
    printf("legsim PIL: %lu steps\n", (unsigned long)steps);
    return 0;
}
