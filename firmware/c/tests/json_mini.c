/* A tiny recursive-descent JSON reader (RFC 8259 subset: \uXXXX escapes of the BMP). */
#include "json_mini.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    const char *text;
    size_t pos;
    int failed;
} parser;

static json_value *parse_value(parser *p);

static void skip_space(parser *p)
{
    while (p->text[p->pos] == ' ' || p->text[p->pos] == '\n' || p->text[p->pos] == '\r' ||
           p->text[p->pos] == '\t') {
        p->pos++;
    }
}

static json_value *new_value(json_kind kind)
{
    json_value *value = calloc(1, sizeof *value);
    if (value == NULL) {
        abort();
    }
    value->kind = kind;
    return value;
}

static void append(json_value *container, char *key, json_value *item)
{
    container->items = realloc(container->items, (container->count + 1) * sizeof *container->items);
    if (container->kind == JSON_OBJECT) {
        container->keys = realloc(container->keys, (container->count + 1) * sizeof *container->keys);
        container->keys[container->count] = key;
    }
    container->items[container->count++] = item;
}

static char *parse_string_raw(parser *p)
{
    size_t capacity = 16;
    size_t len = 0;
    char *out = malloc(capacity);
    if (p->text[p->pos] != '"') {
        p->failed = 1;
        return out;
    }
    p->pos++;
    for (;;) {
        char c = p->text[p->pos++];
        unsigned code = 0;
        if (c == '\0') {
            p->failed = 1;
            break;
        }
        if (c == '"') {
            break;
        }
        if (len + 4 >= capacity) {
            capacity *= 2;
            out = realloc(out, capacity);
        }
        if (c != '\\') {
            out[len++] = c;
            continue;
        }
        c = p->text[p->pos++];
        switch (c) {
        case '"': case '\\': case '/': out[len++] = c; break;
        case 'b': out[len++] = '\b'; break;
        case 'f': out[len++] = '\f'; break;
        case 'n': out[len++] = '\n'; break;
        case 'r': out[len++] = '\r'; break;
        case 't': out[len++] = '\t'; break;
        case 'u':
            if (sscanf(p->text + p->pos, "%4x", &code) != 1) {
                p->failed = 1;
                return out;
            }
            p->pos += 4;
            if (code < 0x80) {
                out[len++] = (char)code;
            } else if (code < 0x800) {
                out[len++] = (char)(0xC0 | (code >> 6));
                out[len++] = (char)(0x80 | (code & 0x3F));
            } else {
                out[len++] = (char)(0xE0 | (code >> 12));
                out[len++] = (char)(0x80 | ((code >> 6) & 0x3F));
                out[len++] = (char)(0x80 | (code & 0x3F));
            }
            break;
        default:
            p->failed = 1;
            return out;
        }
    }
    out[len] = '\0';
    return out;
}

static json_value *parse_value(parser *p)
{
    json_value *value;
    skip_space(p);
    switch (p->text[p->pos]) {
    case '{':
        value = new_value(JSON_OBJECT);
        p->pos++;
        skip_space(p);
        if (p->text[p->pos] == '}') {
            p->pos++;
            return value;
        }
        while (!p->failed) {
            char *key;
            skip_space(p);
            key = parse_string_raw(p);
            skip_space(p);
            if (p->text[p->pos] != ':') {
                free(key);
                p->failed = 1;
                break;
            }
            p->pos++;
            append(value, key, parse_value(p));
            skip_space(p);
            if (p->text[p->pos] == ',') {
                p->pos++;
            } else if (p->text[p->pos] == '}') {
                p->pos++;
                break;
            } else {
                p->failed = 1;
            }
        }
        return value;
    case '[':
        value = new_value(JSON_ARRAY);
        p->pos++;
        skip_space(p);
        if (p->text[p->pos] == ']') {
            p->pos++;
            return value;
        }
        while (!p->failed) {
            append(value, NULL, parse_value(p));
            skip_space(p);
            if (p->text[p->pos] == ',') {
                p->pos++;
            } else if (p->text[p->pos] == ']') {
                p->pos++;
                break;
            } else {
                p->failed = 1;
            }
        }
        return value;
    case '"':
        value = new_value(JSON_STRING);
        value->string = parse_string_raw(p);
        return value;
    case 't':
    case 'f':
    case 'n': {
        static const struct { const char *word; json_kind kind; double number; } words[] = {
            {"true", JSON_BOOL, 1.0}, {"false", JSON_BOOL, 0.0}, {"null", JSON_NULL, 0.0}};
        size_t i;
        for (i = 0; i < 3; i++) {
            size_t n = strlen(words[i].word);
            if (strncmp(p->text + p->pos, words[i].word, n) == 0) {
                value = new_value(words[i].kind);
                value->number = words[i].number;
                p->pos += n;
                return value;
            }
        }
        p->failed = 1;
        return new_value(JSON_NULL);
    }
    default: {
        char *end;
        value = new_value(JSON_NUMBER);
        value->number = strtod(p->text + p->pos, &end);
        if (end == p->text + p->pos) {
            p->failed = 1;
        }
        p->pos = (size_t)(end - p->text);
        return value;
    }
    }
}

json_value *json_parse(const char *text, size_t *error_offset)
{
    parser p;
    json_value *value;
    p.text = text;
    p.pos = 0;
    p.failed = 0;
    value = parse_value(&p);
    skip_space(&p);
    if (p.failed || p.text[p.pos] != '\0') {
        *error_offset = p.pos;
        json_free(value);
        return NULL;
    }
    return value;
}

const json_value *json_get(const json_value *object, const char *key)
{
    size_t i;
    if (object == NULL || object->kind != JSON_OBJECT) {
        return NULL;
    }
    for (i = 0; i < object->count; i++) {
        if (strcmp(object->keys[i], key) == 0) {
            return object->items[i];
        }
    }
    return NULL;
}

char *json_read_file(const char *path)
{
    FILE *file = fopen(path, "rb");
    long size;
    char *text;
    if (file == NULL) {
        return NULL;
    }
    fseek(file, 0, SEEK_END);
    size = ftell(file);
    fseek(file, 0, SEEK_SET);
    text = malloc((size_t)size + 1);
    if (text == NULL || fread(text, 1, (size_t)size, file) != (size_t)size) {
        fclose(file);
        free(text);
        return NULL;
    }
    text[size] = '\0';
    fclose(file);
    return text;
}

void json_free(json_value *value)
{
    size_t i;
    if (value == NULL) {
        return;
    }
    for (i = 0; i < value->count; i++) {
        json_free(value->items[i]);
        if (value->keys != NULL) {
            free(value->keys[i]);
        }
    }
    free(value->items);
    free(value->keys);
    free(value->string);
    free(value);
}
