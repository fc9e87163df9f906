# SPDX-License-Identifier: Apache-2.0
# radalign — build, test, benchmark, install.
#   make [O=build]      library and programs, out of tree in $(O)
#   make build-deps     install the Debian packages that build and run radalign
#   make deps           those, the test ones, and the Python test tools in $(VENV)
#   make demo           the main job on the bundled default data (build-deps only)
#   make check          every test, plain and with ASan+UBSan, ends "N passed, N failed"
#   make bench          benchmarks (never part of pass/fail)
#   make install        PREFIX=/usr/local DESTDIR=

O ?= build
PREFIX ?= /usr/local
BINDIR ?= $(PREFIX)/bin
# radalignd is a system service: section 8, sbin (FHS, Debian policy 9.1.1)
SBINDIR ?= $(PREFIX)/sbin
DOCDIR ?= $(PREFIX)/share/doc/radalign
DESTDIR ?=
PKG_CONFIG ?= pkg-config
CC = gcc
CXX = g++
CLANG ?= clang

# Debian packages, in two sets. Building and running (make, make demo):
# the compilers, the libraries' headers (libpcl-dev brings most of the
# count: PCL's headers depend on Boost, VTK and FLANN), nothing else.
DEB_BUILD_PKGS := gcc g++ make pkg-config libcjson-dev libpcap-dev libsocketcan-dev libgpiod-dev \
	libeigen3-dev libpcl-dev libopencv-dev
# Testing (make check): the fuzzers' clang, the test scripts' Python (its
# packages go into a virtual environment, $(VENV)), can-utils, systemd's and
# man's checkers, the report's browser, the VM tier's qemu and initramfs tools.
DEB_TEST_PKGS := clang libclang-rt-14-dev python3 python3-venv can-utils gpiod \
	systemd groff-base man-db chromium fonts-dejavu-core \
	qemu-system-x86 busybox-static kmod cpio xz-utils iproute2 cppcheck binutils
DEB_PKGS := $(DEB_BUILD_PKGS) $(DEB_TEST_PKGS)
# test-side Python tools (PyPI), pinned, in a virtual environment of their
# own (never the system's Python); the tests run $(VENV_PY) (RA_PYTHON)
PIP_PKGS := cantools==45.1.0 dpkt==1.9.8 python-can==4.6.1 udsoncan==1.26.1 can-isotp==2.0.7
VENV ?= build/venv
VENV_PY = $(abspath $(VENV))/bin/python3
DEB_BENCH_PKGS := libceres-dev libeigen3-dev

PKGS := libcjson libpcap libsocketcan libgpiod
# libgpiod 2 has another API: drivers/gpio_libgpiod.c keeps both
PKG_CFLAGS = $(shell $(PKG_CONFIG) --cflags $(PKGS) 2>/dev/null) $(shell $(PKG_CONFIG) --atleast-version=2 libgpiod 2>/dev/null && echo -DRA_GPIOD_V2)
PKG_LIBS = $(shell $(PKG_CONFIG) --libs $(PKGS) 2>/dev/null)
# the C++ modules (src/*.cpp): PCL for the LiDAR finder (its cloud type and
# plane refit, header templates: nothing of PCL is linked into the programs),
# OpenCV for the camera
# (OpenCV: flags from pkg-config, and only the four libraries used)
CXX_PKGS := eigen3 pcl_common
CXX_PKG_CFLAGS = $(patsubst -I%,-isystem %,$(shell $(PKG_CONFIG) --cflags $(CXX_PKGS) opencv4 2>/dev/null))
CXX_PKG_LIBS = $(shell $(PKG_CONFIG) --libs $(CXX_PKGS) 2>/dev/null) \
	-L$(shell $(PKG_CONFIG) --variable=libdir opencv4 2>/dev/null) -lopencv_calib3d -lopencv_imgcodecs -lopencv_imgproc -lopencv_core

OPT ?= -O2
WARN := -Wall -Wextra
ifeq ($(SAN),1)
SANFLAGS := -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
endif
# ThreadSanitizer (not combinable with ASan): the daemon's threads, tier tsan
ifeq ($(TSAN),1)
SANFLAGS := -fsanitize=thread -fno-omit-frame-pointer
endif
# Hardening by default, what Debian's dpkg-buildflags gives with
# hardening=+all: _FORTIFY_SOURCE=2, the strong stack protector, stack clash
# protection, CET (x86 only: -fcf-protection where the compiler takes it),
# PIE, full RELRO. The packager's CPPFLAGS/CFLAGS/CXXFLAGS/LDFLAGS come after
# these and so win (e.g. -fno-stack-protector); one that defines
# _FORTIFY_SOURCE itself replaces ours; HARDEN=0 leaves them all out.
# The sanitizer builds (never shipped) keep their flags without FORTIFY:
# glibc's checked copies (__memcpy_chk ...) can hide accesses from a
# sanitizer's interceptors in some toolchains (with gcc 12 and glibc 2.36
# ASan reports the same overflows with and without it).
# tests/static/test_hardening.sh checks the result with readelf.
HARDEN ?= 1
cc_option = $(shell $(CC) $(1) -Werror -E -x c /dev/null >/dev/null 2>&1 && echo $(1))
ifeq ($(HARDEN),1)
ifeq ($(SANFLAGS)$(findstring _FORTIFY_SOURCE,$(CPPFLAGS) $(CFLAGS))$(findstring -O0,$(OPT)),)
HARDEN_CPPFLAGS := -D_FORTIFY_SOURCE=2
endif
HARDEN_CFLAGS := -fstack-protector-strong $(call cc_option,-fstack-clash-protection) $(call cc_option,-fcf-protection) -fPIE
HARDEN_LDFLAGS := -pie -Wl,-z,relro -Wl,-z,now
endif
# include/ holds the public API; a wing's private headers are included as
# "wing/name.h" from src/
CPPFLAGS_ALL := -Iinclude -Isrc -D_GNU_SOURCE $(HARDEN_CPPFLAGS) $(CPPFLAGS)
CFLAGS_ALL := -std=c11 $(WARN) $(OPT) -g -MMD -MP $(SANFLAGS) $(HARDEN_CFLAGS) $(PKG_CFLAGS) $(CFLAGS)
CXXFLAGS_ALL := -std=c++17 $(WARN) $(OPT) -g -MMD -MP $(SANFLAGS) $(HARDEN_CFLAGS) $(PKG_CFLAGS) $(CXXFLAGS)
LDFLAGS_ALL := $(SANFLAGS) $(HARDEN_LDFLAGS) $(LDFLAGS)
LDLIBS_ALL := $(CXX_PKG_LIBS) $(PKG_LIBS) -lm -lpthread $(LDLIBS)
# radalignd's own: no OpenCV, no PCL library (its headers are templates)
DAEMON_LDLIBS := $(PKG_LIBS) -lm -lpthread $(LDLIBS)

# src/ is in wings (README, Layout): one folder each, picked up by wildcard.
# The programs' main files stay out of the library; the simulator and the
# camera (its detection over OpenCV, the camera half of the core and the
# feeder, the file runner) are archives of their own, linked into radalign
# and the tests, never radalignd: the daemon has no camera, and its link
# line has no OpenCV, so a library object that reached the camera would not
# link.
MAINS := src/cli/radalign_main.c src/daemon/radalignd_main.c
SIM_SRCS := $(wildcard src/sim/*.c)
SIM_CXX_SRCS := $(wildcard src/sim/*.cpp)
CLI_SRCS := $(filter-out $(MAINS),$(wildcard src/cli/*.c))
CAM_SRCS := src/core/core_camera.c src/core/feed_camera.c drivers/camera_files.c
CAM_CXX_SRCS := src/perceive/camera_target.cpp
LIB_SRCS := $(filter-out $(MAINS) $(SIM_SRCS) $(CLI_SRCS) $(CAM_SRCS),$(wildcard src/*/*.c) $(wildcard drivers/*.c))
LIB_CXX_SRCS := $(filter-out $(SIM_CXX_SRCS) $(CAM_CXX_SRCS),$(wildcard src/*/*.cpp))
LIB_OBJS := $(LIB_SRCS:%.c=$(O)/%.o) $(LIB_CXX_SRCS:%.cpp=$(O)/%.o)
SIM_OBJS := $(SIM_SRCS:%.c=$(O)/%.o) $(SIM_CXX_SRCS:%.cpp=$(O)/%.o)
CLI_OBJS := $(CLI_SRCS:%.c=$(O)/%.o)
CAM_OBJS := $(CAM_SRCS:%.c=$(O)/%.o) $(CAM_CXX_SRCS:%.cpp=$(O)/%.o)
LIB := $(O)/libradalign.a
CAM_LIB := $(O)/libradalign-camera.a
SIM_LIB := $(O)/libradalign-sim.a
CLI_LIB := $(O)/libradalign-cli.a
PROGS := $(O)/radalign $(O)/radalignd

TEST_SUPPORT := $(O)/tests/unit/harness.o $(O)/tests/tools/simcorr.o $(O)/tests/tools/lidar_revs.o \
		$(O)/tests/tools/truth_check.o $(O)/tests/tools/guided.o $(O)/tests/tools/adjust_sim.o
UNIT_SRCS := $(wildcard tests/unit/test_*.c)
UNIT_TESTS := $(UNIT_SRCS:%.c=$(O)/%)
FUZZ_SRCS := $(wildcard tests/fuzz/fuzz_*.c)

# the daemon's tests that run under ThreadSanitizer (tests/run.sh runs only
# these, and tests/cli/test_radalignd.sh, in a build directory named *tsan*)
TSAN_UNITS := $(patsubst %,$(O)/tests/unit/%,test_routine test_daemon_parts test_feed test_check_job test_ring test_worker)

.SECONDARY:
.PHONY: tsan-tests all tests deps build-deps test-deps deps-bench demo check check-build bench install clean fuzz-build fuzz check-vm
all: $(LIB) $(SIM_LIB) $(CAM_LIB) $(PROGS)
TOOLS := $(O)/tests/tools/gen_corr $(O)/tests/tools/gen_radar_log $(O)/tests/tools/fail_rename.so \
	$(O)/tests/tools/gen_status_frames
VM_TESTS := $(patsubst tests/vm/%.c,$(O)/tests/vm/%,$(wildcard tests/vm/*.c))
tests: all $(UNIT_TESTS) $(TOOLS) $(VM_TESTS)

$(O)/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS_ALL) $(CFLAGS_ALL) -c $< -o $@

# the tests' own headers (harness, tools) only on the tests' objects
$(O)/tests/%.o: tests/%.c
	@mkdir -p $(dir $@) $(O)/tests/unit
	$(CC) $(CPPFLAGS_ALL) $(CFLAGS_ALL) -Itests/tools -Itests/unit -DT_TMP_DIR='"$(O)/tests/unit/"' -c $< -o $@

$(O)/%.o: %.cpp
	@mkdir -p $(dir $@)
	$(CXX) $(CPPFLAGS_ALL) $(CXXFLAGS_ALL) $(CXX_PKG_CFLAGS) -c $< -o $@

$(LIB): $(LIB_OBJS)
	@rm -f $@
	ar rcs $@ $^
$(SIM_LIB): $(SIM_OBJS)
	@rm -f $@
	ar rcs $@ $^
$(CLI_LIB): $(CLI_OBJS)
	@rm -f $@
	ar rcs $@ $^
$(CAM_LIB): $(CAM_OBJS)
	@rm -f $@
	ar rcs $@ $^

$(O)/radalign: $(O)/src/cli/radalign_main.o $(CLI_LIB) $(SIM_LIB) $(CAM_LIB) $(LIB)
	$(CXX) $(LDFLAGS_ALL) $^ $(LDLIBS_ALL) -o $@
$(O)/radalignd: $(O)/src/daemon/radalignd_main.o $(LIB)
	$(CXX) $(LDFLAGS_ALL) $^ $(DAEMON_LDLIBS) -o $@

$(O)/tests/unit/test_%: $(O)/tests/unit/test_%.o $(TEST_SUPPORT) $(SIM_LIB) $(CAM_LIB) $(LIB)
	$(CXX) $(LDFLAGS_ALL) $^ $(LDLIBS_ALL) -o $@

$(O)/tests/tools/gen_corr: $(O)/tests/tools/gen_corr.o $(O)/tests/tools/simcorr.o $(CLI_LIB) $(SIM_LIB) $(CAM_LIB) $(LIB)
	$(CXX) $(LDFLAGS_ALL) $^ $(LDLIBS_ALL) -o $@
$(O)/tests/tools/gen_radar_log: $(O)/tests/tools/gen_radar_log.o $(SIM_LIB) $(CAM_LIB) $(LIB)
	$(CXX) $(LDFLAGS_ALL) $^ $(LDLIBS_ALL) -o $@
# an LD_PRELOAD shim (tests/cli/test_report_set.sh): no sanitizer of its
# own, the program's runtime is the one loaded
$(O)/tests/tools/fail_rename.so: tests/tools/fail_rename.c
	@mkdir -p $(dir $@)
	$(CC) -std=c11 $(WARN) -O2 -fPIC -shared $< -ldl -o $@
$(O)/tests/tools/gen_status_frames: $(O)/tests/tools/gen_status_frames.o $(LIB)
	$(CXX) $(LDFLAGS_ALL) $^ $(DAEMON_LDLIBS) -o $@
$(O)/tests/vm/%: $(O)/tests/vm/%.o $(O)/tests/unit/harness.o $(SIM_LIB) $(CAM_LIB) $(LIB)
	$(CXX) $(LDFLAGS_ALL) $^ $(LDLIBS_ALL) -o $@

# fuzzers: libFuzzer under clang with ASan+UBSan; the C library sources are
# compiled by clang into an archive, so each target pulls in only what it uses
FUZZ_BINS := $(FUZZ_SRCS:tests/fuzz/%.c=$(O)/fuzz/%)
FUZZ_LIB_SRCS := $(LIB_SRCS) $(SIM_SRCS) $(CLI_SRCS) $(CAM_SRCS)
FUZZ_OBJS := $(FUZZ_LIB_SRCS:%.c=$(O)/fuzz/obj/%.o)
FUZZ_FLAGS := -std=c11 -g -O1 -Iinclude -Isrc -D_GNU_SOURCE -fsanitize=address,undefined
fuzz-build: $(FUZZ_BINS)
$(O)/fuzz/obj/%.o: %.c
	@mkdir -p $(dir $@)
	$(CLANG) $(FUZZ_FLAGS) $(PKG_CFLAGS) -fsanitize=fuzzer-no-link -c $< -o $@
$(O)/fuzz/libradalign-fuzz.a: $(FUZZ_OBJS)
	@rm -f $@
	ar rcs $@ $^
$(O)/fuzz/fuzz_%: tests/fuzz/fuzz_%.c $(O)/fuzz/libradalign-fuzz.a
	@mkdir -p $(dir $@)
	$(CLANG) $(FUZZ_FLAGS) $(PKG_CFLAGS) -fsanitize=fuzzer $^ $(PKG_LIBS) -lm -lpthread -o $@

# make fuzz: every fuzzer for FUZZ_SECONDS each (default 300)
fuzz: fuzz-build
	@for f in $(FUZZ_BINS); do n=$${f##*/fuzz_}; w=$$(mktemp -d); cp tests/fuzz/corpus/$$n/* $$w/ 2>/dev/null; \
	  echo "== $$f"; $$f -max_total_time=$${FUZZ_SECONDS:-300} -artifact_prefix=$(O)/ $$w || exit 1; rm -rf $$w; done

# apt-install SET: install the packages of SET that are missing (as root;
# otherwise print the one apt-get line needed); a no-op when all are there
define apt_install
	@missing=""; for p in $(1); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q 'install ok installed' || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" != 0 ]; then echo "make $@: as root, run: apt-get install -y --no-install-recommends$$missing"; exit 1; fi; \
	  echo "make $@: installing$$missing"; \
	  DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends $$missing || \
	  { apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends $$missing; } || exit 1; \
	fi
endef

build-deps:
	$(call apt_install,$(DEB_BUILD_PKGS) $(EXTRA_PKGS))

# the test packages, then the Python tools at their pinned versions in
# $(VENV) (made with the system's python3 -m venv; a version that differs
# is reinstalled)
test-deps: build-deps
	$(call apt_install,$(DEB_TEST_PKGS))
	@[ -x $(VENV)/bin/python3 ] || { echo "make $@: python3 -m venv $(VENV)"; python3 -m venv $(VENV); } || exit 1; \
	pipmissing=""; for p in $(PIP_PKGS); do \
	  $(VENV)/bin/python3 -c "import importlib.metadata as m,sys; sys.exit(m.version('$${p%%==*}') != '$${p##*==}')" 2>/dev/null || pipmissing="$$pipmissing $$p"; \
	done; \
	if [ -n "$$pipmissing" ]; then \
	  echo "make $@: pip installing$$pipmissing into $(VENV)"; \
	  $(VENV)/bin/python3 -m pip install --quiet $$pipmissing || exit 1; \
	fi

deps: build-deps test-deps

deps-bench:
	@$(MAKE) --no-print-directory deps EXTRA_PKGS="$(DEB_BENCH_PKGS)"

demo: build-deps
	@$(MAKE) --no-print-directory -s all
	@rm -rf $(O)/demo && mkdir -p $(O)/demo
	$(O)/radalign simulate --scenario tests/data/scenarios/demo.json --out $(O)/demo/session
# the truth without Python (not a build or runtime dependency): cJSON's layout, one key a line
	@echo "demo: the truth: radar pitch $$(awk '/"radar_misalignment"/ {m = 1} m && /"pitch_deg"/ {sub(/,$$/, "", $$2); p = $$2} \
	  m && /"roll_deg"/ {sub(/,$$/, "", $$2); printf "%+.2f deg, roll %+.2f deg", p, $$2; exit}' $(O)/demo/session/truth.json)"
	$(O)/radalign check --config systemd/radalign.json --can $(O)/demo/session/radar.log \
	  --lidar $(O)/demo/session/lidar.pcap --out $(O)/demo/report; status=$$?; \
	echo "demo: the report is $(O)/demo/report/report.html (exit status $$status: 0 PASS, 1 FAIL, 3 INCONCLUSIVE, 4 no result, 2 unusable input)"

tsan-tests: $(PROGS) $(TSAN_UNITS)

# make check's builds two jobs at a time (the machines' cores) unless make was
# given -j itself: a bare `make check` compiled them one file at a time
CHECK_J = $(if $(findstring -j,$(MAKEFLAGS))$(findstring jobserver,$(MAKEFLAGS)),,-j2)
check-build:
	@$(MAKE) --no-print-directory $(CHECK_J) O=$(O) tests
	@$(MAKE) --no-print-directory $(CHECK_J) O=$(O)/san SAN=1 tests
	@$(MAKE) --no-print-directory $(CHECK_J) O=$(O)/tsan TSAN=1 tsan-tests
	@$(MAKE) --no-print-directory $(CHECK_J) O=$(O) fuzz-build

check: deps
	@$(MAKE) --no-print-directory check-build
	@RA_PYTHON=$(VENV_PY) tests/run.sh $(O) $(O)/san $(O)/tsan

# the VM tier alone (also part of make check): real vcan/ISO-TP under qemu
check-vm: deps
	@$(MAKE) --no-print-directory O=$(O) tests
	RA_PYTHON=$(VENV_PY) tests/vm/run.sh $(O)

# Ceres is found by its CMake package on Debian (no .pc): link it directly.
CERES_LIBS ?= -lceres $(shell $(PKG_CONFIG) --libs libglog gflags 2>/dev/null) -lpthread
$(O)/bench/bench_solve: tests/bench/bench_solve.c tests/bench/bench_ceres.cpp $(O)/tests/tools/simcorr.o $(SIM_LIB) $(CAM_LIB) $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS_ALL) $(CFLAGS_ALL) -Itests/tools -c tests/bench/bench_solve.c -o $(O)/bench/bench_solve.o
	$(CXX) $(CPPFLAGS_ALL) $(CXXFLAGS_ALL) -Wno-unused-parameter $(shell $(PKG_CONFIG) --cflags eigen3) \
	  -c tests/bench/bench_ceres.cpp -o $(O)/bench/bench_ceres.o
	$(CXX) $(LDFLAGS_ALL) $(O)/bench/bench_solve.o $(O)/bench/bench_ceres.o $(O)/tests/tools/simcorr.o \
	  $(SIM_LIB) $(CAM_LIB) $(LIB) $(CERES_LIBS) $(LDLIBS_ALL) -o $@

$(O)/bench/bench_lidar_target: tests/bench/bench_lidar_target.c $(O)/tests/tools/lidar_revs.o $(SIM_LIB) $(CAM_LIB) $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS_ALL) $(CFLAGS_ALL) -Itests/tools -c $< -o $(O)/bench/bench_lidar_target.o
	$(CXX) $(LDFLAGS_ALL) $(O)/bench/bench_lidar_target.o $(O)/tests/tools/lidar_revs.o $(SIM_LIB) $(CAM_LIB) $(LIB) $(LDLIBS_ALL) -o $@

$(O)/bench/bench_radar: tests/bench/bench_radar.c $(SIM_LIB) $(CAM_LIB) $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS_ALL) $(CFLAGS_ALL) -c $< -o $(O)/bench/bench_radar.o
	$(CXX) $(LDFLAGS_ALL) $(O)/bench/bench_radar.o $(SIM_LIB) $(CAM_LIB) $(LIB) $(LDLIBS_ALL) -o $@

$(O)/bench/bench_guidance: tests/bench/bench_guidance.c $(O)/tests/tools/guided.o $(SIM_LIB) $(CAM_LIB) $(LIB)
	@mkdir -p $(O)/bench
	$(CC) $(CPPFLAGS_ALL) $(CFLAGS_ALL) -Itests/tools -c $< -o $(O)/bench/bench_guidance.o
	$(CXX) $(LDFLAGS_ALL) $(O)/bench/bench_guidance.o $(O)/tests/tools/guided.o $(SIM_LIB) $(CAM_LIB) $(LIB) $(LDLIBS_ALL) -o $@

$(O)/bench/bench_adjust: tests/bench/bench_adjust.c $(O)/tests/tools/adjust_sim.o $(SIM_LIB) $(CAM_LIB) $(LIB)
	@mkdir -p $(O)/bench
	$(CC) $(CPPFLAGS_ALL) $(CFLAGS_ALL) -Itests/tools -c $< -o $(O)/bench/bench_adjust.o
	$(CXX) $(LDFLAGS_ALL) $(O)/bench/bench_adjust.o $(O)/tests/tools/adjust_sim.o $(SIM_LIB) $(CAM_LIB) $(LIB) $(LDLIBS_ALL) -o $@

bench: deps-bench
	@$(MAKE) --no-print-directory all $(O)/bench/bench_solve $(O)/bench/bench_radar $(O)/bench/bench_lidar_target \
	  $(O)/bench/bench_guidance $(O)/bench/bench_adjust
	$(O)/bench/bench_guidance $${BENCH_GUIDANCE_SESSIONS:-40}
	$(O)/bench/bench_adjust $${BENCH_ADJUST_SESSIONS:-100}
	$(O)/bench/bench_solve
	$(O)/bench/bench_radar
	$(O)/bench/bench_lidar_target
	tests/bench/bench_sim.sh $(O)
	python3 tests/bench/bench_lean.py $(O)
	python3 tests/bench/bench_daemon.py $(O) $${BENCH_DAEMON_SECONDS:-600}
	python3 tests/bench/bench_soak.py $(O) $${BENCH_SOAK_SECONDS:-1800}
	python3 tests/bench/bench_stats.py $(O) --sessions $${BENCH_STATS_SESSIONS:-200}
	python3 tests/bench/bench_physics.py $(O) --sessions $${BENCH_PHYSICS_SESSIONS:-20}
	python3 tests/bench/bench_yaw.py $(O) --sessions $${BENCH_YAW_SESSIONS:-200}
	python3 tests/bench/bench_yaw.py $(O) --sessions $${BENCH_YAW_WORLD_SESSIONS:-100} --worlds --bootstrap 200
	@$(MAKE) --no-print-directory bench-velodyne
	@$(MAKE) --no-print-directory bench-camera

# install: the programs (radalign in BINDIR, the daemon radalignd in
# SBINDIR), the systemd units and the man pages with the paths this install
# uses substituted (SUBST), the sysusers.d snippet (user and group
# radalign), the udev rule that gives the GPIO chips to that group, the
# default configuration (never over an existing one) and the status frame's
# DBC. It installs what $(O) holds: `make -o all install O=DIR` installs
# without building anything.
SYSCONFDIR ?= /etc
MANDIR ?= $(PREFIX)/share/man
DATADIR ?= $(PREFIX)/share/radalign
SYSTEMDUNITDIR ?= $(PREFIX)/lib/systemd/system
SYSUSERSDIR ?= $(PREFIX)/lib/sysusers.d
UDEVRULESDIR ?= $(PREFIX)/lib/udev/rules.d
INSTALL_UNITS := radalignd.service radalign-selftest.service
INSTALL_MANS := radalign.1 radalign.json.5 radalignd.8
SUBST = sed -e 's|@BINDIR@|$(BINDIR)|g' -e 's|@SBINDIR@|$(SBINDIR)|g' -e 's|@SYSCONFDIR@|$(SYSCONFDIR)|g' \
	-e 's|@SYSTEMDUNITDIR@|$(SYSTEMDUNITDIR)|g' -e 's|@SYSUSERSDIR@|$(SYSUSERSDIR)|g' \
	-e 's|@UDEVRULESDIR@|$(UDEVRULESDIR)|g' -e 's|@DATADIR@|$(DATADIR)|g' -e 's|@DOCDIR@|$(DOCDIR)|g'
install: all
	install -d $(DESTDIR)$(BINDIR) $(DESTDIR)$(SBINDIR) $(DESTDIR)$(DOCDIR) $(DESTDIR)$(SYSTEMDUNITDIR) \
	  $(DESTDIR)$(SYSUSERSDIR) $(DESTDIR)$(UDEVRULESDIR) $(DESTDIR)$(SYSCONFDIR)/radalign $(DESTDIR)$(DATADIR) \
	  $(DESTDIR)$(MANDIR)/man1 $(DESTDIR)$(MANDIR)/man5 $(DESTDIR)$(MANDIR)/man8
	install -m 0755 $(O)/radalign $(DESTDIR)$(BINDIR)/
	install -m 0755 $(O)/radalignd $(DESTDIR)$(SBINDIR)/
	for u in $(INSTALL_UNITS); do \
	  $(SUBST) systemd/$$u.in >$(DESTDIR)$(SYSTEMDUNITDIR)/$$u && \
	  chmod 0644 $(DESTDIR)$(SYSTEMDUNITDIR)/$$u || exit 1; \
	done
	for m in $(INSTALL_MANS); do \
	  $(SUBST) systemd/man/$$m.in >$(DESTDIR)$(MANDIR)/man$${m##*.}/$$m && \
	  chmod 0644 $(DESTDIR)$(MANDIR)/man$${m##*.}/$$m || exit 1; \
	done
	install -m 0644 systemd/radalign.sysusers $(DESTDIR)$(SYSUSERSDIR)/radalign.conf
	install -m 0644 systemd/60-radalign-gpio.rules $(DESTDIR)$(UDEVRULESDIR)/
	@if [ -e $(DESTDIR)$(SYSCONFDIR)/radalign/radalign.json ]; then \
	  echo "install: keeping the existing $(DESTDIR)$(SYSCONFDIR)/radalign/radalign.json"; \
	else echo "install -m 0644 systemd/radalign.json $(DESTDIR)$(SYSCONFDIR)/radalign/"; \
	  install -m 0644 systemd/radalign.json $(DESTDIR)$(SYSCONFDIR)/radalign/ || exit 1; fi
	install -m 0644 systemd/radalign-status.dbc $(DESTDIR)$(DATADIR)/
	install -m 0644 README.md LICENSE $(DESTDIR)$(DOCDIR)/
	@[ -n "$(DESTDIR)" ] || echo "install: now run systemd-sysusers, udevadm control --reload," \
	  "udevadm trigger --subsystem-match=gpio, systemctl daemon-reload and" \
	  "systemctl enable --now radalign-selftest.service radalignd.service"

clean:
	rm -rf $(O)

# --- Velodyne benchmark ---
# bench_velodyne: the decoder from memory and from a pcap file, against PCL's
# HDLGrabber on the same file when pkg-config finds pcl_io (libpcl-dev,
# installed for the benchmark only). The allocator is wrapped so the bench
# counts what our code allocates while it decodes.
DEB_VELO_BENCH_PKGS := libpcl-dev
VELO_PCL := $(shell $(PKG_CONFIG) --exists pcl_io 2>/dev/null && echo 1)
VELO_PCL_CFLAGS = $(patsubst -I%,-isystem %,$(shell $(PKG_CONFIG) --cflags-only-I pcl_io 2>/dev/null))
VELO_PCL_LIBS := -lpcl_io -lpcl_common
VELO_WRAP := -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc
ifeq ($(VELO_PCL),1)
VELO_BENCH_OBJS := $(O)/bench/bench_velodyne.o $(O)/bench/bench_velodyne_pcl.o
$(O)/bench/bench_velodyne_pcl.o: tests/bench/bench_velodyne_pcl.cpp
	@mkdir -p $(dir $@)
	$(CXX) $(CPPFLAGS_ALL) $(CXXFLAGS_ALL) $(VELO_PCL_CFLAGS) -c $< -o $@
else
VELO_BENCH_OBJS := $(O)/bench/bench_velodyne.o
endif
$(O)/bench/bench_velodyne.o: tests/bench/bench_velodyne.c
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS_ALL) $(CFLAGS_ALL) $(if $(VELO_PCL),-DHAVE_PCL) -c $< -o $@
$(O)/bench/bench_velodyne: $(VELO_BENCH_OBJS) $(SIM_LIB) $(CAM_LIB) $(LIB)
	$(CXX) $(LDFLAGS_ALL) $(VELO_WRAP) $^ $(if $(VELO_PCL),$(VELO_PCL_LIBS)) $(LDLIBS_ALL) -o $@

.PHONY: deps-bench-velodyne bench-velodyne
deps-bench-velodyne:
	@$(MAKE) --no-print-directory deps EXTRA_PKGS="$(DEB_VELO_BENCH_PKGS)"
bench-velodyne: deps-bench-velodyne
	@$(MAKE) --no-print-directory all $(O)/bench/bench_velodyne
	$(O)/bench/bench_velodyne

# --- camera benchmark ---
# bench_camera: the camera's target localisation on a simulated 48-pose
# session: reflector error by range band, detection rate, render and detect
# time per frame.
$(O)/bench/bench_camera: tests/bench/bench_camera.c $(SIM_LIB) $(CAM_LIB) $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS_ALL) $(CFLAGS_ALL) -c $< -o $(O)/bench/bench_camera.o
	$(CXX) $(LDFLAGS_ALL) $(O)/bench/bench_camera.o $(SIM_LIB) $(CAM_LIB) $(LIB) $(LDLIBS_ALL) -o $@

.PHONY: bench-camera
bench-camera:
	@$(MAKE) --no-print-directory all $(O)/bench/bench_camera
	$(O)/bench/bench_camera

-include $(wildcard $(O)/src/*/*.d $(O)/drivers/*.d $(O)/tests/*/*.d $(O)/bench/*.d $(O)/fuzz/obj/*/*.d $(O)/fuzz/obj/*/*/*.d)
