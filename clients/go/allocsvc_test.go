package allocsvc

import (
	"math"
	"os"
	"testing"
)

func TestMatchRule(t *testing.T) {
	cases := []struct {
		e, a any
		ok   bool
	}{
		{1.0, 1.0 + 5e-10, true},
		{1.0, 1.0 + 2e-9, false},
		{0.0, false, false},
		{map[string]any{"a": 1.0}, map[string]any{"a": 1.0, "b": 2.0}, true},
		{map[string]any{"c": 1.0}, map[string]any{"a": 1.0}, false},
		{[]any{1.0, 2.0}, []any{1.0, 2.0, 3.0}, false},
		{"optimal", "optimal", true},
		{nil, 0.0, false},
	}
	for i, c := range cases {
		if got := Match(c.e, c.a, 1e-9, "") == ""; got != c.ok {
			t.Errorf("case %d: Match(%v, %v) = %v", i, c.e, c.a, got)
		}
	}
}

func TestSolveLive(t *testing.T) {
	endpoint := os.Getenv("ALLOCSVC_CONNECT")
	if endpoint == "" {
		t.Skip("ALLOCSVC_CONNECT is not set")
	}
	client, err := Open(endpoint, "", 10000, 2)
	if err != nil {
		t.Fatal(err)
	}
	defer client.Close()
	var reply struct {
		Status string
		Arms   []struct{ Force [3]float64 }
	}
	request := map[string]any{
		"load": map[string]any{"mass": 10, "inertia": [][]float64{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}},
		"arms": []any{
			map[string]any{"name": "a", "grapple": map[string]any{}, "cost": map[string]any{"weight": 1}},
			map[string]any{"name": "b", "grapple": map[string]any{}, "cost": map[string]any{"weight": 2}},
		},
	}
	if err := client.Query("solve", request, &reply); err != nil {
		t.Fatal(err)
	}
	if reply.Status != "optimal" || math.Abs(reply.Arms[0].Force[2]-98.1*2/3) > 1e-9 {
		t.Fatalf("unexpected reply %+v", reply)
	}
	_, err = client.QueryRaw("solve", `{"load": `)
	if e, ok := err.(*Error); !ok || e.Status != ErrService || e.Body.Code != "invalid_json" {
		t.Fatalf("expected invalid_json, got %v", err)
	}
}

// go test -bench . with ALLOCSVC_CONNECT set: mean round trip of sequential queries.
func benchmarkKey(b *testing.B, key, payload string) {
	endpoint := os.Getenv("ALLOCSVC_CONNECT")
	if endpoint == "" {
		b.Skip("ALLOCSVC_CONNECT is not set")
	}
	client, err := Open(endpoint, "", 10000, 2)
	if err != nil {
		b.Fatal(err)
	}
	defer client.Close()
	b.ResetTimer()
	for i := 0; i < b.N; i++ {
		if _, err := client.QueryRaw(key, payload); err != nil {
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
