/*
 * step_driver.c -- the rig's standard sweeps through an FMU binary's FMI 2.0 functions, for counting
 * the instructions of the model's step (valgrind --tool=callgrind --toggle-collect=fmi2DoStep) and for
 * printing the outputs of two builds side by side.
 *
 *   step_driver BINARY RESOURCE_URI TEST [REPEATS [PRINT_EVERY]]
 * TEST: bounce (table z 0 -> +50 mm -> -50 mm -> 0), roll (table roll to +-3 deg) or steer (handwheel to
 * +-180 deg), each over 45 s at 100 Hz after the set-up of kcengine's standard schedules (one step
 * released, coord_system_set, then the table held in position). REPEATS instances run one after the
 * other. PRINT_EVERY > 0 prints every Real output of every PRINT_EVERY-th step ("vr value", %.17g).
 * Ends with "steps N iterations I us_per_step T": the summed solver.iterations, and the best over the
 * repeats of the mean wall time of fmi2DoStep (CLOCK_MONOTONIC around the calls alone). Exits non-zero when
 * a call fails.
 */
#define _POSIX_C_SOURCE 199309L
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi2FunctionTypes.h"
#include "kc_variables.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    (void)env; (void)name; (void)category;
    if (status >= fmi2Warning) fprintf(stderr, "step_driver: FMU says (status %d): %s\n", (int)status, message);
}

/* The sweep's input at time t after the set-up: 0 -> +a over a quarter period, to -a over a half, to 0. */
static double triangle(double t, double a, double period)
{
    double u = t / period;
    if (u <= 0.25) return 4.0 * a * u;
    if (u <= 0.75) return a - 4.0 * a * (u - 0.25);
    return -a + 4.0 * a * (u - 0.75);
}

#define LOAD(type, name) type *name = (type *)dlsym(lib, #name)

int main(int argc, char **argv)
{
    if (argc < 4 || argc > 6) {
        fprintf(stderr, "usage: %s BINARY RESOURCE_URI bounce|roll|steer [REPEATS [PRINT_EVERY]]\n", argv[0]);
        return 2;
    }
    fmi2ValueReference vin;
    double amp;
    if (strcmp(argv[3], "bounce") == 0) { vin = VR_TABLE_Z; amp = 0.05; }
    else if (strcmp(argv[3], "roll") == 0) { vin = VR_TABLE_ROLL; amp = 3.0 * 3.14159265358979323846 / 180.0; }
    else if (strcmp(argv[3], "steer") == 0) { vin = VR_HANDWHEEL_ANGLE; amp = 3.14159265358979323846; }
    else { fprintf(stderr, "step_driver: unknown test '%s'\n", argv[3]); return 2; }
    int repeats = argc >= 5 ? atoi(argv[4]) : 1, every = argc >= 6 ? atoi(argv[5]) : 0;
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "step_driver: %s\n", dlerror()); return 2; }
    LOAD(fmi2InstantiateTYPE, fmi2Instantiate);
    LOAD(fmi2SetupExperimentTYPE, fmi2SetupExperiment);
    LOAD(fmi2EnterInitializationModeTYPE, fmi2EnterInitializationMode);
    LOAD(fmi2ExitInitializationModeTYPE, fmi2ExitInitializationMode);
    LOAD(fmi2SetRealTYPE, fmi2SetReal);
    LOAD(fmi2GetRealTYPE, fmi2GetReal);
    LOAD(fmi2GetIntegerTYPE, fmi2GetInteger);
    LOAD(fmi2SetIntegerTYPE, fmi2SetInteger);
    LOAD(fmi2SetBooleanTYPE, fmi2SetBoolean);
    LOAD(fmi2DoStepTYPE, fmi2DoStep);
    LOAD(fmi2FreeInstanceTYPE, fmi2FreeInstance);
    if (!fmi2Instantiate || !fmi2DoStep || !fmi2GetReal || !fmi2FreeInstance || !fmi2GetInteger) {
        fprintf(stderr, "step_driver: missing FMI functions in %s\n", argv[1]);
        return 2;
    }
    static fmi2ValueReference all[KC_N_REAL];
    static double out[KC_N_REAL];
    for (int i = 0; i < KC_N_REAL; i++) all[i] = (fmi2ValueReference)i;
    const double h = 0.01, period = 45.0;
    const int setup = 10, sweep = (int)(period / h + 0.5);
    long steps = 0, iterations = 0;
    double best = INFINITY;
    int ok = 1;
    for (int rep = 0; rep < repeats && ok; rep++) {
        fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
        fmi2Component c = fmi2Instantiate("drv", fmi2CoSimulation, KC_MODEL_GUID, argv[2], &cb, fmi2False, fmi2False);
        if (!c) return 1;
        ok = fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK;
        ok = ok && fmi2EnterInitializationMode(c) == fmi2OK && fmi2ExitInitializationMode(c) == fmi2OK;
        fmi2ValueReference vb = VR_COORD_SYSTEM_SET, vit = VR_SOLVER_ITERATIONS;
        fmi2ValueReference vm[3] = {VR_TABLE_Z_MODE, VR_TABLE_ROLL_MODE, VR_TABLE_PITCH_MODE};
        fmi2Boolean on = fmi2True;
        fmi2Integer held[3] = {1, 1, 1};
        double busy = 0.0;
        for (int s = 0; s < setup + sweep && ok; s++) {
            if (s == 1) ok = fmi2SetBoolean(c, &vb, 1, &on) == fmi2OK;
            if (s == 2) ok = fmi2SetInteger(c, vm, 3, held) == fmi2OK;
            if (s >= setup) {
                double u = triangle((s - setup + 1) * h, amp, period);
                ok = ok && fmi2SetReal(c, &vin, 1, &u) == fmi2OK;
            }
            struct timespec t0, t1;
            clock_gettime(CLOCK_MONOTONIC, &t0);
            ok = ok && fmi2DoStep(c, s * h, h, fmi2True) == fmi2OK;
            clock_gettime(CLOCK_MONOTONIC, &t1);
            busy += (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
            ok = ok && fmi2GetReal(c, all, KC_N_REAL, out) == fmi2OK;
            fmi2Integer it = 0;
            ok = ok && fmi2GetInteger(c, &vit, 1, &it) == fmi2OK;
            iterations += it;
            steps++;
            if (ok && every > 0 && rep == 0 && s % every == 0) {
                printf("step %d\n", s);
                for (int i = 0; i < KC_N_REAL; i++) printf("%d %.17g\n", i, out[i]);
            }
        }
        fmi2FreeInstance(c);
        if (busy / (setup + sweep) < best) best = busy / (setup + sweep);
    }
    if (!ok) {
        fprintf(stderr, "step_driver: an FMI call failed\n");
        return 1;
    }
    printf("steps %ld iterations %ld us_per_step %.3f\n", steps, iterations, best * 1e6);
    return 0;
}
