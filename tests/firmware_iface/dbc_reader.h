#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace divsnav::test {

/// \brief One SG_ line of a DBC file.
struct DbcSignal {
  std::string name;
  int start_bit = 0;          ///< DBC start bit (Intel: least significant bit)
  int length = 0;             ///< bits, 1 … 64
  bool little_endian = true;  ///< @1 (Intel); @0 (Motorola) is rejected by the reader
  bool is_signed = false;     ///< "-" after the byte order
  double scale = 1.0;
  double offset = 0.0;
  double minimum = 0.0;
  double maximum = 0.0;
  std::string unit;

  /// \brief Physical value of this signal in \a data (raw · scale + offset).
  [[nodiscard]] double decode(const std::array<std::uint8_t, 8>& data) const;
  /// \brief Raw integer of this signal in \a data (sign-extended when signed).
  [[nodiscard]] std::int64_t decodeRaw(const std::array<std::uint8_t, 8>& data) const;
  /// \brief Writes round((physical − offset)/scale) into this signal's bits of \a data.
  void encode(double physical, std::array<std::uint8_t, 8>& data) const;
};

/// \brief One BO_ block of a DBC file.
struct DbcMessage {
  std::uint32_t id = 0;
  std::string name;
  int dlc = 0;
  std::string transmitter;
  std::vector<DbcSignal> signals;

  [[nodiscard]] const DbcSignal* signal(const std::string& name) const;
};

/// \brief The messages of a DBC file (BO_ and SG_ lines; everything else is skipped).
struct DbcFile {
  std::vector<DbcMessage> messages;
  [[nodiscard]] const DbcMessage* message(const std::string& name) const;
};

/// \brief Parses the DBC file at \a path.
/// \param[out] error the first problem (file:line: what) when parsing fails.
/// \return std::nullopt on any unreadable or malformed BO_/SG_ line.
[[nodiscard]] std::optional<DbcFile> readDbc(const std::string& path, std::string& error);

}  // namespace divsnav::test
