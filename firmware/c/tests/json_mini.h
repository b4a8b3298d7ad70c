/* A tiny JSON reader for the test-vector file (objects, arrays, strings, numbers, true/false/
 * null). Test code only (allocates with malloc; free the tree with json_free). */
#ifndef STEWART_JSON_MINI_H
#define STEWART_JSON_MINI_H

#include <stddef.h>

typedef enum { JSON_NULL, JSON_BOOL, JSON_NUMBER, JSON_STRING, JSON_ARRAY, JSON_OBJECT } json_kind;

typedef struct json_value {
    json_kind kind;
    double number;           /* JSON_NUMBER, JSON_BOOL (0/1) */
    char *string;            /* JSON_STRING (NUL-terminated, escapes resolved) */
    size_t count;            /* JSON_ARRAY / JSON_OBJECT */
    char **keys;             /* JSON_OBJECT */
    struct json_value **items;
} json_value;

/* Parses `text`; NULL on a syntax error (with `*error_offset` set). */
json_value *json_parse(const char *text, size_t *error_offset);
/* Member `key` of an object, NULL when absent or not an object. */
const json_value *json_get(const json_value *object, const char *key);
/* Frees a parsed tree. */
void json_free(json_value *value);
/* Reads a whole file into a NUL-terminated buffer; NULL on error. */
char *json_read_file(const char *path);

#endif
