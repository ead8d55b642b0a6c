/* See json.h. Recursive descent over RFC 8259 JSON; numbers via strtod. */
#include "json.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
  const char *p;
  const char *error;
  int depth;
} parser;

static void skip_ws(parser *s) {
  while (*s->p == ' ' || *s->p == '\t' || *s->p == '\n' || *s->p == '\r') s->p++;
}

static jnode *fail(parser *s, const char *why) {
  if (!s->error) s->error = why;
  return NULL;
}

static int hex4(const char *p, unsigned *out) {
  unsigned v = 0;
  for (int i = 0; i < 4; i++) {
    char c = p[i];
    v <<= 4;
    if (c >= '0' && c <= '9') v |= (unsigned)(c - '0');
    else if (c >= 'a' && c <= 'f') v |= (unsigned)(c - 'a' + 10);
    else if (c >= 'A' && c <= 'F') v |= (unsigned)(c - 'A' + 10);
    else return 0;
  }
  *out = v;
  return 1;
}

static char *utf8(char *o, unsigned cp) {
  if (cp < 0x80) { *o++ = (char)cp; }
  else if (cp < 0x800) { *o++ = (char)(0xC0 | (cp >> 6)); *o++ = (char)(0x80 | (cp & 0x3F)); }
  else if (cp < 0x10000) {
    *o++ = (char)(0xE0 | (cp >> 12)); *o++ = (char)(0x80 | ((cp >> 6) & 0x3F));
    *o++ = (char)(0x80 | (cp & 0x3F));
  } else {
    *o++ = (char)(0xF0 | (cp >> 18)); *o++ = (char)(0x80 | ((cp >> 12) & 0x3F));
    *o++ = (char)(0x80 | ((cp >> 6) & 0x3F)); *o++ = (char)(0x80 | (cp & 0x3F));
  }
  return o;
}

static char *parse_string(parser *s) {
  /* s->p at the opening quote; the unescaped text is never longer than the escaped one. */
  const char *p = s->p + 1;
  const char *q = p;
  while (*q && *q != '"') q += (*q == '\\' && q[1]) ? 2 : 1;
  if (*q != '"') { fail(s, "unterminated string"); return NULL; }
  char *out = malloc((size_t)(q - p) + 1), *o = out;
  while (p < q) {
    if (*p != '\\') { *o++ = *p++; continue; }
    p++;
    switch (*p++) {
      case '"': *o++ = '"'; break;
      case '\\': *o++ = '\\'; break;
      case '/': *o++ = '/'; break;
      case 'b': *o++ = '\b'; break;
      case 'f': *o++ = '\f'; break;
      case 'n': *o++ = '\n'; break;
      case 'r': *o++ = '\r'; break;
      case 't': *o++ = '\t'; break;
      case 'u': {
        unsigned cp, lo;
        if (!hex4(p, &cp)) { free(out); fail(s, "bad \\u escape"); return NULL; }
        p += 4;
        if (cp >= 0xD800 && cp < 0xDC00 && p[0] == '\\' && p[1] == 'u' && hex4(p + 2, &lo) &&
            lo >= 0xDC00 && lo < 0xE000) {
          cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
          p += 6;
        }
        o = utf8(o, cp);
        break;
      }
      default: free(out); fail(s, "bad escape"); return NULL;
    }
  }
  *o = 0;
  s->p = q + 1;
  return out;
}

static jnode *parse_value(parser *s);

static jnode *new_node(jtype type, const char *start) {
  jnode *n = calloc(1, sizeof *n);
  n->type = type;
  n->start = start;
  return n;
}

static jnode *parse_container(parser *s, jtype type) {
  jnode *n = new_node(type, s->p);
  char close = type == J_ARR ? ']' : '}';
  jnode **tail = &n->child;
  s->p++;
  if (++s->depth > 200) { json_free(n); return fail(s, "too deep"); }
  skip_ws(s);
  if (*s->p == close) { s->p++; n->end = s->p; s->depth--; return n; }
  for (;;) {
    char *key = NULL;
    skip_ws(s);
    if (type == J_OBJ) {
      if (*s->p != '"') { json_free(n); return fail(s, "expected a member name"); }
      if (!(key = parse_string(s))) { json_free(n); return NULL; }
      skip_ws(s);
      if (*s->p != ':') { free(key); json_free(n); return fail(s, "expected ':'"); }
      s->p++;
    }
    jnode *child = parse_value(s);
    if (!child) { free(key); json_free(n); return NULL; }
    child->key = key;
    *tail = child;
    tail = &child->next;
    skip_ws(s);
    if (*s->p == ',') { s->p++; continue; }
    if (*s->p == close) { s->p++; break; }
    json_free(n);
    return fail(s, type == J_ARR ? "expected ',' or ']'" : "expected ',' or '}'");
  }
  n->end = s->p;
  s->depth--;
  return n;
}

static jnode *parse_value(parser *s) {
  skip_ws(s);
  const char *start = s->p;
  jnode *n;
  switch (*s->p) {
    case '{': return parse_container(s, J_OBJ);
    case '[': return parse_container(s, J_ARR);
    case '"': {
      char *str = parse_string(s);
      if (!str) return NULL;
      n = new_node(J_STR, start);
      n->string = str;
      break;
    }
    case 't': case 'f': case 'n': {
      const char *words[] = {"true", "false", "null"};
      int i = *s->p == 't' ? 0 : *s->p == 'f' ? 1 : 2;
      size_t len = strlen(words[i]);
      if (strncmp(s->p, words[i], len) != 0) return fail(s, "bad literal");
      n = new_node(i == 2 ? J_NULL : J_BOOL, start);
      n->boolean = i == 0;
      s->p += len;
      break;
    }
    default: {
      char *end;
      if (!(*s->p == '-' || (*s->p >= '0' && *s->p <= '9'))) return fail(s, "unexpected character");
      double v = strtod(s->p, &end);
      if (end == s->p) return fail(s, "bad number");
      n = new_node(J_NUM, start);
      n->number = v;
      s->p = end;
    }
  }
  n->end = s->p;
  return n;
}

jnode *json_parse(const char *text, const char **error) {
  parser s = {text, NULL, 0};
  jnode *n = parse_value(&s);
  if (n) {
    skip_ws(&s);
    if (*s.p) { json_free(n); n = fail(&s, "trailing characters"); }
  }
  if (error) *error = s.error;
  return n;
}

void json_free(jnode *n) {
  while (n) {
    jnode *next = n->next;
    json_free(n->child);
    free(n->string);
    free(n->key);
    free(n);
    n = next;
  }
}

const jnode *json_get(const jnode *o, const char *key) {
  if (!o || o->type != J_OBJ) return NULL;
  for (const jnode *c = o->child; c; c = c->next)
    if (strcmp(c->key, key) == 0) return c;
  return NULL;
}

size_t json_len(const jnode *a) {
  size_t n = 0;
  for (const jnode *c = a ? a->child : NULL; c; c = c->next) n++;
  return n;
}

static const char *type_name(jtype t) {
  static const char *names[] = {"null", "boolean", "number", "string", "array", "object"};
  return names[t];
}

static int match_at(const jnode *e, const jnode *a, double tol, char *path, size_t plen, char *why,
                    size_t n) {
  const char *where = *path ? path : "/";
  if (e->type != a->type) {
    snprintf(why, n, "%s: expected %s, got %s", where, type_name(e->type), type_name(a->type));
    return 0;
  }
  switch (e->type) {
    case J_NULL: return 1;
    case J_BOOL:
      if (e->boolean == a->boolean) return 1;
      snprintf(why, n, "%s: expected %s", where, e->boolean ? "true" : "false");
      return 0;
    case J_NUM:
      if (fabs(e->number - a->number) <= tol) return 1;
      snprintf(why, n, "%s: expected %.17g +- %g, got %.17g", where, e->number, tol, a->number);
      return 0;
    case J_STR:
      if (strcmp(e->string, a->string) == 0) return 1;
      snprintf(why, n, "%s: expected \"%s\", got \"%s\"", where, e->string, a->string);
      return 0;
    case J_ARR: {
      if (json_len(e) != json_len(a)) {
        snprintf(why, n, "%s: expected %zu items, got %zu", where, json_len(e), json_len(a));
        return 0;
      }
      size_t i = 0, len = strlen(path);
      for (const jnode *x = e->child, *y = a->child; x; x = x->next, y = y->next, i++) {
        snprintf(path + len, plen - len, "/%zu", i);
        if (!match_at(x, y, tol, path, plen, why, n)) return 0;
      }
      path[len] = 0;
      return 1;
    }
    case J_OBJ: {
      size_t len = strlen(path);
      for (const jnode *x = e->child; x; x = x->next) {
        const jnode *y = json_get(a, x->key);
        if (!y) {
          snprintf(why, n, "%s: missing key \"%s\"", where, x->key);
          return 0;
        }
        snprintf(path + len, plen - len, "/%s", x->key);
        if (!match_at(x, y, tol, path, plen, why, n)) return 0;
      }
      path[len] = 0;
      return 1;
    }
  }
  return 0;
}

int json_match(const jnode *expected, const jnode *actual, double tolerance, char *why, size_t n) {
  char path[1024] = "";
  if (n) why[0] = 0;
  return match_at(expected, actual, tolerance, path, sizeof path, why, n);
}
