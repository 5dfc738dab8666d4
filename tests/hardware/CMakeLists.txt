# Tests of the hardware backends (host-only and, with label "kernel", in the qemu guest).
# be developed side by side; a missing file simply leaves its backend out.
include(${CMAKE_CURRENT_SOURCE_DIR}/camera.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/button.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/can.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/clock.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/led.cmake OPTIONAL)
