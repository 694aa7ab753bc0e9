# What a person sees (include/unstack/viz/): overlays, video, DOT graphs and the viewer window.
# OpenCV's highgui and videoio are used here only; X11 only to ask whether a display answers
# before OpenCV's Qt backend would abort on an unreachable one.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs highgui videoio)
find_package(X11)
find_package(Threads REQUIRED)
add_library(unstack_viz scene_view.cpp overlay.cpp dot.cpp ground_truth.cpp sinks.cpp viewer.cpp
            cv_image.cpp)
target_include_directories(unstack_viz PUBLIC ${PROJECT_SOURCE_DIR}/include
                           PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(unstack_viz PUBLIC unstack_core unstack_support unstack_synth
                      PRIVATE unstack_warnings opencv_core opencv_imgproc opencv_imgcodecs
                      opencv_highgui opencv_videoio Threads::Threads)
if(X11_FOUND)
  target_link_libraries(unstack_viz PRIVATE X11::X11)
  target_compile_definitions(unstack_viz PRIVATE UNSTACK_VIZ_HAVE_X11=1)
else()
  target_compile_definitions(unstack_viz PRIVATE UNSTACK_VIZ_HAVE_X11=0)
endif()
