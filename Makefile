# isocast — the front door. The real build is CMake (CMakeLists.txt); this
# file only names the everyday commands. `make help` lists them.

BUILD      ?= build
ASAN_BUILD ?= build-asan
FUZZ_BUILD ?= build-fuzz
TSAN_BUILD ?= build-tsan
# Seconds per fuzz target: make fuzz FUZZ_TIME=3600
FUZZ_TIME  ?= 600
JOBS       ?= $(shell nproc 2>/dev/null || echo 2)
CMAKE_ARGS ?=
ISOCAST    := $(BUILD)/bin/isocast

# Debian packages the build and the tests need (make deps installs them).
DEPS := cmake pkg-config libosmesa6-dev libglm-dev libpng-dev zlib1g-dev \
        libgtest-dev clang g++ make python3 valgrind

# What `make study` adds: gnuplot draws the charts, VTK (under Xvfb) is the
# comparison for the time from an isovalue change to the new image.
STUDY_DEPS := gnuplot-nox python3-vtk9 xvfb xauth
STUDY_OUT  ?= out/study
SHARED     := ../shared/data
VTK_ISO    := /usr/bin/python3 tests/bench/vtk_iso_change.py

# The shipped sample CT head (tests/data/README.md). Its z axis runs from the
# neck to the vertex, and the CLI's orbit camera keeps +z up by default, so
# the head stands upright.
SAMPLE := tests/data/vhf_head_ct_half.raw.gz --dims 128 128 117 --type int16 \
          --spacing 2 2 2 --size 512x512 --azimuth 30 --elevation 20

# Targets run their prerequisites in order (deps before the build).
.NOTPARALLEL:
.PHONY: all deps demo test bench golden-update asan-test fuzz-build fuzz fuzz-smoke \
        tsan-test valgrind-test study study-quick clean help

all: $(BUILD)/Makefile
	cmake --build $(BUILD) -j$(JOBS)

# Configure once; later builds re-run CMake by themselves when needed.
$(BUILD)/Makefile:
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CMAKE_ARGS)

deps:
	@missing=""; \
	if ! command -v dpkg-query >/dev/null 2>&1; then \
	  echo "deps: not a Debian system; install the equivalents of: $(DEPS)"; \
	  exit 0; \
	fi; \
	for p in $(DEPS); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q 'ok installed' \
	    || missing="$$missing $$p"; \
	done; \
	if [ -z "$$missing" ]; then echo "deps: all packages present"; exit 0; fi; \
	echo "deps: missing:$$missing"; \
	if [ "$$(id -u)" -eq 0 ]; then sudo=""; \
	elif command -v sudo >/dev/null 2>&1; then sudo="sudo"; \
	else echo "deps: not root and no sudo; as root run: apt-get install$$missing"; \
	  exit 1; fi; \
	$$sudo apt-get update && \
	$$sudo env DEBIAN_FRONTEND=noninteractive \
	  apt-get install -y --no-install-recommends $$missing

demo: deps all
	mkdir -p out
	$(ISOCAST) render $(SAMPLE) --iso -500 --color 0.95,0.8,0.7 --out out/demo-skin.png
	$(ISOCAST) render $(SAMPLE) --iso 400 --color 1,1,0.95 --out out/demo-bone.png
	@echo "demo: wrote out/demo-skin.png and out/demo-bone.png"

test: deps all
	ctest --test-dir $(BUILD) --output-on-failure -j2 --timeout 600

bench: all
	$(ISOCAST) bench

# The speed/accuracy study, scaling and memory (docs/results.md), then VTK's
# time from an isovalue change to the new image on the same volumes, sizes
# and camera, in the same run. Needs ../shared/data.
study: deps all
	$(MAKE) --no-print-directory deps DEPS="$(STUDY_DEPS)"
	$(ISOCAST) study --out $(STUDY_OUT)
	for size in 256x256 512x512; do \
	  $(VTK_ISO) $(SHARED)/vhm_hip_ct8.raw.gz --dims 512 512 400 --type uint8 \
	    --iso 83,40 --size $$size --json $(STUDY_OUT)/vtk_iso_change_hip_$$size.json || [ $$? -eq 3 ]; \
	  $(VTK_ISO) $(SHARED)/vhf_head_ct.raw.gz --dims 256 256 234 --type int16 \
	    --iso 400,-500 --size $$size --json $(STUDY_OUT)/vtk_iso_change_head_$$size.json || [ $$? -eq 3 ]; \
	done

# The study's smoke run (part of .ci/run): a small grid, under 3 minutes.
study-quick: deps all
	$(MAKE) --no-print-directory deps DEPS="gnuplot-nox"
	$(ISOCAST) study --quick --out out/study-quick
	test -s out/study-quick/study.csv && test -s out/study-quick/pareto_depth.png

# Rewrites the golden PNGs on purpose; review the diff before committing.
golden-update: all
	ISC_GOLDEN_UPDATE=1 ctest --test-dir $(BUILD) -L golden --output-on-failure

asan-test: deps
	cmake -S . -B $(ASAN_BUILD) -DCMAKE_BUILD_TYPE=Debug \
	  -DISC_SANITIZE=address,undefined $(CMAKE_ARGS)
	cmake --build $(ASAN_BUILD) -j$(JOBS)
	ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  LSAN_OPTIONS=suppressions=$(CURDIR)/tests/lsan.supp \
	  ctest --test-dir $(ASAN_BUILD) --output-on-failure -j2 --timeout 900

# ThreadSanitizer: the thread-rule tests (label threads) and the thread
# pool's unit tests in $(TSAN_BUILD)/.
tsan-test: deps
	cmake -S . -B $(TSAN_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DISC_SANITIZE=thread $(CMAKE_ARGS)
	cmake --build $(TSAN_BUILD) -j$(JOBS) --target isocast_thread_rules_tests isocast_analytic_tests \
	  isocast_unit_tests
	TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 suppressions=$(CURDIR)/tests/tsan.supp" \
	  ctest --test-dir $(TSAN_BUILD) -R "^(ThreadRules|Threads|ThreadPool)\." --output-on-failure -j1 --timeout 900

# valgrind memcheck of the CLI rendering the shipped sample at a small size.
valgrind-test: all
	tests/valgrind_cli.sh $(ISOCAST)

# libFuzzer targets (fuzz/README.md): clang, ASan+UBSan, in $(FUZZ_BUILD)/.
fuzz-build: deps
	CC=clang CXX=clang++ cmake -S . -B $(FUZZ_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DISC_BUILD_FUZZ=ON -DISC_BUILD_TESTS=OFF -DISC_SANITIZE=address,undefined $(CMAKE_ARGS)
	cmake --build $(FUZZ_BUILD) -j$(JOBS)

# Each target for FUZZ_TIME seconds, one after the other.
fuzz: fuzz-build
	fuzz/run_fuzzers.sh $(FUZZ_BUILD) $(FUZZ_TIME)

# Each target for 60 seconds from a fixed seed (part of .ci/run).
fuzz-smoke: fuzz-build
	FUZZ_SEED=1 fuzz/run_fuzzers.sh $(FUZZ_BUILD) 60

clean:
	rm -rf $(BUILD) $(ASAN_BUILD) $(FUZZ_BUILD) $(TSAN_BUILD) out

help:
	@echo "make [all]          build into $(BUILD)/ (Release): lib/libisocast.so, bin/isocast"
	@echo "make deps           install the Debian packages the build needs (apt-get)"
	@echo "make demo           deps + all, render the sample CT head to out/demo-{skin,bone}.png"
	@echo "make test           deps + all, run every test (ctest)"
	@echo "make bench          all, run 'isocast bench' with its defaults"
	@echo "make study          deps + all + gnuplot/VTK, isocast study into $(STUDY_OUT)/ and VTK's figures"
	@echo "make study-quick    the study's smoke run into out/study-quick/ (CI)"
	@echo "make golden-update  all, rewrite the golden images (ISC_GOLDEN_UPDATE=1)"
	@echo "make asan-test      Debug + ASan/UBSan build in $(ASAN_BUILD)/, run its tests"
	@echo "make tsan-test      ThreadSanitizer build in $(TSAN_BUILD)/, run the thread-rule tests"
	@echo "make valgrind-test  valgrind memcheck of the CLI on a small volume (no errors, no leaks)"
	@echo "make fuzz           clang libFuzzer build in $(FUZZ_BUILD)/, each target FUZZ_TIME=$(FUZZ_TIME) s"
	@echo "make fuzz-smoke     the same, 60 s per target (CI)"
	@echo "make clean          remove $(BUILD)/, $(ASAN_BUILD)/, $(FUZZ_BUILD)/, $(TSAN_BUILD)/ and out/"
