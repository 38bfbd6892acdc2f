/* lower_arm.h -- the MacPherson strut's two-link lower arm: separate front and rear links. */
#ifndef KC_LOWER_ARM_H
#define KC_LOWER_ARM_H

#include "kc_vehicle_schema.h"
#include "suspension.h"

/* Whether the vehicle's front lower arm is the two-link one (front.lower_arm). */
int kc_lower_arm_is_two_link(const KcVehicleParams *v);

/* Checks the two links' hardpoints (given, on the left side, of length, at an angle to each other) and,
 * on a compliant car, that each inner bushing holds its link from spinning about its own line. */
int kc_two_link_check(KcBuildContext *c, const KcVehicleParams *v);

/* Builds one corner's two links (side +1 left, -1 right) between the body and the upright `up`. A link on
 * a compliant inner bushing (front.bushings.lca_front / lca_rear) is a body: that bushing at its body end,
 * its axis the line through the two inner points as for the A-arm, a ball joint at the upright and its
 * weight at its middle. A link on an ideal inner mount (and every link of the kinematic car) has ideal ball
 * joints at both ends, so it is a two-force member: a distance joint, its weight half at each end. The
 * arm's mass (front.lca_mass_kg) is shared in proportion to the links' lengths. Sets corner->bushing (the
 * front and the rear link's inner bushing, -1 when ideal), lower_links and lower_link. */
int kc_two_link_build(KcBuildContext *c, const KcVehicleParams *v, int side, int up, KcCorner *corner);

#endif
