# `unstack live` without hardware: under Debian's fakenect on a real dump, and with no Kinect.
# Alone too: Live.TraceHasOneTrackPerStageWithFrameNumbers needs live to keep enough frames of a
# 1.6 s recording to re-plan once; in a local ctest -j2 it failed once (replans 0), and with two
# busy loops beside it 1 of 5 runs (session 23), 4 of 6 (session 25). It now plays the recording
# three times slower: 6 of 6 passed beside two busy loops.
unstack_add_gtest(test_live SOURCES test_live.cpp
                  LIBS unstack_driver_fakenect unstack_pipeline unstack_geometry TIMEOUT 240 SERIAL)
add_dependencies(test_live unstack)
find_program(FAKENECT_EXE fakenect)
target_compile_definitions(test_live PRIVATE FAKENECT_EXE="${FAKENECT_EXE}")
if(TARGET unstack_synth)
  # Alone: live must keep up with fakenect for its plans to equal replay's. Beside another busy
  # test it dropped 1-2 frames and planned with other region ids (session 22, and session 21's
  # build the same).
  unstack_add_gtest(test_live_plans SOURCES test_live_plans.cpp LIBS unstack_synth unstack_driver_fakenect
                    TIMEOUT 1200 SERIAL)
  add_dependencies(test_live_plans unstack)
  target_compile_definitions(test_live_plans PRIVATE FAKENECT_EXE="${FAKENECT_EXE}")
endif()
