/* A small JSON reader for the C tests: parse to a tree that remembers each value's text span
 * (so a vector's "request" can be sent as the exact text of the file). Not part of the API. */
#ifndef ALLOCSVC_TEST_JSON_H
#define ALLOCSVC_TEST_JSON_H

#include <stddef.h>

typedef enum { J_NULL, J_BOOL, J_NUM, J_STR, J_ARR, J_OBJ } jtype;

typedef struct jnode {
  jtype type;
  int boolean;
  double number;
  char *string;       /* J_STR: unescaped UTF-8 */
  char *key;          /* member name when inside an object */
  struct jnode *child; /* first element / member */
  struct jnode *next;  /* next sibling */
  const char *start;   /* the value's text span in the source */
  const char *end;
} jnode;

/* Parse text (NUL-terminated); NULL on a syntax error (then *error says where). */
jnode *json_parse(const char *text, const char **error);
void json_free(jnode *node);
const jnode *json_get(const jnode *object, const char *key);
size_t json_len(const jnode *array);
/* The vectors' matching rule (schemas/vectors.schema.json): 1 if actual matches expected; else 0
 * and why[] (size n) tells where. */
int json_match(const jnode *expected, const jnode *actual, double tolerance, char *why, size_t n);

#endif
