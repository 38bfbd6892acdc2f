/*
 * model_cycles.c -- the full vehicle FMU under AddressSanitizer/UBSan: N cycles of instantiate,
 * initialise (settle) with the built-in vehicle or a bad vehicle file, set-up, steps through
 * bounce, roll and steering, state save/restore (checked to reproduce the outputs exactly), free.
 *
 *   ./model_cycles BINARY.so RESOURCE_URI BAD_VEHICLE_PATH CYCLES
 * Prints "model_cycles: N passed, M failed" and exits non-zero on any failure.
 */
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"
#include "kc_variables.h"

static int errors_logged;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    (void)env; (void)name; (void)category; (void)message;
    if (status == fmi2Error) errors_logged++;
}

#define LOAD(sym) (fmi2##sym##TYPE *)dlsym(lib, "fmi2" #sym)

int main(int argc, char **argv)
{
    if (argc != 5 && argc != 6) {
        fprintf(stderr, "usage: %s BINARY.so RESOURCE_URI BAD_VEHICLE CYCLES [OTHER_VEHICLE]\n", argv[0]);
        return 2;
    }
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    fmi2InstantiateTYPE *instantiate = LOAD(Instantiate);
    fmi2FreeInstanceTYPE *free_instance = LOAD(FreeInstance);
    fmi2SetupExperimentTYPE *setup = LOAD(SetupExperiment);
    fmi2EnterInitializationModeTYPE *enter = LOAD(EnterInitializationMode);
    fmi2ExitInitializationModeTYPE *exit_init = LOAD(ExitInitializationMode);
    fmi2SetRealTYPE *set_real = LOAD(SetReal);
    fmi2GetRealTYPE *get_real = LOAD(GetReal);
    fmi2SetIntegerTYPE *set_integer = LOAD(SetInteger);
    fmi2SetBooleanTYPE *set_boolean = LOAD(SetBoolean);
    fmi2SetStringTYPE *set_string = LOAD(SetString);
    fmi2DoStepTYPE *do_step = LOAD(DoStep);
    fmi2GetFMUstateTYPE *get_state = LOAD(GetFMUstate);
    fmi2SetFMUstateTYPE *set_state = LOAD(SetFMUstate);
    fmi2FreeFMUstateTYPE *free_state = LOAD(FreeFMUstate);
    if (!instantiate || !free_instance || !do_step || !get_state) { fprintf(stderr, "missing symbols\n"); return 2; }

    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    int cycles = atoi(argv[4]), passed = 0, failed = 0;
    for (int k = 0; k < cycles; k++) {
        int ok = 1, bad = (k % 10) == 9;
        fmi2Component c = instantiate("cycle", fmi2CoSimulation, KC_MODEL_GUID, argv[2], &cb, fmi2False, fmi2False);
        if (!c) { failed++; continue; }
        ok &= setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK;
        ok &= enter(c) == fmi2OK;
        if (bad) {
            fmi2ValueReference vr = VR_VEHICLE_FILE;
            fmi2String path = argv[3];
            ok &= set_string(c, &vr, 1, &path) == fmi2OK;
            int before = errors_logged;
            ok &= exit_init(c) == fmi2Error && errors_logged > before; /* refused, with a message */
            free_instance(c);
            if (ok) passed++; else failed++;
            continue;
        }
        if (argc == 6 && (k % 10) == 4) { /* another good vehicle (force-deflection tables) */
            fmi2ValueReference vr = VR_VEHICLE_FILE;
            fmi2String path = argv[5];
            ok &= set_string(c, &vr, 1, &path) == fmi2OK;
        }
        ok &= exit_init(c) == fmi2OK;
        fmi2ValueReference vb = VR_COORD_SYSTEM_SET, vi[3] = {VR_TABLE_Z_MODE, VR_TABLE_ROLL_MODE, VR_TABLE_PITCH_MODE};
        fmi2Boolean on = fmi2True;
        fmi2Integer modes[3] = {1, 1, 1};
        ok &= set_boolean(c, &vb, 1, &on) == fmi2OK && set_integer(c, vi, 3, modes) == fmi2OK;
        fmi2ValueReference vin[3] = {VR_TABLE_Z, VR_TABLE_ROLL, VR_HANDWHEEL_ANGLE};
        double t = 0.0, h = 0.01, out_a[KC_N_REAL], out_b[KC_N_REAL];
        fmi2ValueReference all[KC_N_REAL];
        for (int i = 0; i < KC_N_REAL; i++) all[i] = (fmi2ValueReference)i;
        fmi2FMUstate st = NULL;
        for (int s = 0; s < 60 && ok; s++) {
            double u[3] = {0.04 * sin(0.1 * s), 0.03 * sin(0.07 * s), 2.0 * sin(0.05 * s)};
            ok &= set_real(c, vin, 3, u) == fmi2OK;
            ok &= do_step(c, t, h, fmi2True) == fmi2OK;
            t = (s + 1) * h;
            if (s == 30) ok &= get_state(c, &st) == fmi2OK;
        }
        ok &= get_real(c, all, KC_N_REAL, out_a) == fmi2OK;
        /* Restore the state at s = 30 and replay: the outputs must come out bit for bit. */
        ok &= set_state(c, st) == fmi2OK;
        t = 31 * h;
        for (int s = 31; s < 60 && ok; s++) {
            double u[3] = {0.04 * sin(0.1 * s), 0.03 * sin(0.07 * s), 2.0 * sin(0.05 * s)};
            ok &= set_real(c, vin, 3, u) == fmi2OK;
            ok &= do_step(c, t, h, fmi2True) == fmi2OK;
            t = (s + 1) * h;
        }
        ok &= get_real(c, all, KC_N_REAL, out_b) == fmi2OK;
        ok &= memcmp(out_a, out_b, sizeof out_a) == 0;
        free_state(c, &st);
        free_instance(c);
        if (ok) passed++; else failed++;
    }
    dlclose(lib);
    printf("model_cycles: %d passed, %d failed\n", passed, failed);
    return failed ? 1 : 0;
}
