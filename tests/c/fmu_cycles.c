/*
 * fmu_cycles.c -- soak driver for the FMI 2.0 shim, run under AddressSanitizer/UBSan.
 *
 * Loads an FMU binary with dlopen and runs N cycles of: instantiate two instances, set
 * parameters and inputs, initialize, step with varying step sizes, read every variable, save,
 * serialize, deserialize and restore the state, provoke refused calls (NaN input, out-of-range
 * integer, parameter after initialization, wrong GUID) and recover, reset, free.
 *
 * Build (tests/test_fmu_shim.py does this):
 *   gcc -std=c99 -g -fsanitize=address,undefined -I<gen> -I<fmpy c-code> fmu_cycles.c <gen>/kc_variables.c -ldl
 * Run:
 *   ./fmu_cycles BINARY.so RESOURCE_URI CYCLES
 * Exit 0 and "fmu_cycles: N cycles passed, 0 failed" on success.
 */
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"
#include "kc_variables.h"

typedef struct Api {
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2SetDebugLoggingTYPE *set_debug_logging;
    fmi2SetupExperimentTYPE *setup_experiment;
    fmi2EnterInitializationModeTYPE *enter_initialization_mode;
    fmi2ExitInitializationModeTYPE *exit_initialization_mode;
    fmi2TerminateTYPE *terminate;
    fmi2ResetTYPE *reset;
    fmi2GetRealTYPE *get_real;
    fmi2GetIntegerTYPE *get_integer;
    fmi2GetBooleanTYPE *get_boolean;
    fmi2GetStringTYPE *get_string;
    fmi2SetRealTYPE *set_real;
    fmi2SetIntegerTYPE *set_integer;
    fmi2SetBooleanTYPE *set_boolean;
    fmi2SetStringTYPE *set_string;
    fmi2GetFMUstateTYPE *get_state;
    fmi2SetFMUstateTYPE *set_state;
    fmi2FreeFMUstateTYPE *free_state;
    fmi2SerializedFMUstateSizeTYPE *serialized_size;
    fmi2SerializeFMUstateTYPE *serialize;
    fmi2DeSerializeFMUstateTYPE *deserialize;
    fmi2DoStepTYPE *do_step;
    fmi2GetRealStatusTYPE *get_real_status;
} Api;

typedef struct LogCounter {
    int errors;
    int messages;
    char last[1024];
} LogCounter;

static int failures = 0;

#define EXPECT(cond)                                                                                   \
    do {                                                                                               \
        if (!(cond)) {                                                                                 \
            fprintf(stderr, "fmu_cycles: %s:%d: expected %s\n", __FILE__, __LINE__, #cond);            \
            failures++;                                                                                \
            return -1;                                                                                 \
        }                                                                                              \
    } while (0)

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    LogCounter *counter = (LogCounter *)env;
    va_list args;
    (void)name;
    (void)category;
    va_start(args, message);
    vsnprintf(counter->last, sizeof counter->last, message, args);
    va_end(args);
    counter->messages++;
    if (status >= fmi2Error) {
        counter->errors++;
    }
}

static void *symbol(void *lib, const char *name) {
    void *p = dlsym(lib, name);
    if (!p) {
        fprintf(stderr, "fmu_cycles: symbol %s not found: %s\n", name, dlerror());
        exit(2);
    }
    return p;
}

/* ISO C has no conversion from void * to a function pointer; copy the bits. */
#define LOAD(field, name)                                                                              \
    do {                                                                                               \
        void *p_ = symbol(lib, name);                                                                  \
        memcpy(&api->field, &p_, sizeof p_);                                                           \
    } while (0)

static void load_api(void *lib, Api *api) {
    LOAD(instantiate, "fmi2Instantiate");
    LOAD(free_instance, "fmi2FreeInstance");
    LOAD(set_debug_logging, "fmi2SetDebugLogging");
    LOAD(setup_experiment, "fmi2SetupExperiment");
    LOAD(enter_initialization_mode, "fmi2EnterInitializationMode");
    LOAD(exit_initialization_mode, "fmi2ExitInitializationMode");
    LOAD(terminate, "fmi2Terminate");
    LOAD(reset, "fmi2Reset");
    LOAD(get_real, "fmi2GetReal");
    LOAD(get_integer, "fmi2GetInteger");
    LOAD(get_boolean, "fmi2GetBoolean");
    LOAD(get_string, "fmi2GetString");
    LOAD(set_real, "fmi2SetReal");
    LOAD(set_integer, "fmi2SetInteger");
    LOAD(set_boolean, "fmi2SetBoolean");
    LOAD(set_string, "fmi2SetString");
    LOAD(get_state, "fmi2GetFMUstate");
    LOAD(set_state, "fmi2SetFMUstate");
    LOAD(free_state, "fmi2FreeFMUstate");
    LOAD(serialized_size, "fmi2SerializedFMUstateSize");
    LOAD(serialize, "fmi2SerializeFMUstate");
    LOAD(deserialize, "fmi2DeSerializeFMUstate");
    LOAD(do_step, "fmi2DoStep");
    LOAD(get_real_status, "fmi2GetRealStatus");
}

/* First Real input with finite bounds: set to a value inside them. */
static int first_real_input(void) {
    int i;
    for (i = 0; i < KC_N_REAL; i++) {
        if (kc_real_vars[i].causality == KC_CAUSALITY_INPUT && isfinite(kc_real_vars[i].min) &&
            isfinite(kc_real_vars[i].max)) {
            return i;
        }
    }
    return -1;
}

static int first_bounded_integer_input(void) {
    int i;
    for (i = 0; i < KC_N_INTEGER; i++) {
        if (kc_integer_vars[i].causality == KC_CAUSALITY_INPUT && kc_integer_vars[i].max < 2147483647) {
            return i;
        }
    }
    return -1;
}

static int first_real_parameter(void) {
    int i;
    for (i = 0; i < KC_N_REAL; i++) {
        if (kc_real_vars[i].causality == KC_CAUSALITY_PARAMETER) {
            return i;
        }
    }
    return -1;
}

static int read_everything(const Api *api, fmi2Component c) {
    fmi2ValueReference vr[KC_N_REAL];
    fmi2Real reals[KC_N_REAL];
    fmi2Integer integers[KC_N_INTEGER];
    fmi2Boolean booleans[KC_N_BOOLEAN];
    fmi2String strings[KC_N_STRING];
    int i;
    for (i = 0; i < KC_N_REAL; i++) {
        vr[i] = (fmi2ValueReference)i;
    }
    EXPECT(api->get_real(c, vr, KC_N_REAL, reals) == fmi2OK);
    EXPECT(api->get_integer(c, vr, KC_N_INTEGER, integers) == fmi2OK);
    EXPECT(api->get_boolean(c, vr, KC_N_BOOLEAN, booleans) == fmi2OK);
    EXPECT(api->get_string(c, vr, KC_N_STRING, strings) == fmi2OK);
    for (i = 0; i < KC_N_STRING; i++) {
        EXPECT(strings[i] != NULL && strlen(strings[i]) < 4096);
    }
    for (i = 0; i < KC_N_REAL; i++) {
        EXPECT(isfinite(reals[i]));
    }
    return 0;
}

static int cycle(const Api *api, const char *uri, int k) {
    LogCounter log_a = {0, 0, ""};
    LogCounter log_b = {0, 0, ""};
    fmi2CallbackFunctions cb_a = {logger, NULL, NULL, NULL, NULL};
    fmi2CallbackFunctions cb_b = {logger, NULL, NULL, NULL, NULL};
    fmi2Component a;
    fmi2Component b;
    fmi2FMUstate state = NULL;
    fmi2FMUstate copy = NULL;
    fmi2Byte *bytes;
    size_t size = 0;
    fmi2ValueReference vr_in;
    fmi2ValueReference vr_int;
    fmi2ValueReference vr_par = 0;
    fmi2ValueReference vr_str = 0;
    const KcRealVar *in;
    double value_a;
    double value_b;
    double value;
    double bad = NAN;
    double t = 0.0;
    double h;
    fmi2Integer too_big;
    fmi2String name = "vehicle.json";
    fmi2String got;
    int i;

    if (first_real_input() < 0 || first_bounded_integer_input() < 0) {
        fprintf(stderr, "fmu_cycles: needs a bounded Real input and a bounded Integer input in variables.csv\n");
        failures++;
        return -1;
    }
    vr_in = (fmi2ValueReference)first_real_input();
    vr_int = (fmi2ValueReference)first_bounded_integer_input();
    if (first_real_parameter() >= 0) {
        vr_par = (fmi2ValueReference)first_real_parameter();
    }
    in = &kc_real_vars[vr_in];
    value_a = in->min + 0.25 * (in->max - in->min);
    value_b = in->min + 0.75 * (in->max - in->min);
    too_big = kc_integer_vars[vr_int].max + 1;
    cb_a.componentEnvironment = &log_a;
    cb_b.componentEnvironment = &log_b;

    EXPECT(api->instantiate("wrong", fmi2CoSimulation, "{00000000-0000-0000-0000-000000000000}", uri, &cb_a,
                            fmi2False, fmi2False) == NULL);
    EXPECT(log_a.errors == 1 && strstr(log_a.last, "GUID") != NULL);
    log_a.errors = 0;

    a = api->instantiate("a", fmi2CoSimulation, KC_MODEL_GUID, uri, &cb_a, fmi2False, (k % 2) ? fmi2True : fmi2False);
    b = api->instantiate("b", fmi2CoSimulation, KC_MODEL_GUID, uri, &cb_b, fmi2False, fmi2False);
    EXPECT(a != NULL && b != NULL);
    EXPECT(api->set_debug_logging(b, fmi2True, 0, NULL) == fmi2OK);
    EXPECT(api->setup_experiment(a, fmi2False, 0.0, 0.0, fmi2True, 100.0) == fmi2OK);
    EXPECT(api->setup_experiment(b, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK);
    EXPECT(api->set_string(a, &vr_str, 1, &name) == fmi2OK);
    EXPECT(api->enter_initialization_mode(a) == fmi2OK);
    EXPECT(api->enter_initialization_mode(b) == fmi2OK);
    EXPECT(api->set_real(a, &vr_in, 1, &value_a) == fmi2OK);
    EXPECT(api->set_real(b, &vr_in, 1, &value_b) == fmi2OK);
    EXPECT(api->exit_initialization_mode(a) == fmi2OK);
    EXPECT(api->exit_initialization_mode(b) == fmi2OK);

    for (i = 0; i < 5; i++) {
        h = 0.01 * (double)(1 + (i + k) % 3);
        EXPECT(api->do_step(a, t, h, fmi2True) == fmi2OK);
        EXPECT(api->do_step(b, t, h, fmi2True) == fmi2OK);
        t += h;
        EXPECT(read_everything(api, a) == 0);
    }
    EXPECT(api->get_real(a, &vr_in, 1, &value) == fmi2OK && value == value_a);
    EXPECT(api->get_real(b, &vr_in, 1, &value) == fmi2OK && value == value_b);
    EXPECT(api->get_string(a, &vr_str, 1, &got) == fmi2OK && strcmp(got, name) == 0);

    EXPECT(api->get_state(a, &state) == fmi2OK && state != NULL);
    EXPECT(api->serialized_size(a, state, &size) == fmi2OK && size > 0);
    bytes = (fmi2Byte *)malloc(size);
    EXPECT(bytes != NULL);
    if (api->serialize(a, state, bytes, size) != fmi2OK || api->deserialize(a, bytes, size, &copy) != fmi2OK) {
        free(bytes);
        EXPECT(0);
    }
    bytes[0] ^= 1; /* corrupt the magic: must be refused */
    if (api->deserialize(b, bytes, size, &copy) != fmi2Error) {
        free(bytes);
        EXPECT(0);
    }
    free(bytes);
    EXPECT(api->reset(b) == fmi2OK); /* b is in the error state after the refused deserialize */

    /* refused calls put a into the error state; restoring the state recovers it */
    EXPECT(api->set_real(a, &vr_in, 1, &bad) == fmi2Error);
    EXPECT(strstr(log_a.last, in->name) != NULL);
    EXPECT(api->do_step(a, t, 0.01, fmi2True) == fmi2Error);
    EXPECT(api->set_state(a, copy) == fmi2OK);
    EXPECT(api->set_integer(a, &vr_int, 1, &too_big) == fmi2Error);
    EXPECT(api->set_state(a, state) == fmi2OK);
    if (first_real_parameter() >= 0) {
        EXPECT(api->set_real(a, &vr_par, 1, &kc_real_vars[vr_par].start) == fmi2Error);
        EXPECT(api->set_state(a, copy) == fmi2OK);
    }
    EXPECT(api->get_real_status(a, fmi2LastSuccessfulTime, &value) == fmi2OK && fabs(value - t) < 1e-12);
    EXPECT(api->do_step(a, t, 0.01, fmi2True) == fmi2OK);
    EXPECT(api->free_state(a, &state) == fmi2OK && state == NULL);
    EXPECT(api->free_state(a, &copy) == fmi2OK && copy == NULL);
    EXPECT(api->terminate(a) == fmi2OK);
    EXPECT(api->reset(a) == fmi2OK);
    EXPECT(api->get_real(a, &vr_in, 1, &value) == fmi2OK && value == in->start);
    api->free_instance(b);
    api->free_instance(a);
    return 0;
}

int main(int argc, char **argv) {
    Api api;
    void *lib;
    int cycles;
    int k;
    int passed = 0;
    if (argc != 4) {
        fprintf(stderr, "usage: %s BINARY.so RESOURCE_URI CYCLES\n", argv[0]);
        return 2;
    }
    cycles = atoi(argv[3]);
    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "fmu_cycles: cannot load %s: %s\n", argv[1], dlerror());
        return 2;
    }
    load_api(lib, &api);
    for (k = 0; k < cycles; k++) {
        if (cycle(&api, argv[2], k) == 0) {
            passed++;
        } else {
            break;
        }
    }
    dlclose(lib);
    printf("fmu_cycles: %d cycles passed, %d failed\n", passed, failures);
    return (failures == 0 && passed == cycles) ? 0 : 1;
}
