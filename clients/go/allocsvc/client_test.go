package allocsvc

import (
	"context"
	"errors"
	"math"
	"os"
	"strings"
	"sync"
	"testing"
	"time"
)

// live opens a client to $ALLOCSVC_CONNECT (tests/clients sets it to a real service).
func live(t testing.TB, retries int) *Client {
	endpoint := os.Getenv("ALLOCSVC_CONNECT")
	if endpoint == "" {
		t.Skip("ALLOCSVC_CONNECT is not set")
	}
	config := DefaultConfig(endpoint)
	config.Retries = retries
	client, err := Open(context.Background(), config)
	if err != nil {
		t.Fatal(err)
	}
	t.Cleanup(func() { client.Close() })
	return client
}

// The paper's 6-D example: two arms at the CoM, C_1 = I, C_2 = 2 I: arm a takes 2/3 of m g.
func paperExample() *SolveRequest {
	return &SolveRequest{
		ID:   "go-1",
		Load: Load{Mass: 10, Inertia: &Matrix3{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}},
		Arms: []Arm{{Name: "a", Cost: Weight(1)}, {Name: "b", Cost: Weight(2)}},
	}
}

func TestSolveLive(t *testing.T) {
	client := live(t, 2)
	reply, err := client.Solve(context.Background(), paperExample())
	if err != nil {
		t.Fatal(err)
	}
	if reply.Status != StatusOptimal || reply.ID != "go-1" || reply.Method != MethodClosedFormUsed {
		t.Fatalf("unexpected reply %+v", reply)
	}
	if math.Abs(reply.Arms[0].Force[2]-98.1*2/3) > 1e-9 || math.Abs(reply.Arms[1].Force[2]-98.1/3) > 1e-9 {
		t.Fatalf("forces %v %v", reply.Arms[0].Force, reply.Arms[1].Force)
	}
	items, err := client.SolveBatch(context.Background(), []SolveRequest{*paperExample(), {Load: Load{Mass: -1}}})
	if err != nil || len(items) != 2 || items[0].Reply == nil || items[1].Err == nil {
		t.Fatalf("batch %+v %v", items, err)
	}
	if !errors.Is(items[1].Err, ErrInvalidRequest) || items[1].Err.Body.Path == "" {
		t.Fatalf("batch item error %+v", items[1].Err)
	}
}

func TestServiceErrorsMatchWithErrorsIs(t *testing.T) {
	client := live(t, 2)
	ctx := context.Background()
	_, err := client.QueryRaw(ctx, "solve", []byte(`{"load": `))
	if !errors.Is(err, ErrService) || !errors.Is(err, ErrInvalidJSON) || errors.Is(err, ErrTimeout) {
		t.Fatalf("expected invalid_json, got %v", err)
	}
	var e *Error
	if !errors.As(err, &e) || e.Body.Code != "invalid_json" {
		t.Fatalf("errors.As: %v", err)
	}
	_, err = client.Solve(ctx, &SolveRequest{Load: Load{Mass: 1}, Arms: []Arm{{Name: "a", CostFrame: "sideways"}}})
	if !errors.Is(err, ErrInvalidRequest) || !errors.As(err, &e) || !strings.HasPrefix(e.Body.Path, "/arms/0") {
		t.Fatalf("expected invalid_request at /arms/0/..., got %v", err)
	}
	// A request that cannot be encoded is refused as the service would refuse it, unsent.
	_, err = client.Solve(ctx, &SolveRequest{Load: Load{Mass: math.NaN()}})
	if !errors.Is(err, ErrInvalidRequest) || !errors.Is(err, ErrInvalidArgument) {
		t.Fatalf("expected invalid_request for NaN, got %v", err)
	}
	_, err = client.QueryRaw(ctx, "no_such_operation", []byte("{}"))
	if !errors.Is(err, ErrNoService) {
		t.Fatalf("expected no_service, got %v", err)
	}
}

func TestInvalidKeysAreRefusedAtOnce(t *testing.T) {
	client := live(t, 4) // a retried failure would sleep 0.1 + 0.2 + 0.4 + 0.8 s
	for key, rule := range map[string]string{
		"a//b":               "empty chunks",
		"allocsvc/solve?x=1": "forbidden characters",
		"allocsvc/":          "trailing slashes",
	} {
		started := time.Now()
		_, err := client.QueryRaw(context.Background(), key, []byte("{}"))
		var e *Error
		if !errors.Is(err, ErrInvalidArgument) || !errors.As(err, &e) || !strings.Contains(e.Body.Message, rule) {
			t.Fatalf("%s: expected invalid_argument (%s), got %v", key, rule, err)
		}
		if strings.Contains(e.Body.Message, ".rs:") || errors.Is(err, ErrTransport) {
			t.Fatalf("%s: %v", key, err)
		}
		if elapsed := time.Since(started); elapsed > 1500*time.Millisecond {
			t.Fatalf("%s: %v, as if retried with back-off", key, elapsed)
		}
	}
	_, err := Open(context.Background(), DefaultConfig("foo"))
	if !errors.Is(err, ErrInvalidArgument) || !strings.Contains(err.Error(), "expected <protocol>/<address>") {
		t.Fatalf("endpoint foo: %v", err)
	}
}

func TestContextEndsTheWait(t *testing.T) {
	client := live(t, 2)
	ctx, cancel := context.WithCancel(context.Background())
	cancel()
	if _, err := client.Info(ctx); !errors.Is(err, context.Canceled) {
		t.Fatalf("expected context.Canceled, got %v", err)
	}
	ctx, cancel = context.WithTimeout(context.Background(), time.Nanosecond)
	defer cancel()
	time.Sleep(time.Millisecond)
	if _, err := client.Solve(ctx, paperExample()); !errors.Is(err, context.DeadlineExceeded) {
		t.Fatalf("expected context.DeadlineExceeded, got %v", err)
	}
}

func TestCloseWithQueriesInFlight(t *testing.T) {
	client := live(t, 2)
	var wg sync.WaitGroup
	var mu sync.Mutex
	outcomes := map[string]int{}
	for i := 0; i < 8; i++ {
		wg.Add(1)
		go func() {
			defer wg.Done()
			for j := 0; j < 20; j++ {
				_, err := client.Solve(context.Background(), paperExample())
				mu.Lock()
				switch {
				case err == nil:
					outcomes["ok"]++
				case errors.Is(err, ErrClosed):
					outcomes["closed"]++
				default:
					outcomes[err.Error()]++
				}
				mu.Unlock()
			}
		}()
	}
	time.Sleep(50 * time.Millisecond)
	if err := client.Close(); err != nil {
		t.Fatal(err)
	}
	wg.Wait()
	if err := client.Close(); err != nil {
		t.Fatal(err)
	}
	if len(outcomes) > 2 || outcomes["ok"]+outcomes["closed"] != 160 || outcomes["closed"] == 0 {
		t.Fatalf("outcomes %v", outcomes)
	}
}

// go test -bench . with ALLOCSVC_CONNECT set: mean round trip of sequential queries.
func benchmarkKey(b *testing.B, key, payload string) {
	client := live(b, 2)
	ctx := context.Background()
	b.ResetTimer()
	for i := 0; i < b.N; i++ {
		if _, err := client.QueryRaw(ctx, key, []byte(payload)); err != nil {
			b.Fatal(err)
		}
	}
}

func BenchmarkInfo(b *testing.B) { benchmarkKey(b, "info", "{}") }

func BenchmarkSolve(b *testing.B) {
	benchmarkKey(b, "solve", `{"load": {"mass": 10, "inertia": [[0.1,0,0],[0,0.2,0],[0,0,0.3]]},
	  "arms": [{"name": "left", "grapple": {"position": [0.3,0,0]}},
	           {"name": "right", "grapple": {"position": [-0.3,0,0]}}]}`)
}
