/* Check macros shared by the C tests (C99). Each test file defines main(),
 * counts checks and failures and exits non-zero on any failure. */
#ifndef MESHSEAL_TEST_CHECK_H
#define MESHSEAL_TEST_CHECK_H

#include "meshseal.h"

#include <stdio.h>
#include <string.h>

static int failures = 0;
static int checks = 0;

#define CHECK(cond)                                                                      \
    do {                                                                                 \
        ++checks;                                                                        \
        if (!(cond)) {                                                                   \
            ++failures;                                                                  \
            fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond);     \
        }                                                                                \
    } while (0)

/* The call returns `code`, the last error code agrees, and the message is
 * empty exactly on success. */
#define EXPECT(call, code)                                                               \
    do {                                                                                 \
        int32_t rc_ = (call);                                                            \
        ++checks;                                                                        \
        if (rc_ != (code)) {                                                             \
            ++failures;                                                                  \
            fprintf(stderr, "%s:%d: %s returned %d (%s), expected %d (%s): %s\n",        \
                    __FILE__, __LINE__, #call, rc_, meshseal_error_name(rc_), (code),    \
                    meshseal_error_name(code), meshseal_last_error_message());           \
        } else {                                                                         \
            CHECK(meshseal_last_error_code() == rc_);                                    \
            CHECK((rc_ == MESHSEAL_OK) == (meshseal_last_error_message()[0] == '\0'));   \
        }                                                                                \
    } while (0)

#define OK(call) EXPECT(call, MESHSEAL_OK)

/* A successful *_free: returns OK and leaves the last error (code and message) as it was. */
#define FREED(call)                                                                      \
    do {                                                                                 \
        char before_[512];                                                               \
        int32_t code_ = meshseal_last_error_code();                                      \
        (void)meshseal_last_error_copy(before_, sizeof before_, NULL);                   \
        int32_t rc_ = (call);                                                            \
        ++checks;                                                                        \
        if (rc_ != MESHSEAL_OK) {                                                        \
            ++failures;                                                                  \
            fprintf(stderr, "%s:%d: %s returned %d (%s): %s\n", __FILE__, __LINE__,      \
                    #call, rc_, meshseal_error_name(rc_), meshseal_last_error_message()); \
        } else {                                                                         \
            CHECK(meshseal_last_error_code() == code_);                                  \
            CHECK(strcmp(meshseal_last_error_message(), before_) == 0);                  \
        }                                                                                \
    } while (0)

static int contains(const char *hay, const char *needle) { return strstr(hay, needle) != NULL; }

static const char *HEX = "000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f";

static meshseal_keys *make_keys(void) {
    meshseal_keys *k = NULL;
    OK(meshseal_keys_from_hex(HEX, &k));
    return k;
}

static int finish(const char *suite) {
    printf("meshseal %s %s: %d checks, %d failures\n", meshseal_version(), suite, checks, failures);
    return failures == 0 ? 0 : 1;
}

#endif
