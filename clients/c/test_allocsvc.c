/* C API test against a live service: ./test_allocsvc ENDPOINT
 * Solves the paper's 6-D example (two arms at the CoM, C_1 = I, C_2 = 2 I: arm 1 takes 2/3 of h),
 * checks the numbers, then checks the error statuses (invalid_json, invalid_request, no_service,
 * a bad endpoint). Prints "N passed, M failed". */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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

  status = allocsvc_query(NULL, "solve", "{}", &reply);
  check(status == ALLOCSVC_ERR_INVALID_ARGUMENT, "NULL client", reply);
  allocsvc_free(reply);
  allocsvc_close(client);

  char *err = NULL;
  allocsvc_client *none = allocsvc_open_ex("tcp/127.0.0.1:1", NULL, 1000, 0, &err);
  tree = json_parse(err ? err : "", NULL);
  check(none == NULL && strcmp(error_code(tree), "transport") == 0, "unreachable endpoint", err);
  json_free(tree);
  allocsvc_free(err);

  printf("%d passed, %d failed\n", passed, failed);
  return failed ? 1 : 0;
}
