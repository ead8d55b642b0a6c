// Package allocsvc is the Go client of allocsvc, the optimal force-distribution service for
// robot arms sharing one payload. It speaks the service's JSON wire contract over Zenoh through
// the C library liballocsvc (cgo; found with pkg-config, package "allocsvc").
//
//	client, err := allocsvc.Open(ctx, allocsvc.DefaultConfig("tcp/127.0.0.1:7447"))
//	if err != nil { ... }
//	defer client.Close()
//	reply, err := client.Solve(ctx, &request)
//	if errors.Is(err, allocsvc.ErrInvalidRequest) { ... }
//
// A Client is safe for concurrent use; Close waits for the queries in flight and makes later
// ones fail with ErrClosed.
package allocsvc

/*
#cgo pkg-config: allocsvc
#include <stdlib.h>
#include "allocsvc.h"
*/
import "C"

import (
	"context"
	"encoding/json"
	"sync"
	"time"
	"unsafe"
)

// DefaultEndpoint is where a service listens unless told otherwise.
const DefaultEndpoint = "tcp/127.0.0.1:7447"

// Config says how a Client connects and queries.
type Config struct {
	// Endpoint is the Zenoh endpoint of a service or a router, e.g. "tcp/127.0.0.1:7447".
	Endpoint string
	// Prefix is the service's key prefix; "" means "allocsvc".
	Prefix string
	// Timeout bounds one attempt of a query; 0 means 10 s. Whole milliseconds are used.
	Timeout time.Duration
	// Retries is the number of further attempts after a timeout or a missing service.
	Retries int
}

// DefaultConfig connects to endpoint with prefix "allocsvc", a 10 s timeout and 2 retries.
func DefaultConfig(endpoint string) Config {
	return Config{Endpoint: endpoint, Timeout: 10 * time.Second, Retries: 2}
}

// Client is a session to allocsvc.
type Client struct {
	mu     sync.RWMutex // queries hold it shared, Close exclusively
	handle *C.allocsvc_client
}

func cString(s string) *C.char { return C.CString(s) }

// call runs f (a blocking C call) in a goroutine and returns when it is done or ctx ends; on
// ctx's end the call completes in the background and release cleans up after it.
func call[T any](ctx context.Context, f func() T, release func(T)) (T, error) {
	done := make(chan T, 1)
	go func() { done <- f() }()
	select {
	case result := <-done:
		return result, nil
	case <-ctx.Done():
		go func() { release(<-done) }()
		var zero T
		return zero, ctx.Err()
	}
}

// Open connects; ctx bounds the wait (the session keeps opening in the background and is
// closed if ctx ends first).
func Open(ctx context.Context, cfg Config) (*Client, error) {
	if cfg.Endpoint == "" {
		cfg.Endpoint = DefaultEndpoint
	}
	if cfg.Retries < 0 || cfg.Timeout < 0 {
		return nil, invalidArgument("Retries and Timeout must not be negative")
	}
	timeoutMs := uint32(cfg.Timeout / time.Millisecond)
	if cfg.Timeout > 0 && timeoutMs == 0 {
		timeoutMs = 1
	}
	type opened struct {
		handle *C.allocsvc_client
		err    error
	}
	result, err := call(ctx, func() opened {
		endpoint := cString(cfg.Endpoint)
		defer C.free(unsafe.Pointer(endpoint))
		var prefix *C.char
		if cfg.Prefix != "" {
			prefix = cString(cfg.Prefix)
			defer C.free(unsafe.Pointer(prefix))
		}
		var cErr *C.char
		handle := C.allocsvc_open_ex(endpoint, prefix, C.uint32_t(timeoutMs), C.uint32_t(cfg.Retries), &cErr)
		if handle == nil {
			defer C.allocsvc_free(cErr)
			failure := parseError(statusTransport, C.GoString(cErr))
			if failure.Body.Code == "invalid_argument" { // a bad endpoint, not a failed connection
				failure.Status = statusInvalidArgument
			}
			return opened{nil, failure}
		}
		return opened{handle, nil}
	}, func(late opened) {
		if late.handle != nil {
			C.allocsvc_close(late.handle)
		}
	})
	if err != nil {
		return nil, err
	}
	if result.err != nil {
		return nil, result.err
	}
	return &Client{handle: result.handle}, nil
}

type answer struct {
	status int
	text   []byte
}

// QueryRaw sends payload (JSON bytes, sent as they are) to <prefix>/<key>, or to key itself when
// it holds a "/": the reply's bytes, or an *Error. ctx ends the wait, not the query.
func (c *Client) QueryRaw(ctx context.Context, key string, payload []byte) ([]byte, error) {
	if err := ctx.Err(); err != nil {
		return nil, err
	}
	c.mu.RLock()
	if c.handle == nil {
		c.mu.RUnlock()
		return nil, ErrClosed
	}
	result, err := call(ctx, func() answer {
		defer c.mu.RUnlock() // held until the C call returns: Close waits for it
		cKey := cString(key)
		defer C.free(unsafe.Pointer(cKey))
		var cPayload *C.char
		if len(payload) > 0 {
			cPayload = (*C.char)(C.CBytes(payload))
			defer C.free(unsafe.Pointer(cPayload))
		}
		var reply *C.char
		var replyLen C.size_t
		status := int(C.allocsvc_query_len(c.handle, cKey, cPayload, C.size_t(len(payload)), &reply, &replyLen))
		defer C.allocsvc_free(reply)
		return answer{status, C.GoBytes(unsafe.Pointer(reply), C.int(replyLen))}
	}, func(answer) {})
	if err != nil {
		return nil, err
	}
	if result.status != statusOK {
		return nil, parseError(result.status, string(result.text))
	}
	return result.text, nil
}

// Query encodes request as JSON, sends it to key and decodes the reply into reply (a pointer).
// A request that does not encode (NaN, Inf, a channel...) is ErrInvalidRequest, never sent.
func (c *Client) Query(ctx context.Context, key string, request, reply any) error {
	payload, err := json.Marshal(request)
	if err != nil {
		return &Error{Status: statusInvalidArgument, Body: ErrorBody{
			Code: "invalid_request", Message: "the request does not encode as JSON: " + err.Error(),
		}}
	}
	text, err := c.QueryRaw(ctx, key, payload)
	if err != nil {
		return err
	}
	if err := json.Unmarshal(text, reply); err != nil {
		return &Error{Status: statusBadReply, Body: ErrorBody{Code: "bad_reply", Message: key + ": " + err.Error()}}
	}
	return nil
}

// Solve asks for the optimal force distribution of one problem.
func (c *Client) Solve(ctx context.Context, request *SolveRequest) (*SolveReply, error) {
	var reply SolveReply
	if err := c.Query(ctx, "solve", request, &reply); err != nil {
		return nil, err
	}
	return &reply, nil
}

// BatchItem is one item of a batch reply: Reply, or Err for that item alone.
type BatchItem struct {
	Reply *SolveReply
	Err   *Error
}

// SolveBatch solves requests in one query: one item per request, in order.
func (c *Client) SolveBatch(ctx context.Context, requests []SolveRequest) ([]BatchItem, error) {
	var raw []json.RawMessage
	if err := c.Query(ctx, "solve", requests, &raw); err != nil {
		return nil, err
	}
	items := make([]BatchItem, len(raw))
	for i, text := range raw {
		var refused struct {
			Error *ErrorBody `json:"error"`
		}
		if json.Unmarshal(text, &refused) == nil && refused.Error != nil {
			items[i].Err = &Error{Status: statusService, Body: *refused.Error}
			continue
		}
		items[i].Reply = new(SolveReply)
		if err := json.Unmarshal(text, items[i].Reply); err != nil {
			return nil, &Error{Status: statusBadReply, Body: ErrorBody{Code: "bad_reply", Message: "batch item: " + err.Error()}}
		}
	}
	return items, nil
}

// Decompose splits measured wrenches into co- and counter-active parts.
func (c *Client) Decompose(ctx context.Context, request *DecomposeRequest) (*DecomposeReply, error) {
	var reply DecomposeReply
	if err := c.Query(ctx, "decompose", request, &reply); err != nil {
		return nil, err
	}
	return &reply, nil
}

// Info asks the answering instance for its version, keys, solvers and limits.
func (c *Client) Info(ctx context.Context) (*InfoReply, error) {
	var reply InfoReply
	if err := c.Query(ctx, "info", struct{}{}, &reply); err != nil {
		return nil, err
	}
	return &reply, nil
}

// Close waits for the queries in flight, then ends the session; later calls get ErrClosed.
// Closing twice is harmless.
func (c *Client) Close() error {
	c.mu.Lock()
	defer c.mu.Unlock()
	if c.handle != nil {
		C.allocsvc_close(c.handle)
		c.handle = nil
	}
	return nil
}
