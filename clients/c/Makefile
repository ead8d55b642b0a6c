# The C library as C users build it: `make`, then `make install PREFIX=/usr/local DESTDIR=`.
# Both go through clients/build.sh (cargo and gcc, caches outside the clone).
PREFIX ?= /usr/local

all:
	bash ../build.sh rust c

install: all
	bash ../build.sh install "$(PREFIX)"

.PHONY: all install
