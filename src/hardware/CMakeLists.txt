# Hardware backends. Each backend keeps its own rules in a .cmake file here so that they can
# be developed side by side; a missing file simply leaves its backend out.
include(${CMAKE_CURRENT_SOURCE_DIR}/camera.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/button.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/can.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/drive_base.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/clock.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/led.cmake OPTIONAL)
