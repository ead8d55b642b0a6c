module allocsvc.dev/clients/go

go 1.21
