// allocsvc-vectors-go ENDPOINT DIR: the shared vectors through the Go package; prints FAIL
// lines, then "go: N passed, M failed"; exit 0 only if none failed.
package main

import (
	"fmt"
	"os"

	allocsvc "allocsvc.dev/clients/go"
)

func main() {
	if len(os.Args) != 3 {
		fmt.Fprintln(os.Stderr, "usage: allocsvc-vectors-go ENDPOINT DIR")
		os.Exit(2)
	}
	cases, err := allocsvc.LoadCases(os.Args[2])
	if err != nil {
		fmt.Fprintln(os.Stderr, err)
		os.Exit(2)
	}
	client, err := allocsvc.Open(os.Args[1], os.Getenv("ALLOCSVC_PREFIX"), 10000, 2)
	if err != nil {
		fmt.Fprintln(os.Stderr, err)
		fmt.Printf("go: 0 passed, %d failed\n", len(cases))
		os.Exit(1)
	}
	defer client.Close()
	passed, failed, skipped, failures := client.RunVectors(cases)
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
