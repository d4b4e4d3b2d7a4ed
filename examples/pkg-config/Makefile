# align_files built by a plain Makefile through pkg-config:
#   make -f examples/pkg-config/Makefile PKG_CONFIG_PATH=<prefix>/lib/pkgconfig
# (builds in the current directory).
EXAMPLES ?= $(dir $(lastword $(MAKEFILE_LIST)))..
CXXFLAGS ?= -O2
CXXFLAGS += -std=c++17 $(shell pkg-config --cflags fpps)
LDLIBS += $(shell pkg-config --libs fpps)

align_files: $(EXAMPLES)/align_files.cpp
	$(CXX) $(CXXFLAGS) -o $@ $< $(LDLIBS)

clean:
	rm -f align_files
.PHONY: clean
