# Bounded soak (UNSTACK_SOAK_SECONDS, default 60): a looped replay with scene changes, memory and
# latency compared between the start and the end of the run (docs/HARDENING.md, "Soak").
# It measures the Release binary's memory and latency: a sanitizer build (whose memory is its
# quarantine and shadow) does not build it.
if(NOT UNSTACK_SANITIZE_ADDRESS AND NOT UNSTACK_SANITIZE_THREAD)
  unstack_add_gtest(test_soak SOURCES test_soak.cpp LIBS nlohmann_json::nlohmann_json unstack_synth
                    TIMEOUT 3600)
  add_dependencies(test_soak unstack)
endif()
