package allocsvc_test

import (
	"context"
	"errors"
	"fmt"

	"allocsvc.dev/clients/go/allocsvc"
)

// Two arms share a 10 kg box.
func Example() {
	ctx := context.Background()
	client, err := allocsvc.Open(ctx, allocsvc.DefaultConfig("tcp/127.0.0.1:7447"))
	if err != nil {
		panic(err)
	}
	defer client.Close()
	reply, err := client.Solve(ctx, &allocsvc.SolveRequest{
		Load: allocsvc.Load{Mass: 10, Inertia: &allocsvc.Matrix3{{0.1, 0, 0}, {0, 0.2, 0}, {0, 0, 0.3}}},
		Arms: []allocsvc.Arm{{Name: "left", Grapple: allocsvc.At(allocsvc.Vec3{0.3, 0, 0})},
			{Name: "right", Grapple: allocsvc.At(allocsvc.Vec3{-0.3, 0, 0})}},
	})
	if errors.Is(err, allocsvc.ErrInvalidRequest) {
		fmt.Println("refused:", err)
		return
	}
	if err != nil {
		panic(err)
	}
	fmt.Println(reply.Status, reply.Arms[0].Force)
}
