/* tyre.h -- stand-still tyre on a rig pad.
 *
 * A linear spring in each direction between the wheel and its pad, as a K&C rig needs (an ordinary
 * rolling-tyre model cannot wind up at stand-still). The wheel touches the pad at the lowest point of
 * the undeformed wheel circle (centre ri, outward axle ai on body i, radius L0), which moves with
 * camber and caster. Vertical: the circle presses into the pad plane z = w with rate[2],
 * regularised over eps at lift-off. Horizontal: the contact point against the pad position
 * (rate[0], rate[1]); yaw: the wheel's heading against the pad's yaw (rate[5]); lean: the wheel's
 * lean about its heading against lean_ref (rate[3]). A pad axis in force mode applies its command
 * instead of the spring. Every component derives from one potential, so the element is conservative
 * (its stiffness is symmetric). tyre_mode 1 keeps only the vertical spring, 2 drops the yaw spring. */
#ifndef KC_TYRE_H
#define KC_TYRE_H

#include "element_common.h"

void kc_tyre_eval(KcElement *e, const KcBody *bi, double w[12], int want_results);

/* Heading (yaw about z) and lean of the wheel whose outward axle is a_out (world), side +1/-1. */
double kc_tyre_yaw(const double a_out[3], int side);
double kc_tyre_lean(const double a_out[3], int side);

#endif
