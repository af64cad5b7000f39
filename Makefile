# Thin wrapper over CMake. `make demo` and `make test` work on a fresh Debian 12 machine.
BUILD_DIR ?= build
JOBS ?= $(shell nproc)
FAEP := $(BUILD_DIR)/bin/faep
# Sanitizer build (clang, ASan + UBSan), shared by `make test-asan` and `make fuzz`.
ASAN_DIR ?= build-asan
SANITIZE_FLAGS := -O1 -g -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
# ThreadSanitizer build (clang) of the server, the live-mode and the parallel-search tests, `make test-tsan`.
TSAN_DIR ?= build-tsan
TSAN_FLAGS := -O1 -g -fsanitize=thread -fno-omit-frame-pointer
FUZZ_SECONDS ?= 60
SOAK_SECONDS ?= 600

.PHONY: deps configure build build-faep demo demo-view test bench clean configure-asan test-asan configure-tsan test-tsan fuzz soak

deps:
	@scripts/install-deps

configure: deps
	@cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release > $(BUILD_DIR).configure.log 2>&1 || (cat $(BUILD_DIR).configure.log; exit 1)

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)

# Only the faep executable (what demo and demo-view run).
build-faep: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS) --target faep

demo: build-faep
	@$(FAEP) explore --scene office --planner faep --seed 1 --out out/demo
	@echo "report: out/demo/report.json  (page: out/demo/report.html)"

# The same flight, paced in real time, watched live: open http://127.0.0.1:7448/ in a browser.
demo-view: build-faep
	@$(FAEP) explore --scene office --planner faep --seed 1 --out out/demo --view 127.0.0.1:7448 --linger-s 3600
	@echo "report: out/demo/report.json  (page: out/demo/report.html)"

# A failing test runs once more (--repeat until-pass:2): tests that start servers and ROS nodes
# can miss a deadline on a loaded 2-core host; a test that fails twice fails the suite.
test: build
	@cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS) --repeat until-pass:2

bench: build
	@scripts/bench

configure-asan: deps
	@cmake -S . -B $(ASAN_DIR) -DCMAKE_BUILD_TYPE=None -DCMAKE_CXX_COMPILER=clang++ \
	  -DCMAKE_CXX_FLAGS="$(SANITIZE_FLAGS)" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
	  -DFAEP_BUILD_BENCH=OFF -DFAEP_FUZZ=ON -DFAEP_TEST_TIMEOUT_SCALE=4 > $(ASAN_DIR).configure.log 2>&1 || (cat $(ASAN_DIR).configure.log; exit 1)

# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer (not part of `make test`).
# Reports go to files in ASAN_LOGS, so that one in a child process whose exit status a test does not
# check still fails the target.
ASAN_LOGS = $(abspath $(ASAN_DIR))/sanitizer-logs
test-asan: configure-asan
	@cmake --build $(ASAN_DIR) -j $(JOBS)
	@rm -rf $(ASAN_LOGS) && mkdir -p $(ASAN_LOGS)
	@cd $(ASAN_DIR) && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:log_path=$(ASAN_LOGS)/asan \
	  UBSAN_OPTIONS=print_stacktrace=1:log_path=$(ASAN_LOGS)/ubsan ctest --output-on-failure -j $(JOBS); rc=$$?; \
	  if [ -n "$$(ls -A $(ASAN_LOGS))" ]; then cat $(ASAN_LOGS)/*; echo "test-asan: sanitizer reports in $(ASAN_LOGS)"; exit 1; fi; \
	  exit $$rc

configure-tsan: deps
	@cmake -S . -B $(TSAN_DIR) -DCMAKE_BUILD_TYPE=None -DCMAKE_CXX_COMPILER=clang++ \
	  -DCMAKE_CXX_FLAGS="$(TSAN_FLAGS)" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=thread" \
	  -DFAEP_BUILD_BENCH=OFF > $(TSAN_DIR).configure.log 2>&1 || (cat $(TSAN_DIR).configure.log; exit 1)

# Under ThreadSanitizer: the live-mode tests (planner thread beside ingestion, LiveIngest hand-overs,
# live delivery), the session threads (failure, planning budget), the tour's parallel path searches,
# the simulator's render-ahead worker, and the server and hostile-input tests; the server they start
# is the instrumented faep, and a report makes it exit non-zero (not part of `make test`).
TSAN_TESTS := faep server_test live_ingest_test live_delivery_test session_failure_test tour_planner_test parallel_test \
  depth_renderer_test explore_cli_test hostile_test hostile_server_test hostile_fairness_test
test-tsan: configure-tsan
	@cmake --build $(TSAN_DIR) -j $(JOBS) --target $(TSAN_TESTS)
	@cd $(TSAN_DIR) && TSAN_OPTIONS=halt_on_error=1:exitcode=66 ctest --output-on-failure \
	  -R "Live|ServerTest|ServerSession|TourPlanner|ParallelFor|AheadRenderer|RenderAhead|Hostile"

# libFuzzer over framing, JSON decoding and message validation for FUZZ_SECONDS (default 60),
# seeded with the examples of proto-json/PROTOCOL.md and the inputs of past findings (fuzz/regressions);
# then whole sessions through the real server for FUZZ_SECONDS, on the corpus kept in fuzz/sessions
# (new inputs are added to it: commit them).
fuzz: configure-asan
	@cmake --build $(ASAN_DIR) -j $(JOBS) --target fuzz_protocol fuzz_session
	@python3 fuzz/make_corpus.py proto-json/PROTOCOL.md $(ASAN_DIR)/fuzz-seeds
	@mkdir -p $(ASAN_DIR)/fuzz-work $(ASAN_DIR)/fuzz-artifacts fuzz/sessions
	@$(ASAN_DIR)/bin/fuzz_protocol -max_total_time=$(FUZZ_SECONDS) -print_final_stats=1 -max_len=8192 \
	  -artifact_prefix=$(ASAN_DIR)/fuzz-artifacts/ $(ASAN_DIR)/fuzz-work $(ASAN_DIR)/fuzz-seeds fuzz/regressions
	@ASAN_OPTIONS=detect_leaks=0 $(ASAN_DIR)/bin/fuzz_session -max_total_time=$(FUZZ_SECONDS) -print_final_stats=1 -len_control=0 \
	  -max_len=4096 -timeout=60 -artifact_prefix=$(ASAN_DIR)/fuzz-artifacts/ fuzz/sessions

# 4 simulated vehicles against one server for SOAK_SECONDS (default 600): RSS, errors, drops.
soak: build
	@scripts/soak --duration $(SOAK_SECONDS) --bin $(FAEP)

clean:
	rm -rf $(BUILD_DIR) $(BUILD_DIR).configure.log $(ASAN_DIR) $(ASAN_DIR).configure.log $(TSAN_DIR) $(TSAN_DIR).configure.log
