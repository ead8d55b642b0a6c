package allocsvc

/*
#include "allocsvc.h"
*/
import "C"

import (
	"encoding/json"
	"errors"
	"fmt"
)

// The statuses of allocsvc.h.
const (
	statusOK              = int(C.ALLOCSVC_OK)
	statusService         = int(C.ALLOCSVC_ERR_SERVICE)
	statusTimeout         = int(C.ALLOCSVC_ERR_TIMEOUT)
	statusNoService       = int(C.ALLOCSVC_ERR_NO_SERVICE)
	statusTransport       = int(C.ALLOCSVC_ERR_TRANSPORT)
	statusBadReply        = int(C.ALLOCSVC_ERR_BAD_REPLY)
	statusInvalidArgument = int(C.ALLOCSVC_ERR_INVALID_ARGUMENT)
	statusInternal        = int(C.ALLOCSVC_ERR_INTERNAL)
)

// Error values to test with errors.Is. The first group says where a query failed; the second
// is the service's own error code (the contract's closed list), for an error reply.
var (
	ErrService         = errors.New("allocsvc: the service refused the payload")
	ErrTimeout         = errors.New("allocsvc: no reply within the timeout")
	ErrNoService       = errors.New("allocsvc: no service answered")
	ErrTransport       = errors.New("allocsvc: transport failure")
	ErrBadReply        = errors.New("allocsvc: a reply that is not the contract's")
	ErrInvalidArgument = errors.New("allocsvc: invalid argument") // bad key, endpoint, config
	ErrInternal        = errors.New("allocsvc: internal error of the client library")
	ErrClosed          = errors.New("allocsvc: the client is closed")

	ErrInvalidJSON        = errors.New("allocsvc: invalid_json")
	ErrInvalidRequest     = errors.New("allocsvc: invalid_request")
	ErrInfeasible         = errors.New("allocsvc: infeasible")
	ErrSolverFailed       = errors.New("allocsvc: solver_failed")
	ErrTooLarge           = errors.New("allocsvc: too_large")
	ErrUnsupportedVersion = errors.New("allocsvc: unsupported_version")
	ErrOverloaded         = errors.New("allocsvc: overloaded")
	ErrServiceInternal    = errors.New("allocsvc: internal (the service's)")
)

var byStatus = map[int]error{
	statusService:         ErrService,
	statusTimeout:         ErrTimeout,
	statusNoService:       ErrNoService,
	statusTransport:       ErrTransport,
	statusBadReply:        ErrBadReply,
	statusInvalidArgument: ErrInvalidArgument,
	statusInternal:        ErrInternal,
}

var byCode = map[string]error{
	"invalid_json":        ErrInvalidJSON,
	"invalid_request":     ErrInvalidRequest,
	"infeasible":          ErrInfeasible,
	"solver_failed":       ErrSolverFailed,
	"too_large":           ErrTooLarge,
	"unsupported_version": ErrUnsupportedVersion,
	"overloaded":          ErrOverloaded,
}

// ErrorBody is the "error" object: the service's code (invalid_json, invalid_request, ...) or a
// client-side one (timeout, no_service, transport, bad_reply, invalid_argument, internal).
type ErrorBody struct {
	Code    string `json:"code"`
	Message string `json:"message"`
	Path    string `json:"path,omitempty"`  // JSON Pointer to the offending field
	Index   *int   `json:"index,omitempty"` // batch item
}

// Error is a query that produced no reply. errors.Is matches it against the Err values above:
// by where it failed and, for the service's error reply, by its code.
type Error struct {
	Status int // the allocsvc.h status
	Body   ErrorBody
}

func (e *Error) Error() string {
	if e.Body.Path != "" {
		return fmt.Sprintf("allocsvc: %s at %s: %s", e.Body.Code, e.Body.Path, e.Body.Message)
	}
	return fmt.Sprintf("allocsvc: %s: %s", e.Body.Code, e.Body.Message)
}

// Is reports whether target is this error's class or, for a service error, its code.
func (e *Error) Is(target error) bool {
	if byStatus[e.Status] == target {
		return true
	}
	if code, ok := byCode[e.Body.Code]; ok && code == target {
		return true
	}
	return e.Status == statusService && e.Body.Code == "internal" && target == ErrServiceInternal
}

func invalidArgument(message string) *Error {
	return &Error{Status: statusInvalidArgument, Body: ErrorBody{Code: "invalid_argument", Message: message}}
}

func parseError(status int, text string) *Error {
	var wrapped struct {
		Error ErrorBody `json:"error"`
	}
	if json.Unmarshal([]byte(text), &wrapped) != nil || wrapped.Error.Code == "" {
		wrapped.Error = ErrorBody{Code: "bad_reply", Message: text}
	}
	return &Error{status, wrapped.Error}
}
