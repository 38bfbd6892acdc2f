/* spring.h -- axial springs (coil springs, stops, compliant tie rods). */
#ifndef KC_SPRING_H
#define KC_SPRING_H

#include "element_common.h"

/* Tension k (L - L0) of the spring plus that of its stops, along the line between the points. */
void kc_spring_axial(KcElement *e, const KcBody *bi, const KcBody *bj, double w[12], int want_results);

#endif
