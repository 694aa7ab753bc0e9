add_library(unstack_support relations.cpp inference.cpp order.cpp)
target_link_libraries(unstack_support PUBLIC unstack_core PRIVATE unstack_warnings)
