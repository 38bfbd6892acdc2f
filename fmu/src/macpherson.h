/* macpherson.h -- MacPherson strut axle with rack-and-pinion steering and anti-roll bar. */
#ifndef KC_MACPHERSON_H
#define KC_MACPHERSON_H

#include "kc_vehicle_schema.h"
#include "suspension.h"

typedef struct KcSteering {
    int rack;                    /* rack body */
    int housing;                 /* prismatic joint of the rack on the body */
    int drive;                   /* column, pinion and assist (steering.h) */
    int tie_rod[2];              /* tie rods (left, right) */
    int drop_link[2];            /* anti-roll bar drop links (left, right) */
    double travel_per_rad;       /* rack travel (m, + left) per handwheel angle (rad, + left) */
    int stop_contact;            /* the rack's travel stop it was on at the last communication point: +1, -1, 0 */
} KcSteering;

/* Builds the front axle: per side a lower arm (front.lower_arm: an A-arm, revolute to the body through
 * its two pivots or on their bushings, ball joint to the upright; or two links, lower_arm.h), an upright whose strut axis passes through the top mount,
 * a tie rod from the rack (whose travel is prescribed along the body's y axis), coil spring with
 * bump and rebound stops on the strut, tyre; the anti-roll bar (two halves in their body bushings,
 * twisting against each other by a torsion spring and otherwise one rigid piece, drop links to the
 * struts); the rack with its column, assist and travel stops. corners[0] left, corners[1] right. */
int kc_macpherson_build(KcBuildContext *c, const KcVehicleParams *v, KcCorner corners[2], KcSteering *steer);

#endif
