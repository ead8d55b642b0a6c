/* C API test against a live service: ./test_allocsvc ENDPOINT [NUL_ENDPOINT]
 * Solves the paper's 6-D example (two arms at the CoM, C_1 = I, C_2 = 2 I: arm 1 takes 2/3 of h),
 * checks the numbers, then checks the error statuses (invalid_json, invalid_request, no_service,
 * invalid keys, bad and unreachable endpoints, a payload holding a NUL). With NUL_ENDPOINT (a
 * Zenoh peer whose key allocsvc/nul replies with bytes holding a NUL) also checks that such a
 * reply is refused by allocsvc_query and returned whole by allocsvc_query_len.
 * Prints "N passed, M failed". */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <threads.h>

#include "allocsvc.h"
#include "json.h"

static int passed, failed;

static void check(int ok, const char *what, const char *detail) {
  if (ok) {
    passed++;
  } else {
    failed++;
    printf("FAIL %s: %.300s\n", what, detail ? detail : "");
  }
}

/* 1 if text reads as words: no Rust Debug output, no source path of the cargo registry. */
static int plain(const char *text) {
  static const char *leaks[] = {".rs:", "/.cargo/", "Json5Err", "Message {", "Single("};
  for (size_t i = 0; i < sizeof leaks / sizeof *leaks; i++)
    if (strstr(text ? text : "", leaks[i])) return 0;
  return 1;
}

/* One handle, 8 threads, 25 solves each: every reply is the solve's (checked by its id). */
enum { THREADS = 8, PER_THREAD = 25 };
static const allocsvc_client *shared_client;

static int solve_many(void *arg) {
  int thread = *(const int *)arg, good = 0;
  for (int i = 0; i < PER_THREAD; i++) {
    char request[256], id[32];
    snprintf(id, sizeof id, "\"id\":\"t%d-%d\"", thread, i);
    snprintf(request, sizeof request,
             "{%s, \"load\": {\"mass\": 1, \"inertia\": [[1,0,0],[0,1,0],[0,0,1]]},"
             " \"arms\": [{\"name\": \"a\", \"grapple\": {}}]}", id);
    char *reply = NULL;
    int status = allocsvc_query(shared_client, "solve", request, &reply);
    if (status == ALLOCSVC_OK && strstr(reply, id)) good++;
    allocsvc_free(reply);
  }
  return good;
}

static const char *error_code(const jnode *reply) {
  const jnode *code = json_get(json_get(reply, "error"), "code");
  return code && code->type == J_STR ? code->string : "";
}

int main(int argc, char **argv) {
  const char *endpoint = argc > 1 ? argv[1] : getenv("ALLOCSVC_CONNECT");
  if (!endpoint) { fprintf(stderr, "usage: test_allocsvc ENDPOINT\n"); return 2; }
  allocsvc_client *client = allocsvc_open(endpoint, 10000);
  check(client != NULL, "open", endpoint);
  if (!client) { printf("%d passed, %d failed\n", passed, failed); return 1; }

  /* h = m (a - g) = 10 * 9.81 up; both arms at the CoM: forces 2/3 h and 1/3 h. */
  char *reply = NULL;
  int status = allocsvc_query(client, "solve",
      "{\"id\": 7, \"load\": {\"mass\": 10, \"inertia\": [[1,0,0],[0,1,0],[0,0,1]]},"
      " \"arms\": [{\"name\": \"a\", \"grapple\": {}, \"cost\": {\"weight\": 1}},"
      "            {\"name\": \"b\", \"grapple\": {}, \"cost\": {\"weight\": 2}}]}", &reply);
  jnode *tree = json_parse(reply, NULL);
  check(status == ALLOCSVC_OK && tree, "solve status", reply);
  const jnode *arms = json_get(tree, "arms");
  check(json_len(arms) == 2, "two arms", reply);
  if (json_len(arms) == 2) {
    const jnode *fa = json_get(arms->child, "force"), *fb = json_get(arms->child->next, "force");
    double za = fa && json_len(fa) == 3 ? fa->child->next->next->number : NAN;
    double zb = fb && json_len(fb) == 3 ? fb->child->next->next->number : NAN;
    check(fabs(za - 98.1 * 2 / 3) < 1e-9, "arm a takes 2/3 of m g", reply);
    check(fabs(zb - 98.1 / 3) < 1e-9, "arm b takes 1/3 of m g", reply);
  }
  const jnode *id = json_get(tree, "id");
  check(id && id->type == J_NUM && id->number == 7, "id echoed", reply);
  json_free(tree);
  allocsvc_free(reply);

  status = allocsvc_query(client, "solve", "{\"load\": ", &reply);
  tree = json_parse(reply, NULL);
  check(status == ALLOCSVC_ERR_SERVICE && strcmp(error_code(tree), "invalid_json") == 0,
        "invalid_json", reply);
  json_free(tree);
  allocsvc_free(reply);

  status = allocsvc_query(client, "solve", "{\"load\": {}, \"arms\": [], \"colour\": 1}", &reply);
  tree = json_parse(reply, NULL);
  check(status == ALLOCSVC_ERR_SERVICE && strcmp(error_code(tree), "invalid_request") == 0,
        "invalid_request", reply);
  json_free(tree);
  allocsvc_free(reply);

  status = allocsvc_query(client, "no_such_operation", "{}", &reply);
  tree = json_parse(reply, NULL);
  check(status == ALLOCSVC_ERR_NO_SERVICE && strcmp(error_code(tree), "no_service") == 0,
        "no_service", reply);
  json_free(tree);
  allocsvc_free(reply);

  /* Keys that are not key expressions: refused at once (with 2 retries a retried failure
   * would sleep 0.1 + 0.2 s), never sent. */
  static const char *bad_keys[][2] = {{"a//b", "empty chunks"}, {"allocsvc/solve?x", "forbidden"},
                                      {"allocsvc/", "trailing slashes"}};
  for (size_t i = 0; i < sizeof bad_keys / sizeof *bad_keys; i++) {
    status = allocsvc_query(client, bad_keys[i][0], "{}", &reply);
    tree = json_parse(reply, NULL);
    check(status == ALLOCSVC_ERR_INVALID_ARGUMENT && strcmp(error_code(tree), "invalid_argument") == 0 &&
              strstr(reply, bad_keys[i][1]) && plain(reply),
          bad_keys[i][0], reply);
    json_free(tree);
    allocsvc_free(reply);
  }

  /* A payload holding a NUL reaches the service whole: not JSON. */
  static const char nul_payload[] = "{\"load\": \0}";
  size_t reply_len = 0;
  status = allocsvc_query_len(client, "solve", nul_payload, sizeof nul_payload - 1, &reply, &reply_len);
  tree = json_parse(reply, NULL);
  check(status == ALLOCSVC_ERR_SERVICE && strcmp(error_code(tree), "invalid_json") == 0 &&
            reply_len == strlen(reply),
        "payload with a NUL is invalid_json", reply);
  json_free(tree);
  allocsvc_free(reply);

  shared_client = client;
  thrd_t threads[THREADS];
  int numbers[THREADS], good = 0, started = 0;
  for (int t = 0; t < THREADS; t++) {
    numbers[t] = t;
    if (thrd_create(&threads[t], solve_many, &numbers[t]) == thrd_success) started++;
  }
  for (int t = 0; t < started; t++) {
    int result = 0;
    thrd_join(threads[t], &result);
    good += result;
  }
  check(started == THREADS && good == THREADS * PER_THREAD, "8 threads on one handle", NULL);

  status = allocsvc_query(NULL, "solve", "{}", &reply);
  check(status == ALLOCSVC_ERR_INVALID_ARGUMENT, "NULL client", reply);
  allocsvc_free(reply);
  allocsvc_close(client);

  char *err = NULL;
  allocsvc_client *none = allocsvc_open_ex("tcp/127.0.0.1:1", NULL, 1000, 0, &err);
  tree = json_parse(err ? err : "", NULL);
  check(none == NULL && strcmp(error_code(tree), "transport") == 0 && plain(err),
        "unreachable endpoint", err);
  check(strcmp(allocsvc_last_error(), err ? err : "") == 0, "last error of open_ex", allocsvc_last_error());
  json_free(tree);
  allocsvc_free(err);

  none = allocsvc_open("foo", 1000);
  const char *why = allocsvc_last_error();
  tree = json_parse(why, NULL);
  check(none == NULL && strcmp(error_code(tree), "invalid_argument") == 0 &&
            strstr(why, "expected <protocol>/<address>") && plain(why),
        "allocsvc_open says why", why);
  json_free(tree);

  check(strcmp(allocsvc_version(), ALLOCSVC_VERSION) == 0, "library and header versions", allocsvc_version());

  if (argc > 2) {
    allocsvc_client *foreign = allocsvc_open(argv[2], 10000);
    check(foreign != NULL, "open NUL_ENDPOINT", allocsvc_last_error());
    if (foreign) {
      status = allocsvc_query(foreign, "nul", "{}", &reply);
      tree = json_parse(reply, NULL);
      check(status == ALLOCSVC_ERR_BAD_REPLY && strcmp(error_code(tree), "bad_reply") == 0 &&
                strstr(reply, "NUL byte at offset"),
            "a reply with a NUL is refused, not cut", reply);
      json_free(tree);
      allocsvc_free(reply);
      status = allocsvc_query_len(foreign, "nul", "{}", 2, &reply, &reply_len);
      check(status == ALLOCSVC_OK && reply_len == 10 && memcmp(reply, "{\"a\": \"\0\"}", 10) == 0,
            "allocsvc_query_len returns it whole", reply);
      allocsvc_free(reply);
      allocsvc_close(foreign);
    }
  }

  printf("%d passed, %d failed\n", passed, failed);
  return failed ? 1 : 0;
}
