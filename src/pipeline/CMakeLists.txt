# Thread hand-offs (DESIGN.md §3): SpscRing and LatestSlot, header-only, lock-free, no
# allocation after construction, no Linux headers. The daemon's threads and the tests link this.
add_library(divsnav_pipeline INTERFACE)
target_include_directories(divsnav_pipeline INTERFACE ${PROJECT_SOURCE_DIR}/include)
target_compile_features(divsnav_pipeline INTERFACE cxx_std_20)
