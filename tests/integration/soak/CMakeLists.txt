# Bounded soak (UNSTACK_SOAK_SECONDS, default 60): a looped replay with scene changes, memory and
# latency compared between the start and the end of the run (docs/HARDENING.md, "Soak").
unstack_add_gtest(test_soak SOURCES test_soak.cpp LIBS nlohmann_json::nlohmann_json unstack_synth TIMEOUT 3600)
add_dependencies(test_soak unstack)
