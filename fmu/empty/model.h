/*
 * model.h (empty model) -- the benchmark floor: a KcModel that holds only the variable values.
 *
 * Built by fmu/build.py --variant empty into fmu/build/VirtualKCRigEmpty.fmu with the same
 * variables, GUID and modelIdentifier as the real model, so FMPy's I/O cost is identical and
 * a benchmark of the empty FMU measures everything except the model.
 */
#ifndef KC_EMPTY_MODEL_H
#define KC_EMPTY_MODEL_H

#include "model_api.h"

struct KcModel {
    KcValues v;
};

#endif
