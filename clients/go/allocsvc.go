// Package allocsvc is a Go client for allocsvc over cgo and liballocsvc.so (clients/c).
//
// Build with the library's directory in CGO_LDFLAGS, e.g.
//
//	CGO_LDFLAGS="-L$LIB -Wl,-rpath,$LIB" go build ./...
//
// (clients/build.sh go does it).
package allocsvc

/*
#cgo CFLAGS: -I${SRCDIR}/../c/include
#cgo LDFLAGS: -lallocsvc
#include <stdlib.h>
#include "allocsvc.h"
*/
import "C"

import (
	"encoding/json"
	"fmt"
	"unsafe"
)

// Status codes of allocsvc.h.
const (
	OK            = int(C.ALLOCSVC_OK)
	ErrService    = int(C.ALLOCSVC_ERR_SERVICE)
	ErrTimeout    = int(C.ALLOCSVC_ERR_TIMEOUT)
	ErrNoService  = int(C.ALLOCSVC_ERR_NO_SERVICE)
	ErrTransport  = int(C.ALLOCSVC_ERR_TRANSPORT)
	ErrBadReply   = int(C.ALLOCSVC_ERR_BAD_REPLY)
	ErrInvalidArg = int(C.ALLOCSVC_ERR_INVALID_ARGUMENT)
	ErrInternal   = int(C.ALLOCSVC_ERR_INTERNAL)
)

// ErrorBody is the "error" object: the service's code (invalid_json, invalid_request, ...) or a
// client-side one (timeout, no_service, transport, bad_reply, invalid_argument).
type ErrorBody struct {
	Code    string `json:"code"`
	Message string `json:"message"`
	Path    string `json:"path,omitempty"`
	Index   *int   `json:"index,omitempty"`
}

// Error is a query that produced no reply: Status is one of the codes above.
type Error struct {
	Status int
	Body   ErrorBody
}

func (e *Error) Error() string { return fmt.Sprintf("%s: %s", e.Body.Code, e.Body.Message) }

// Client is a session to allocsvc; safe for concurrent use.
type Client struct{ handle *C.allocsvc_client }

// Open connects to endpoint (e.g. "tcp/127.0.0.1:7447"); timeoutMs bounds one attempt of a
// query (0: 10 s); prefix "" means "allocsvc".
func Open(endpoint, prefix string, timeoutMs, retries uint32) (*Client, error) {
	cEndpoint := C.CString(endpoint)
	defer C.free(unsafe.Pointer(cEndpoint))
	var cPrefix *C.char
	if prefix != "" {
		cPrefix = C.CString(prefix)
		defer C.free(unsafe.Pointer(cPrefix))
	}
	var cErr *C.char
	handle := C.allocsvc_open_ex(cEndpoint, cPrefix, C.uint32_t(timeoutMs), C.uint32_t(retries), &cErr)
	if handle == nil {
		defer C.allocsvc_free(cErr)
		return nil, parseError(ErrTransport, C.GoString(cErr))
	}
	return &Client{handle}, nil
}

func parseError(status int, text string) *Error {
	var wrapped struct{ Error ErrorBody }
	if json.Unmarshal([]byte(text), &wrapped) != nil || wrapped.Error.Code == "" {
		wrapped.Error = ErrorBody{Code: "bad_reply", Message: text}
	}
	return &Error{status, wrapped.Error}
}

// QueryRaw sends payload (JSON text) to <prefix>/<key>: the reply text, or an *Error.
func (c *Client) QueryRaw(key, payload string) (string, error) {
	cKey, cPayload := C.CString(key), C.CString(payload)
	defer C.free(unsafe.Pointer(cKey))
	defer C.free(unsafe.Pointer(cPayload))
	var reply *C.char
	status := int(C.allocsvc_query(c.handle, cKey, cPayload, &reply))
	defer C.allocsvc_free(reply)
	text := C.GoString(reply)
	if status != OK {
		return "", parseError(status, text)
	}
	return text, nil
}

// Query marshals request, sends it to key and unmarshals the reply into reply.
func (c *Client) Query(key string, request, reply any) error {
	payload, err := json.Marshal(request)
	if err != nil {
		return err
	}
	text, err := c.QueryRaw(key, string(payload))
	if err != nil {
		return err
	}
	return json.Unmarshal([]byte(text), reply)
}

// Close ends the session.
func (c *Client) Close() {
	C.allocsvc_close(c.handle)
	c.handle = nil
}
