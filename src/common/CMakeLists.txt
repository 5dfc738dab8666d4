# Services above the core method that do I/O, shared by the daemon, the simulator and the
# tools (not the core: it has no I/O and no Linux headers).
#  divsnav_common           monotonicNowNs() (the one time base), writeFileAtomically()
#                           (write, fsync, rename: DESIGN.md §6) and CPU affinity. libc only.
#  divsnav_sequence_folder  sequence folders (DESIGN.md §4): SequenceReader, SequenceWriter,
#                           the odometry.csv parser. OpenCV's imgcodecs for the frames.
add_library(divsnav_common STATIC clock.cpp atomic_file.cpp cpu_affinity.cpp)
target_include_directories(divsnav_common PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_common PRIVATE divsnav_warnings)
set_target_properties(divsnav_common PROPERTIES POSITION_INDEPENDENT_CODE ON)

find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
add_library(divsnav_sequence_folder STATIC sequence_folder.cpp)
target_include_directories(divsnav_sequence_folder PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_sequence_folder
  PUBLIC opencv_core
  PRIVATE divsnav_common opencv_imgcodecs divsnav_warnings)
set_target_properties(divsnav_sequence_folder PROPERTIES POSITION_INDEPENDENT_CODE ON)
