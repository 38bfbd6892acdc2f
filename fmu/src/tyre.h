/* tyre.h -- stand-still tyre on a rig pad. */
#ifndef KC_TYRE_H
#define KC_TYRE_H

#include "element.h"

/* Vertical stand-still tyre: the undeformed wheel circle (centre ri, axle ai on body i,
 * radius L0) presses into the pad plane z = w with rate k; the contact is regularised over
 * eps so that Newton sees a smooth lift-off. */
void kc_tyre_vertical(KcElement *e, const KcBody *bi, double w[12], int want_results);

#endif
