/* Minimal test assertions: count failures, print where, exit non-zero at the end. */
#ifndef STEWART_TEST_CHECK_H
#define STEWART_TEST_CHECK_H

#include <stdio.h>
#include <string.h>

static int check_failures = 0;
static int check_count = 0;

#define CHECK(condition)                                                                           \
    do {                                                                                           \
        check_count++;                                                                             \
        if (!(condition)) {                                                                        \
            check_failures++;                                                                      \
            fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #condition);          \
        }                                                                                          \
    } while (0)

/* Exact float equality by bits (the law is deterministic; hand values are exact binary). */
#define CHECK_F32(actual, expected)                                                                \
    do {                                                                                           \
        const float check_a = (actual);                                                            \
        const float check_e = (expected);                                                          \
        check_count++;                                                                             \
        if (memcmp(&check_a, &check_e, sizeof check_a) != 0) {                                     \
            check_failures++;                                                                      \
            fprintf(stderr, "%s:%d: %s = %.9g, expected %.9g\n", __FILE__, __LINE__, #actual,      \
                    (double)check_a, (double)check_e);                                             \
        }                                                                                          \
    } while (0)

#define CHECK_INT(actual, expected)                                                                \
    do {                                                                                           \
        const long long check_a = (long long)(actual);                                             \
        const long long check_e = (long long)(expected);                                           \
        check_count++;                                                                             \
        if (check_a != check_e) {                                                                  \
            check_failures++;                                                                      \
            fprintf(stderr, "%s:%d: %s = %lld, expected %lld\n", __FILE__, __LINE__, #actual,      \
                    check_a, check_e);                                                             \
        }                                                                                          \
    } while (0)

static int check_report(const char *name)
{
    if (check_failures != 0) {
        fprintf(stderr, "%s: %d of %d checks FAILED\n", name, check_failures, check_count);
        return 1;
    }
    printf("%s: all %d checks passed\n", name, check_count);
    return 0;
}

#endif
