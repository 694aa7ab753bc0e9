add_library(unstack_synth scene.cpp generator.cpp ground_truth.cpp renderer.cpp recording.cpp
            ground_truth_json.cpp)
target_link_libraries(unstack_synth PUBLIC unstack_core unstack_support PRIVATE unstack_warnings
                      nlohmann_json::nlohmann_json)

# Sanitizer builds: the ray caster is the test-data generator of most of the suite (every synth:
# source, every synthetic scene a test renders), and under ASan it ran at about a tenth of its
# Release speed: most of the ASan suite's time went into rendering test input, not into the code
# the tests check (docs/HARDENING.md, "Sanitizers", sessions 5-7). So in the libraries it is
# compiled without instrumentation. test_synth (tests/unit/synth), the renderer's own tests,
# compiles renderer.cpp into itself with the sanitizers on, so the renderer stays checked where
# it is the code under test. UNSTACK_SANITIZE_RENDERER=ON instruments it everywhere.
option(UNSTACK_SANITIZE_RENDERER "Sanitizer builds: instrument the synthetic renderer in the libraries too" OFF)
if((UNSTACK_SANITIZE_ADDRESS OR UNSTACK_SANITIZE_THREAD) AND NOT UNSTACK_SANITIZE_RENDERER)
  set_source_files_properties(renderer.cpp PROPERTIES COMPILE_OPTIONS "-fno-sanitize=all")
endif()
