/* allocsvc_vectors_c ENDPOINT [DIR]: the shared vectors through the C API (allocsvc.h), the
 * matching rule in C (json.c). Prints FAIL lines, then "c: N passed, M failed"; exit 0 only if
 * none failed. Keys the service does not list in info.keys are skipped (motion/plan later). */
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "allocsvc.h"
#include "json.h"

static char *read_file(const char *path) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  long n = ftell(f);
  fseek(f, 0, SEEK_SET);
  char *buf = malloc((size_t)n + 1);
  size_t got = fread(buf, 1, (size_t)n, f);
  buf[got] = 0;
  fclose(f);
  return buf;
}

/* strdup is POSIX, not C11: a copy of s that the caller frees. */
static char *copy_string(const char *s) {
  size_t len = strlen(s);
  char *out = malloc(len + 1);
  if (out) memcpy(out, s, len + 1);
  return out;
}

static int cmp(const void *a, const void *b) {
  return strcmp(*(char *const *)a, *(char *const *)b);
}

static char *copy_span(const jnode *n) {
  size_t len = (size_t)(n->end - n->start);
  char *s = malloc(len + 1);
  memcpy(s, n->start, len);
  s[len] = 0;
  return s;
}

/* 1 if the service serves prefix/key per its info reply (or info could not be read). */
static int served(const jnode *keys, const char *key) {
  if (!keys) return 1;
  for (const jnode *k = keys->child; k; k = k->next) {
    const char *slash = k->type == J_STR ? strrchr(k->string, '/') : NULL;
    if (slash && strcmp(slash + 1, key) == 0) return 1;
  }
  return 0;
}

int main(int argc, char **argv) {
  const char *endpoint = argc > 1 ? argv[1] : getenv("ALLOCSVC_CONNECT");
  const char *dir = argc > 2 ? argv[2] : getenv("ALLOCSVC_VECTORS");
  if (!endpoint || !dir) {
    fprintf(stderr, "usage: allocsvc_vectors_c ENDPOINT DIR (or ALLOCSVC_CONNECT, ALLOCSVC_VECTORS)\n");
    return 2;
  }
  char *err = NULL;
  allocsvc_client *client = allocsvc_open_ex(endpoint, getenv("ALLOCSVC_PREFIX"), 10000, 2, &err);
  if (!client) {
    fprintf(stderr, "allocsvc_vectors_c: %s\n", err ? err : "cannot open");
    printf("c: 0 passed, 1 failed\n");
    return 1;
  }
  char *info = NULL;
  jnode *info_tree = NULL;
  if (allocsvc_query(client, "info", "{}", &info) == ALLOCSVC_OK) info_tree = json_parse(info, NULL);
  const jnode *keys = json_get(info_tree, "keys");

  DIR *d = opendir(dir);
  if (!d) { perror(dir); return 2; }
  char *names[256];
  size_t count = 0;
  struct dirent *e;
  while ((e = readdir(d)) && count < 256) {
    size_t len = strlen(e->d_name);
    if (len > 5 && strcmp(e->d_name + len - 5, ".json") == 0) names[count++] = copy_string(e->d_name);
  }
  closedir(d);
  qsort(names, count, sizeof *names, cmp);

  int passed = 0, failed = 0, skipped = 0;
  for (size_t i = 0; i < count; i++) {
    char path[4096];
    snprintf(path, sizeof path, "%s/%s", dir, names[i]);
    char *text = read_file(path);
    const char *perr = NULL;
    jnode *file = text ? json_parse(text, &perr) : NULL;
    if (!file) {
      printf("FAIL %s: cannot read (%s)\n", path, perr ? perr : "io");
      failed++;
      free(text);
      continue;
    }
    names[i][strlen(names[i]) - 5] = 0; /* the stem */
    const jnode *file_key = json_get(file, "key");
    size_t index = 0;
    for (const jnode *c = json_get(file, "cases")->child; c; c = c->next, index++) {
      const jnode *k = json_get(c, "key");
      const char *key = (k ? k : file_key)->string;
      if (!served(keys, key)) { skipped++; continue; }
      const jnode *raw = json_get(c, "raw_payload");
      char *payload = raw ? copy_string(raw->string) : copy_span(json_get(c, "request"));
      const jnode *tol = json_get(c, "tolerance");
      double tolerance = tol ? tol->number : 1e-9;
      const jnode *expect = json_get(c, "expect");
      const jnode *want_error = json_get(expect, "error");
      char *reply = NULL, why[2048] = "";
      int status = allocsvc_query(client, key, payload, &reply);
      jnode *got = reply ? json_parse(reply, NULL) : NULL;
      int ok = 0;
      if (!got) {
        snprintf(why, sizeof why, "status %s, reply not JSON", allocsvc_status_name(status));
      } else if (want_error) {
        const jnode *code = json_get(json_get(got, "error"), "code");
        ok = status == ALLOCSVC_ERR_SERVICE && code && code->type == J_STR &&
             strcmp(code->string, want_error->string) == 0;
        if (!ok) snprintf(why, sizeof why, "expected error %s, got status %s: %.200s",
                          want_error->string, allocsvc_status_name(status), reply);
      } else if (status != ALLOCSVC_OK) {
        snprintf(why, sizeof why, "expected a reply, got status %s: %.200s",
                 allocsvc_status_name(status), reply);
      } else {
        ok = json_match(json_get(expect, "reply"), got, tolerance, why, sizeof why);
      }
      if (ok) {
        passed++;
      } else {
        failed++;
        printf("FAIL %s[%zu] %s: %s\n", names[i], index, json_get(c, "description")->string, why);
      }
      json_free(got);
      allocsvc_free(reply);
      free(payload);
    }
    json_free(file);
    free(text);
    free(names[i]);
  }
  json_free(info_tree);
  allocsvc_free(info);
  allocsvc_close(client);
  if (skipped)
    printf("c: %d passed, %d failed, %d skipped\n", passed, failed, skipped);
  else
    printf("c: %d passed, %d failed\n", passed, failed);
  return failed == 0 && passed > 0 ? 0 : 1;
}
