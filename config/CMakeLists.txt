# The configuration header the customer edits; header-only, depends on nothing.
add_library(config INTERFACE)
target_include_directories(config INTERFACE ${PROJECT_SOURCE_DIR})
target_compile_features(config INTERFACE cxx_std_20)
# Eigen checks at run time that nothing allocates where tests forbid it (no cost on fixed-size
# paths: the check sits only on Eigen's heap path).
target_compile_definitions(config INTERFACE EIGEN_RUNTIME_NO_MALLOC)
target_link_libraries(config INTERFACE Eigen3::Eigen)
