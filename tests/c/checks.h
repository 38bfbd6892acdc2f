/* checks.h -- the check counter the C unit tests share: one line per failed check, a count at the end. */
#ifndef KC_TEST_CHECKS_H
#define KC_TEST_CHECKS_H

#include <stdio.h>

static int checks, failed;

static void check(int ok, const char *what)
{
    checks++;
    if (!ok) {
        failed++;
        printf("FAILED: %s\n", what);
    }
}

#endif
