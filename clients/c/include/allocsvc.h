/* allocsvc C client: a C ABI over the Rust client (liballocsvc.so).
 *
 * Queries go to <prefix>/<key> over Zenoh (client mode) with a timeout and retries; the request
 * is JSON text (sent byte for byte), the answer is JSON text in a malloc'd NUL-terminated string:
 * the reply when the status is ALLOCSVC_OK, otherwise an error JSON {"error": {"code", "message",
 * ...}} — the service's own error reply for ALLOCSVC_ERR_SERVICE (code invalid_json,
 * invalid_request, ...), a client-side one (code timeout, no_service, transport, bad_reply,
 * invalid_argument) for the others. Free every returned string with allocsvc_free (or free).
 *
 * A handle may be used from several threads at once.
 */
#ifndef ALLOCSVC_H
#define ALLOCSVC_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define ALLOCSVC_OK 0                /* *reply is the reply JSON */
#define ALLOCSVC_ERR_SERVICE 1       /* the service's error reply (whole payload refused) */
#define ALLOCSVC_ERR_TIMEOUT 2       /* no reply within the timeout, after every retry */
#define ALLOCSVC_ERR_NO_SERVICE 3    /* no allocsvc instance serves the key */
#define ALLOCSVC_ERR_TRANSPORT 4     /* Zenoh failed (connect, send) */
#define ALLOCSVC_ERR_BAD_REPLY 5     /* a reply that is not the contract's JSON */
#define ALLOCSVC_ERR_INVALID_ARGUMENT 6
#define ALLOCSVC_ERR_INTERNAL 7

typedef struct AllocsvcClient allocsvc_client;

/* Connect to endpoint (e.g. "tcp/127.0.0.1:7447"), prefix "allocsvc", 2 retries; timeout_ms is
 * the time one attempt of a query may take (0: 10 s). NULL if the endpoint is unreachable. */
allocsvc_client *allocsvc_open(const char *endpoint, uint32_t timeout_ms);

/* The same with a prefix (NULL: "allocsvc") and a retry count; on failure returns NULL and, if
 * error_json is not NULL, sets *error_json to an error JSON to free with allocsvc_free. */
allocsvc_client *allocsvc_open_ex(const char *endpoint, const char *prefix, uint32_t timeout_ms,
                                  uint32_t retries, char **error_json);

/* Send json to <prefix>/<key> (key "solve", "decompose", "info", ...; a key holding '/' is used
 * as is). Returns a status above and sets *reply (never NULL on return unless out of memory). */
int allocsvc_query(const allocsvc_client *client, const char *key, const char *json, char **reply);

/* Free a string returned by this library; NULL is ignored. */
void allocsvc_free(char *s);

/* Close the session and free the handle; NULL is ignored. */
void allocsvc_close(allocsvc_client *client);

/* "ok", "service_error", "timeout", ... (static, do not free). */
const char *allocsvc_status_name(int status);

/* The library's version (static). */
const char *allocsvc_version(void);

#ifdef __cplusplus
}
#endif

#endif /* ALLOCSVC_H */
