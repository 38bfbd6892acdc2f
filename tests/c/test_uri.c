/*
 * test_uri.c -- unit tests of the shim helpers kc_uri_to_path and kc_log (model_api.h).
 *
 * Linked with fmu/src/fmi2_shim.c, the empty model and the generated kc_variables.c, with
 * -fsanitize=address,undefined (tests/test_fmu_shim.py builds and runs it).
 * Prints "test_uri: N passed, M failed" and exits non-zero on a failure.
 */
#include <stdio.h>
#include <string.h>

#include "model_api.h"

static int passed = 0;
static int failed = 0;

static void expect_path(const char *uri, const char *expected) {
    char out[256];
    int rc = kc_uri_to_path(uri, out, sizeof out);
    if (rc == 0 && strcmp(out, expected) == 0) {
        passed++;
    } else {
        failed++;
        fprintf(stderr, "test_uri: kc_uri_to_path(\"%s\"): expected \"%s\", got rc %d \"%s\"\n", uri, expected, rc,
                rc == 0 ? out : "");
    }
}

static void expect_failure(const char *uri, size_t outlen) {
    char out[256];
    int rc = kc_uri_to_path(uri, out, outlen);
    if (rc == -1) {
        passed++;
    } else {
        failed++;
        fprintf(stderr, "test_uri: kc_uri_to_path(\"%s\", outlen %lu): expected -1, got %d \"%s\"\n",
                uri ? uri : "NULL", (unsigned long)outlen, rc, out);
    }
}

typedef struct Captured {
    int status;
    char message[64];
    int calls;
} Captured;

static void capture(void *ctx, int status, const char *message) {
    Captured *c = (Captured *)ctx;
    c->status = status;
    c->calls++;
    snprintf(c->message, sizeof c->message, "%s", message);
}

static void expect_true(int cond, const char *what) {
    if (cond) {
        passed++;
    } else {
        failed++;
        fprintf(stderr, "test_uri: expected %s\n", what);
    }
}

int main(void) {
    char big[300];
    char small[8];
    Captured captured = {0, "", 0};
    KcLog log;

    expect_path("file:///C:/x%20y", "C:/x y");
    expect_path("file:/home/x", "/home/x");
    expect_path("file://localhost/home/x", "/home/x");
    expect_path("file://LOCALHOST/home/x", "/home/x");
    expect_path("file:///home/user/dir%20with%25/resources", "/home/user/dir with%/resources");
    expect_path("FILE:///tmp/a", "/tmp/a");
    expect_path("file:///tmp/a/", "/tmp/a/");
    expect_path("file:///tmp/a%2fb", "/tmp/a/b");
    expect_path("file:///", "/");
    expect_path("file:///tmp/a?query", "/tmp/a");
    expect_path("file://server/share/x", "//server/share/x");
    expect_path("/plain/path with space", "/plain/path with space");
    expect_path("relative/dir%20kept", "relative/dir%20kept");
    expect_path("C:/Windows/path", "C:/Windows/path");
    expect_path("C:\\Windows\\path", "C:\\Windows\\path");

    expect_failure("http://example.org/x", 256);
    expect_failure("file:relative", 256);
    expect_failure("file://", 256);
    expect_failure("file://localhost", 256);
    expect_failure("file:///bad%2", 256);
    expect_failure("file:///bad%zz", 256);
    expect_failure("file:///nul%00byte", 256);
    expect_failure("", 256);
    expect_failure(NULL, 256);
    expect_failure("file:///0123456789", 8);
    expect_failure("/0123456789", 8);

    /* exactly fitting: 7 characters + NUL in 8 bytes */
    expect_true(kc_uri_to_path("/abcdef", small, sizeof small) == 0 && strcmp(small, "/abcdef") == 0,
                "a 7-character path to fit in 8 bytes");
    expect_true(kc_uri_to_path("file:///abcdef", small, sizeof small) == 0 && strcmp(small, "/abcdef") == 0,
                "a 7-character decoded URI to fit in 8 bytes");
    expect_true(kc_uri_to_path("file:///abcdefg", small, sizeof small) == -1, "an 8-character path not to fit");

    log.emit = capture;
    log.ctx = &captured;
    kc_log(&log, KC_WARNING, "value %d of '%s'", 42, "x");
    expect_true(captured.calls == 1 && captured.status == KC_WARNING && strcmp(captured.message, "value 42 of 'x'") == 0,
                "kc_log to format and pass the status");
    memset(big, 'a', sizeof big - 1);
    big[sizeof big - 1] = '\0';
    kc_log(&log, KC_ERROR, "%s%s%s%s%s%s%s%s", big, big, big, big, big, big, big, big);
    expect_true(captured.calls == 2 && captured.status == KC_ERROR, "kc_log to survive a long message");
    kc_log(NULL, KC_OK, "ignored");
    expect_true(captured.calls == 2, "kc_log(NULL, ...) to do nothing");

    printf("test_uri: %d passed, %d failed\n", passed, failed);
    return failed == 0 ? 0 : 1;
}
