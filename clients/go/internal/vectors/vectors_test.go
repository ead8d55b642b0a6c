package vectors

import "testing"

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
