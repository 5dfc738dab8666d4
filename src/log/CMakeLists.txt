# The flight recorder's file format: the project's own MCAP writer and reader, written from the
# MCAP specification (Debian 12 packages no MCAP library).
#  divsnav_log  McapWriter (chunked, zstd, indexed), McapReader, mergeMcapFiles().
#               libzstd for the chunks, zlib for CRC-32.
find_package(zstd REQUIRED CONFIG)
find_package(ZLIB REQUIRED)

add_library(divsnav_log STATIC base64.cpp mcap_format.cpp mcap_writer.cpp mcap_reader.cpp
  mcap_message_iterator.cpp mcap_merge.cpp)
target_include_directories(divsnav_log PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_log PRIVATE zstd::libzstd_shared ZLIB::ZLIB divsnav_warnings)
set_target_properties(divsnav_log PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The flight recorder built on it: records queued by the real-time threads (FlightRecordQueue:
# lock-free, no allocation), their JSON encoding with JSON schemas and JPEG thumbnails
# (libturbojpeg), one MCAP file (FlightLogFile) or the daemon's ring of finalized segments
# (SegmentedFlightLog).
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
add_library(divsnav_flight_log STATIC flight_record.cpp flight_log_json.cpp flight_log_file.cpp
  segmented_flight_log.cpp jpeg_encoder.cpp)
target_include_directories(divsnav_flight_log PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(divsnav_flight_log PUBLIC divsnav_log
  PRIVATE nlohmann_json::nlohmann_json PkgConfig::TURBOJPEG divsnav_warnings)
set_target_properties(divsnav_flight_log PROPERTIES POSITION_INDEPENDENT_CODE ON)
