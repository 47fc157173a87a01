/* pipe_isph from C: configure, simulate, read outputs and particles, save and restore.
 *
 *   cc -Iinclude examples/c/simulate.c -Ltarget/release -lpipe_isph -Wl,-rpath,target/release -lm
 *
 * Run by `cargo xtask test`; exits nonzero when the library misbehaves.
 */
#include "pipe_isph.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int failures = 0;

#define EXPECT(cond, ...)                                                                  \
    do {                                                                                   \
        if (!(cond)) {                                                                     \
            fprintf(stderr, "simulate.c:%d: FAILED %s: ", __LINE__, #cond);                \
            fprintf(stderr, __VA_ARGS__);                                                  \
            fprintf(stderr, "\n");                                                         \
            failures++;                                                                    \
        }                                                                                  \
    } while (0)

static void print_outputs(const PipeIsphOutputs *o) {
    printf("t = %.3f s  front_position = %.4f m  froude_number = %.4f  outflow_rate = %.4e m3/s  "
           "liquid_volume = %.4e m3  particles = %llu\n",
           o->time, o->front_position, o->froude_number, o->outflow_rate, o->liquid_volume,
           (unsigned long long)o->particles);
}

int main(void) {
    printf("pipe_isph %s\n", pipe_isph_version());

    PipeIsphConfig *cfg = pipe_isph_config_new();
    EXPECT(cfg != NULL, "no config");

    /* invalid values are refused with a message, and leave the config unchanged */
    EXPECT(pipe_isph_config_set(cfg, "tube_length", -1.0) == PIPE_ISPH_STATUS_INVALID_CONFIG, "negative length accepted");
    printf("refused as expected: %s\n", pipe_isph_config_last_error(cfg));
    EXPECT(strlen(pipe_isph_config_last_error(cfg)) > 0, "no message");
    EXPECT(pipe_isph_config_set(cfg, "tube_height", NAN) != PIPE_ISPH_STATUS_OK, "NaN accepted");
    EXPECT(pipe_isph_config_set(cfg, "particles_per_height", 10.5) != PIPE_ISPH_STATUS_OK, "fractional count accepted");
    EXPECT(pipe_isph_config_set(cfg, "no_such_parameter", 1.0) == PIPE_ISPH_STATUS_INVALID_ARGUMENT, "unknown name accepted");
    EXPECT(pipe_isph_config_set(NULL, "tube_length", 1.0) == PIPE_ISPH_STATUS_INVALID_ARGUMENT, "NULL config accepted");

    /* a cross-field violation is refused when the simulation is made */
    EXPECT(pipe_isph_config_set(cfg, "tube_length", 0.06) == PIPE_ISPH_STATUS_OK, "%s", pipe_isph_config_last_error(cfg));
    PipeIsph *bad = pipe_isph_new(cfg);
    EXPECT(bad == NULL, "tube shorter than 2 d accepted");
    printf("refused as expected: %s\n", pipe_isph_config_last_error(cfg));

    /* a coarse, short horizontal tube, L = 10 d */
    EXPECT(pipe_isph_config_set(cfg, "tube_length", 0.5) == PIPE_ISPH_STATUS_OK, "%s", pipe_isph_config_last_error(cfg));
    EXPECT(pipe_isph_config_set(cfg, "tube_height", 0.05) == PIPE_ISPH_STATUS_OK, "%s", pipe_isph_config_last_error(cfg));
    EXPECT(pipe_isph_config_set(cfg, "particles_per_height", 10) == PIPE_ISPH_STATUS_OK, "%s", pipe_isph_config_last_error(cfg));
    EXPECT(pipe_isph_config_set(cfg, "tube_width", 0.1) == PIPE_ISPH_STATUS_OK, "%s", pipe_isph_config_last_error(cfg));
    double value = 0.0;
    EXPECT(pipe_isph_config_get(cfg, "tube_width", &value) == PIPE_ISPH_STATUS_OK && value == 0.1, "get gave %g", value);

    PipeIsph *sim = pipe_isph_new(cfg);
    EXPECT(sim != NULL, "%s", pipe_isph_config_last_error(cfg));
    pipe_isph_config_free(cfg);
    if (sim == NULL) return 1;

    PipeIsphOutputs o;
    for (int k = 1; k <= 4; k++) {
        EXPECT(pipe_isph_advance_to(sim, 0.05 * k) == PIPE_ISPH_STATUS_OK, "%s", pipe_isph_last_error(sim));
        EXPECT(pipe_isph_outputs(sim, &o) == PIPE_ISPH_STATUS_OK, "%s", pipe_isph_last_error(sim));
        EXPECT(o.time == 0.05 * k, "advance_to landed on %.17g", o.time);
        print_outputs(&o);
    }
    EXPECT(pipe_isph_advance_to(sim, INFINITY) == PIPE_ISPH_STATUS_INVALID_ARGUMENT, "infinite time accepted");
    printf("refused as expected: %s\n", pipe_isph_last_error(sim));

    /* particles for visualisation */
    size_t n = pipe_isph_particle_count(sim);
    double *x = malloc((n + 1) * sizeof *x), *y = malloc((n + 1) * sizeof *y), *p = malloc((n + 1) * sizeof *p);
    unsigned char *fs = malloc(n + 1);
    size_t copied = 0;
    EXPECT(pipe_isph_particles(sim, x, y, NULL, NULL, p, fs, n, &copied) == PIPE_ISPH_STATUS_OK, "%s", pipe_isph_last_error(sim));
    EXPECT(copied == n, "copied %zu of %zu", copied, n);
    size_t surface = 0;
    for (size_t i = 0; i < n; i++) surface += fs[i];
    printf("%zu particles, %zu on the free surface\n", n, surface);
    free(x); free(y); free(p); free(fs);

    /* save, step, restore, step again: the same outputs, bit for bit */
    size_t size = 0;
    EXPECT(pipe_isph_save_state(sim, NULL, 0, &size) == PIPE_ISPH_STATUS_OK && size > 0, "%s", pipe_isph_last_error(sim));
    unsigned char *state = malloc(size);
    EXPECT(pipe_isph_save_state(sim, state, size, &size) == PIPE_ISPH_STATUS_OK, "%s", pipe_isph_last_error(sim));
    PipeIsphOutputs first, second;
    EXPECT(pipe_isph_advance_to(sim, 0.3) == PIPE_ISPH_STATUS_OK, "%s", pipe_isph_last_error(sim));
    pipe_isph_outputs(sim, &first);
    EXPECT(pipe_isph_restore_state(sim, state, size) == PIPE_ISPH_STATUS_OK, "%s", pipe_isph_last_error(sim));
    EXPECT(pipe_isph_advance_to(sim, 0.3) == PIPE_ISPH_STATUS_OK, "%s", pipe_isph_last_error(sim));
    pipe_isph_outputs(sim, &second);
    EXPECT(memcmp(&first, &second, sizeof first) == 0, "restored run differs");
    print_outputs(&second);

    /* foreign bytes are refused */
    unsigned char junk[64];
    memset(junk, 0x5a, sizeof junk);
    EXPECT(pipe_isph_restore_state(sim, junk, sizeof junk) == PIPE_ISPH_STATUS_BAD_STATE, "junk state accepted");
    printf("refused as expected: %s\n", pipe_isph_last_error(sim));
    free(state);

    /* closing the valve */
    EXPECT(pipe_isph_set_valve_opening(sim, 0.0) == PIPE_ISPH_STATUS_OK, "%s", pipe_isph_last_error(sim));
    EXPECT(pipe_isph_set_valve_opening(sim, 2.0) == PIPE_ISPH_STATUS_INVALID_CONFIG, "opening 2 accepted");

    pipe_isph_free(sim);
    pipe_isph_free(NULL);
    if (failures) {
        fprintf(stderr, "simulate.c: %d failures\n", failures);
        return 1;
    }
    printf("simulate.c: all checks passed\n");
    return 0;
}
