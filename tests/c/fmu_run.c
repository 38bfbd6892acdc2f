/*
 * fmu_run.c -- runs an FMU binary of the rig through its FMI 2.0 functions and prints every Real
 * variable after each step, so that the same run of two builds (linux64 and win64 under wine) can be
 * compared. The same source builds for both: dlopen on POSIX, LoadLibrary on Windows.
 *
 *   fmu_run BINARY RESOURCE_URI STEPS [SOLVER_TOLERANCE]
 * Set-up, then STEPS steps of 0.01 s with the table bouncing and rolling and the handwheel turning;
 * prints "step k" and then "vr value" lines (%.17g). Exits non-zero when a call fails.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#ifdef _WIN32
#include <windows.h>
#define LIBRARY HMODULE
#define OPEN(path) LoadLibraryA(path)
#define SYMBOL(lib, name) ((void *)GetProcAddress(lib, name))
#else
#include <dlfcn.h>
#define LIBRARY void *
#define OPEN(path) dlopen(path, RTLD_NOW | RTLD_LOCAL)
#define SYMBOL(lib, name) dlsym(lib, name)
#endif

#include "fmi2FunctionTypes.h"
#include "kc_variables.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    (void)env; (void)name; (void)category;
    if (status >= fmi2Warning) fprintf(stderr, "fmu_run: FMU says (status %d): %s\n", (int)status, message);
}

#define LOAD(type, name) type *name = (type *)SYMBOL(lib, #name)

int main(int argc, char **argv)
{
    if (argc != 4 && argc != 5) {
        fprintf(stderr, "usage: %s BINARY RESOURCE_URI STEPS [SOLVER_TOLERANCE]\n", argv[0]);
        return 2;
    }
    LIBRARY lib = OPEN(argv[1]);
    if (!lib) {
        fprintf(stderr, "fmu_run: cannot load %s\n", argv[1]);
        return 2;
    }
    LOAD(fmi2InstantiateTYPE, fmi2Instantiate);
    LOAD(fmi2SetupExperimentTYPE, fmi2SetupExperiment);
    LOAD(fmi2EnterInitializationModeTYPE, fmi2EnterInitializationMode);
    LOAD(fmi2ExitInitializationModeTYPE, fmi2ExitInitializationMode);
    LOAD(fmi2SetRealTYPE, fmi2SetReal);
    LOAD(fmi2GetRealTYPE, fmi2GetReal);
    LOAD(fmi2SetIntegerTYPE, fmi2SetInteger);
    LOAD(fmi2SetBooleanTYPE, fmi2SetBoolean);
    LOAD(fmi2DoStepTYPE, fmi2DoStep);
    LOAD(fmi2FreeInstanceTYPE, fmi2FreeInstance);
    if (!fmi2Instantiate || !fmi2DoStep || !fmi2GetReal || !fmi2FreeInstance) {
        fprintf(stderr, "fmu_run: missing FMI functions in %s\n", argv[1]);
        return 2;
    }
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("run", fmi2CoSimulation, KC_MODEL_GUID, argv[2], &cb, fmi2False, fmi2False);
    if (!c) return 1;
    int ok = fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK;
    if (argc == 5) {
        fmi2ValueReference vt = VR_SOLVER_TOLERANCE;
        double tol = strtod(argv[4], NULL);
        ok = ok && fmi2SetReal(c, &vt, 1, &tol) == fmi2OK;
    }
    ok = ok && fmi2EnterInitializationMode(c) == fmi2OK && fmi2ExitInitializationMode(c) == fmi2OK;
    fmi2ValueReference vb = VR_COORD_SYSTEM_SET, vi[3] = {VR_TABLE_Z_MODE, VR_TABLE_ROLL_MODE, VR_TABLE_PITCH_MODE};
    fmi2Boolean on = fmi2True;
    fmi2Integer modes[3] = {1, 1, 1};
    ok = ok && fmi2SetBoolean(c, &vb, 1, &on) == fmi2OK && fmi2SetInteger(c, vi, 3, modes) == fmi2OK;
    fmi2ValueReference vin[3] = {VR_TABLE_Z, VR_TABLE_ROLL, VR_HANDWHEEL_ANGLE};
    static fmi2ValueReference all[KC_N_REAL];
    static double out[KC_N_REAL];
    for (int i = 0; i < KC_N_REAL; i++) all[i] = (fmi2ValueReference)i;
    int steps = atoi(argv[3]);
    double h = 0.01;
    for (int s = 0; s <= steps && ok; s++) {
        if (s > 0) {
            double u[3] = {0.03 * sin(0.05 * s), 0.02 * sin(0.03 * s), 0.5 * sin(0.02 * s)};
            ok = fmi2SetReal(c, vin, 3, u) == fmi2OK;
        }
        ok = ok && fmi2DoStep(c, s * h, h, fmi2True) == fmi2OK;
        ok = ok && fmi2GetReal(c, all, KC_N_REAL, out) == fmi2OK;
        if (!ok) break;
        printf("step %d\n", s);
        for (int i = 0; i < KC_N_REAL; i++) printf("%d %.17g\n", i, out[i]);
    }
    fmi2FreeInstance(c);
    if (!ok) {
        fprintf(stderr, "fmu_run: an FMI call failed\n");
        return 1;
    }
    return 0;
}
