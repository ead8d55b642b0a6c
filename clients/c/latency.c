/* latency ENDPOINT [N] [KEY]: p50/p90/p99/max [ms] of N sequential queries through the C API.
 * Plain C11: timespec_get (TIME_UTC) instead of POSIX clock_gettime. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "allocsvc.h"

static const char *SOLVE =
    "{\"load\": {\"mass\": 10, \"inertia\": [[0.1,0,0],[0,0.2,0],[0,0,0.3]]},"
    " \"arms\": [{\"name\": \"left\", \"grapple\": {\"position\": [0.3,0,0]}},"
    "            {\"name\": \"right\", \"grapple\": {\"position\": [-0.3,0,0]}}]}";

static int cmp(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

int main(int argc, char **argv) {
  const char *endpoint = argc > 1 ? argv[1] : "tcp/127.0.0.1:7447";
  int n = argc > 2 ? atoi(argv[2]) : 300;
  const char *key = argc > 3 ? argv[3] : "solve";
  const char *payload = strcmp(key, "info") == 0 ? "{}" : SOLVE;
  allocsvc_client *client = allocsvc_open(endpoint, 10000);
  if (!client || n < 1) return 1;
  double *ms = malloc(sizeof(double) * (size_t)n);
  for (int i = -20; i < n; i++) {
    struct timespec t0, t1;
    char *reply = NULL;
    timespec_get(&t0, TIME_UTC);
    int status = allocsvc_query(client, key, payload, &reply);
    timespec_get(&t1, TIME_UTC);
    allocsvc_free(reply);
    if (status != ALLOCSVC_OK) return 1;
    if (i >= 0) ms[i] = (t1.tv_sec - t0.tv_sec) * 1e3 + (t1.tv_nsec - t0.tv_nsec) / 1e6;
  }
  qsort(ms, (size_t)n, sizeof *ms, cmp);
#define Q(p) ms[(int)((n - 1) * (p) + 0.5)]
  printf("c %s: n=%d p50=%.3f p90=%.3f p99=%.3f max=%.3f ms\n", key, n, Q(0.5), Q(0.9), Q(0.99), Q(1.0));
  allocsvc_close(client);
  free(ms);
  return 0;
}
