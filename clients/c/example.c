/* allocsvc from C: two arms share a 10 kg load; print the reply.
 * Build: cc example.c $(pkg-config --cflags --libs allocsvc) (or clients/build.sh c).
 * Run: ./example tcp/127.0.0.1:7447 */
#include <stdio.h>

#include "allocsvc.h"

int main(int argc, char **argv) {
  allocsvc_client *client = allocsvc_open(argc > 1 ? argv[1] : "tcp/127.0.0.1:7447", 5000);
  if (!client) {
    fprintf(stderr, "%s\n", allocsvc_last_error());
    return 1;
  }
  char *reply = NULL;
  int status = allocsvc_query(client, "solve",
      "{\"load\": {\"mass\": 10, \"inertia\": [[0.1,0,0],[0,0.2,0],[0,0,0.3]]},"
      " \"arms\": [{\"name\": \"left\", \"grapple\": {\"position\": [0.3,0,0]}},"
      "            {\"name\": \"right\", \"grapple\": {\"position\": [-0.3,0,0]}}]}",
      &reply);
  printf("%s: %s\n", allocsvc_status_name(status), reply);
  allocsvc_free(reply);
  allocsvc_close(client);
  return status == ALLOCSVC_OK ? 0 : 1;
}
