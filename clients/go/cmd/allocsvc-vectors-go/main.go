// allocsvc-vectors-go ENDPOINT DIR: the shared vectors through the Go package; prints FAIL
// lines, then "go: N passed, M failed"; exit 0 only if none failed.
package main

import (
	"context"
	"fmt"
	"os"

	"allocsvc.dev/clients/go/allocsvc"
	"allocsvc.dev/clients/go/internal/vectors"
)

func main() {
	if len(os.Args) != 3 {
		fmt.Fprintln(os.Stderr, "usage: allocsvc-vectors-go ENDPOINT DIR")
		os.Exit(2)
	}
	cases, err := vectors.LoadCases(os.Args[2])
	if err != nil {
		fmt.Fprintln(os.Stderr, err)
		os.Exit(2)
	}
	ctx := context.Background()
	config := allocsvc.DefaultConfig(os.Args[1])
	config.Prefix = os.Getenv("ALLOCSVC_PREFIX")
	client, err := allocsvc.Open(ctx, config)
	if err != nil {
		fmt.Fprintln(os.Stderr, err)
		fmt.Printf("go: 0 passed, %d failed\n", len(cases))
		os.Exit(1)
	}
	defer client.Close()
	passed, failed, skipped, failures := vectors.Run(ctx, client, cases)
	for _, line := range failures {
		fmt.Println(line)
	}
	if skipped > 0 {
		fmt.Printf("go: %d passed, %d failed, %d skipped\n", passed, failed, skipped)
	} else {
		fmt.Printf("go: %d passed, %d failed\n", passed, failed)
	}
	if failed > 0 || passed == 0 {
		os.Exit(1)
	}
}
