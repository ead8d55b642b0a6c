// Package vectors runs the shared vectors of schemas/vectors through the Go client, with the
// one matching rule of schemas/vectors.schema.json. Internal: a test harness, not API.
package vectors

import (
	"context"
	"encoding/json"
	"errors"
	"fmt"
	"math"
	"os"
	"path/filepath"
	"sort"
	"strings"

	"allocsvc.dev/clients/go/allocsvc"
)

// Case is one case of the shared vectors (schemas/vectors.schema.json).
type Case struct {
	File, Key, Description, Payload string
	Index                           int
	Tolerance                       float64
	Reply                           any    // expected reply, when ExpectError is ""
	ExpectError                     string // expected error.code
}

// LoadCases reads every *.json of dir, files in name order.
func LoadCases(dir string) ([]Case, error) {
	names, err := filepath.Glob(filepath.Join(dir, "*.json"))
	if err != nil {
		return nil, err
	}
	sort.Strings(names)
	var cases []Case
	for _, name := range names {
		data, err := os.ReadFile(name)
		if err != nil {
			return nil, err
		}
		var file struct {
			Key   string
			Cases []map[string]json.RawMessage
		}
		if err := json.Unmarshal(data, &file); err != nil {
			return nil, fmt.Errorf("%s: %w", name, err)
		}
		stem := strings.TrimSuffix(filepath.Base(name), ".json")
		for i, raw := range file.Cases {
			c := Case{File: stem, Index: i, Key: file.Key, Tolerance: 1e-9}
			_ = json.Unmarshal(raw["key"], &c.Key)
			_ = json.Unmarshal(raw["description"], &c.Description)
			_ = json.Unmarshal(raw["tolerance"], &c.Tolerance)
			if rp, ok := raw["raw_payload"]; ok {
				_ = json.Unmarshal(rp, &c.Payload)
			} else {
				c.Payload = string(raw["request"])
			}
			var expect struct {
				Reply any
				Error string
			}
			if err := json.Unmarshal(raw["expect"], &expect); err != nil {
				return nil, fmt.Errorf("%s[%d]: %w", stem, i, err)
			}
			c.Reply, c.ExpectError = expect.Reply, expect.Error
			cases = append(cases, c)
		}
	}
	return cases, nil
}

// Match is the matching rule: "" if actual matches expected, else where and why not.
func Match(expected, actual any, tol float64, path string) string {
	here := path
	if here == "" {
		here = "/"
	}
	switch e := expected.(type) {
	case float64:
		a, ok := actual.(float64)
		if !ok {
			return fmt.Sprintf("%s: expected a number %v, got %v", here, e, actual)
		}
		if math.Abs(a-e) > tol {
			return fmt.Sprintf("%s: expected %v ± %g, got %v", here, e, tol, a)
		}
	case []any:
		a, ok := actual.([]any)
		if !ok || len(a) != len(e) {
			return fmt.Sprintf("%s: expected an array of %d items, got %v", here, len(e), actual)
		}
		for i := range e {
			if why := Match(e[i], a[i], tol, fmt.Sprintf("%s/%d", path, i)); why != "" {
				return why
			}
		}
	case map[string]any:
		a, ok := actual.(map[string]any)
		if !ok {
			return fmt.Sprintf("%s: expected an object, got %v", here, actual)
		}
		for k, v := range e {
			got, ok := a[k]
			if !ok {
				return fmt.Sprintf("%s: missing key %q", here, k)
			}
			if why := Match(v, got, tol, path+"/"+k); why != "" {
				return why
			}
		}
	default: // string, bool, nil
		if expected != actual {
			return fmt.Sprintf("%s: expected %v, got %v", here, expected, actual)
		}
	}
	return ""
}

// Check runs one case: "" if it passed, else why not.
func Check(ctx context.Context, client *allocsvc.Client, k Case) string {
	text, err := client.QueryRaw(ctx, k.Key, []byte(k.Payload))
	if k.ExpectError != "" {
		var e *allocsvc.Error
		if errors.As(err, &e) && errors.Is(err, allocsvc.ErrService) && e.Body.Code == k.ExpectError {
			return ""
		}
		return fmt.Sprintf("expected error %s, got %v %.200s", k.ExpectError, err, text)
	}
	if err != nil {
		return fmt.Sprintf("expected a reply, got %v", err)
	}
	var actual any
	if err := json.Unmarshal(text, &actual); err != nil {
		return fmt.Sprintf("reply is not JSON: %v", err)
	}
	return Match(k.Reply, actual, k.Tolerance, "")
}

// Run runs every case whose key the service lists in info.keys.
func Run(ctx context.Context, client *allocsvc.Client, cases []Case) (passed, failed, skipped int, failures []string) {
	served := map[string]bool{}
	if info, err := client.Info(ctx); err == nil {
		for _, k := range info.Keys {
			served[k[strings.LastIndex(k, "/")+1:]] = true
		}
	}
	for _, k := range cases {
		if len(served) > 0 && !served[k.Key] {
			skipped++
			continue
		}
		if why := Check(ctx, client, k); why != "" {
			failed++
			failures = append(failures, fmt.Sprintf("FAIL %s[%d] %s: %s", k.File, k.Index, k.Description, why))
		} else {
			passed++
		}
	}
	return
}
