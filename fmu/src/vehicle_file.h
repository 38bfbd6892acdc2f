/*
 * vehicle_file.h -- reads a vehicle file (JSON, keys as in kcengine/data/vehicle_schema.csv) into
 * KcVehicleParams, in SI units.
 *
 * Checks, in this order, reporting the first problem found:
 *   1. the size (at most KC_VEHICLE_MAX_FILE_SIZE bytes) and the JSON syntax (file, line, column);
 *   2. every key in the file is in the schema (unknown keys come with the nearest valid key), member
 *      names contain no '.', and the objects on the way to a key are objects;
 *   3. every required key is present;
 *   4. every value has its type (string, number, array of 3 numbers, one of the enum values), numbers
 *      are finite and within [min, max] of the schema (in file units); strings fit KcVehicleParams;
 *   5. rules that join several keys: no wheel centre far below the tyre's loaded radius (the tyre
 *      compressed by more than 3 static deflections at design), and compliant rack housing mounts
 *      have a radial and a torsional rate (or table).
 * Values are then converted to SI (mm -> m, deg -> rad, N/mm -> N/m, N.m/deg -> N.m/rad, mm/rev -> m/rev).
 * Apart from 5., only schema and JSON checks happen here; geometry checks (zero-length links, ...) are
 * the model's.
 * Optional keys that are absent are left at zero (empty string for strings).
 */
#ifndef KC_VEHICLE_FILE_H
#define KC_VEHICLE_FILE_H

#include <stddef.h>
#include "kc_vehicle_schema.h" /* generated from kcengine/data/vehicle_schema.csv */

#define KC_VEHICLE_MAX_FILE_SIZE (1024u * 1024u) /* bytes */
#define KC_VEHICLE_MAX_DEPTH 32 /* nesting of JSON arrays and objects accepted in a vehicle file */

/* Reads and checks the vehicle file at path. Returns 0 and fills *out, or -1 with a one-line message in
 * err (when err != NULL and errlen > 0; truncated to errlen) and *out unchanged.
 * Messages start with "vehicle file '<path>': ". */
int kc_vehicle_load_file(const char *path, KcVehicleParams *out, char *err, size_t errlen);

/* The same for a text already in memory (text[0..len), need not be NUL-terminated); source_name is the
 * name shown in messages ("vehicle file '<source_name>': ..."). */
int kc_vehicle_parse(const char *text, size_t len, const char *source_name, KcVehicleParams *out, char *err,
                     size_t errlen);

#endif
