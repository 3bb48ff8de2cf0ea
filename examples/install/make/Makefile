# A C project that uses an installed spume through pkg-config (examples/c/hello_foam.c):
#
#   cargo cinstall --release --prefix=$PREFIX --libdir=$PREFIX/lib
#   PKG_CONFIG_PATH=$PREFIX/lib/pkgconfig make -C examples/install/make run
#
# (or from another directory: make -f /path/to/examples/install/make/Makefile run; the program is
# built in the current directory)
#
# `pkg-config --cflags` gives -I$PREFIX/include/spume (so `#include "spume.h"`), `--libs` gives
# -L$PREFIX/lib -lspume; the rpath lets the program find libspume.so.0 there without LD_LIBRARY_PATH.
HERE := $(dir $(lastword $(MAKEFILE_LIST)))
CC ?= cc
CFLAGS ?= -O2 -std=c99 -Wall -Wextra -Werror -pedantic
SPUME_CFLAGS := $(shell pkg-config --cflags spume)
SPUME_LIBS := $(shell pkg-config --libs spume)
SPUME_LIBDIR := $(shell pkg-config --variable=libdir spume)

ifeq ($(SPUME_LIBS),)
$(error pkg-config does not know spume: set PKG_CONFIG_PATH=PREFIX/lib/pkgconfig)
endif

hello_foam: $(HERE)../../c/hello_foam.c
	$(CC) $(CFLAGS) $(SPUME_CFLAGS) -o $@ $< $(SPUME_LIBS) -lm -Wl,-rpath,$(SPUME_LIBDIR)

run: hello_foam
	./hello_foam

clean:
	rm -f hello_foam

.PHONY: run clean
