/* allocsvc C client: a C ABI over the Rust client (liballocsvc.so.0, liballocsvc.a).
 *
 * Queries go to <prefix>/<key> over Zenoh (client mode) with a timeout and retries; the request
 * is JSON text (sent byte for byte), the answer is JSON text in a malloc'd NUL-terminated string:
 * the reply when the status is ALLOCSVC_OK, otherwise an error JSON {"error": {"code", "message",
 * ...}} — the service's own error reply for ALLOCSVC_ERR_SERVICE (code invalid_json,
 * invalid_request, ...), a client-side one (code timeout, no_service, transport, bad_reply,
 * invalid_argument, internal) for the others. Free every returned string with allocsvc_free.
 *
 * A key that is not a Zenoh key expression ("a//b", a trailing '/', '?' or '#') and an endpoint
 * that is not one are ALLOCSVC_ERR_INVALID_ARGUMENT at once, never retried; only a timeout, a
 * missing service and a transport failure are retried.
 *
 * A handle may be used from several threads at once. Link: pkg-config --libs allocsvc (shared)
 * or pkg-config --libs --static allocsvc (liballocsvc.a and the system libraries it needs).
 */
#ifndef ALLOCSVC_H
#define ALLOCSVC_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The version of this header; allocsvc_version() is the library's (they match when the build
 * is consistent). The ABI changes only with the major version (SONAME liballocsvc.so.0 for 0.x). */
#define ALLOCSVC_VERSION_MAJOR 0
#define ALLOCSVC_VERSION_MINOR 1
#define ALLOCSVC_VERSION_PATCH 0
#define ALLOCSVC_VERSION "0.1.0"
/* One number to compare against: ALLOCSVC_VERSION_NUMBER >= ALLOCSVC_MAKE_VERSION(0, 1, 0). */
#define ALLOCSVC_MAKE_VERSION(major, minor, patch) ((major) * 10000L + (minor) * 100L + (patch))
#define ALLOCSVC_VERSION_NUMBER \
  ALLOCSVC_MAKE_VERSION(ALLOCSVC_VERSION_MAJOR, ALLOCSVC_VERSION_MINOR, ALLOCSVC_VERSION_PATCH)

#define ALLOCSVC_OK 0                /* *reply is the reply JSON */
#define ALLOCSVC_ERR_SERVICE 1       /* the service's error reply (whole payload refused) */
#define ALLOCSVC_ERR_TIMEOUT 2       /* no reply within the timeout, after every retry */
#define ALLOCSVC_ERR_NO_SERVICE 3    /* no allocsvc instance serves the key */
#define ALLOCSVC_ERR_TRANSPORT 4     /* Zenoh failed (connect, send) */
#define ALLOCSVC_ERR_BAD_REPLY 5     /* a reply that is not the contract's JSON (e.g. holds a NUL) */
#define ALLOCSVC_ERR_INVALID_ARGUMENT 6 /* a NULL argument, a bad key or endpoint; never retried */
#define ALLOCSVC_ERR_INTERNAL 7

typedef struct AllocsvcClient allocsvc_client;

/* Connect to endpoint (e.g. "tcp/127.0.0.1:7447"), prefix "allocsvc", 2 retries; timeout_ms is
 * the time one attempt of a query may take (0: 10 s). NULL on failure: allocsvc_last_error()
 * then says why. */
allocsvc_client *allocsvc_open(const char *endpoint, uint32_t timeout_ms);

/* The same with a prefix (NULL: "allocsvc") and a retry count; on failure returns NULL and, if
 * error_json is not NULL, sets *error_json to an error JSON to free with allocsvc_free. */
allocsvc_client *allocsvc_open_ex(const char *endpoint, const char *prefix, uint32_t timeout_ms,
                                  uint32_t retries, char **error_json);

/* The error JSON of the last allocsvc_open / allocsvc_open_ex that failed on this thread, or ""
 * if none did; owned by the library, valid until the next open on this thread. */
const char *allocsvc_last_error(void);

/* Send json to <prefix>/<key> (key "solve", "decompose", "info", ...; a key holding '/' is used
 * as is). Returns a status above and sets *reply (never NULL on return unless out of memory).
 * A reply holding a NUL byte cannot be a C string: ALLOCSVC_ERR_BAD_REPLY, never cut short
 * (allocsvc_query_len returns it whole). */
int allocsvc_query(const allocsvc_client *client, const char *key, const char *json, char **reply);

/* allocsvc_query with explicit lengths: payload is payload_len bytes (may hold NUL; NULL only
 * with payload_len 0), and *reply_len (if reply_len is not NULL) is set to the length of *reply,
 * which is still NUL-terminated. */
int allocsvc_query_len(const allocsvc_client *client, const char *key, const char *payload,
                       size_t payload_len, char **reply, size_t *reply_len);

/* Free a string returned by this library; NULL is ignored. */
void allocsvc_free(char *s);

/* Close the session and free the handle; NULL is ignored. */
void allocsvc_close(allocsvc_client *client);

/* "ok", "service_error", "timeout", ... (static, do not free). */
const char *allocsvc_status_name(int status);

/* The library's version, e.g. "0.1.0" (static). */
const char *allocsvc_version(void);

#ifdef __cplusplus
}
#endif

#endif /* ALLOCSVC_H */
