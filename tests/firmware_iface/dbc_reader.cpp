#include "dbc_reader.h"

#include <cmath>
#include <fstream>
#include <regex>

namespace divsnav::test {

namespace {

std::uint64_t toBits(const std::array<std::uint8_t, 8>& data) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i)
    v = (v << 8) | data[static_cast<std::size_t>(i)];
  return v;
}

void fromBits(std::uint64_t v, std::array<std::uint8_t, 8>& data) {
  for (std::size_t i = 0; i < 8; ++i)
    data[i] = static_cast<std::uint8_t>(v >> (8 * i));
}

std::uint64_t mask(int length) {
  return length >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << length) - 1;
}

}  // namespace

std::int64_t DbcSignal::decodeRaw(const std::array<std::uint8_t, 8>& data) const {
  std::uint64_t raw = (toBits(data) >> start_bit) & mask(length);
  if (is_signed && length < 64 && (raw >> (length - 1)) != 0)
    raw |= ~mask(length);
  return static_cast<std::int64_t>(raw);
}

double DbcSignal::decode(const std::array<std::uint8_t, 8>& data) const {
  const std::int64_t raw = decodeRaw(data);
  const double value =
      is_signed ? static_cast<double>(raw) : static_cast<double>(static_cast<std::uint64_t>(raw));
  return value * scale + offset;
}

void DbcSignal::encode(double physical, std::array<std::uint8_t, 8>& data) const {
  const auto raw = static_cast<std::int64_t>(std::llround((physical - offset) / scale));
  std::uint64_t bits = toBits(data);
  bits &= ~(mask(length) << start_bit);
  bits |= (static_cast<std::uint64_t>(raw) & mask(length)) << start_bit;
  fromBits(bits, data);
}

const DbcSignal* DbcMessage::signal(const std::string& wanted) const {
  for (const auto& s : signals) {
    if (s.name == wanted)
      return &s;
  }
  return nullptr;
}

const DbcMessage* DbcFile::message(const std::string& wanted) const {
  for (const auto& m : messages) {
    if (m.name == wanted)
      return &m;
  }
  return nullptr;
}

std::optional<DbcFile> readDbc(const std::string& path, std::string& error) {
  std::ifstream in(path);
  if (!in) {
    error = path + ": cannot open";
    return std::nullopt;
  }
  static const std::regex bo(R"(^BO_\s+(\d+)\s+(\w+)\s*:\s*(\d+)\s+(\w+)\s*$)");
  static const std::regex sg(
      R"(^\s+SG_\s+(\w+)\s*:\s*(\d+)\|(\d+)@([01])([+-])\s*\(([^,]+),([^)]+)\)\s*\[([^|]+)\|([^\]]+)\]\s*"([^"]*)\"\s*(.*)$)");
  DbcFile file;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r')
      line.pop_back();
    const std::string where = path + ":" + std::to_string(number) + ": ";
    std::smatch m;
    if (line.rfind("BO_ ", 0) == 0) {
      if (!std::regex_match(line, m, bo)) {
        error = where + "malformed BO_ line";
        return std::nullopt;
      }
      DbcMessage msg;
      msg.id = static_cast<std::uint32_t>(std::stoul(m[1]));
      msg.name = m[2];
      msg.dlc = std::stoi(m[3]);
      msg.transmitter = m[4];
      file.messages.push_back(std::move(msg));
    } else if (line.find("SG_ ") != std::string::npos && line.rfind(" ", 0) == 0) {
      if (!std::regex_match(line, m, sg) || file.messages.empty()) {
        error = where + "malformed SG_ line";
        return std::nullopt;
      }
      DbcSignal s;
      s.name = m[1];
      s.start_bit = std::stoi(m[2]);
      s.length = std::stoi(m[3]);
      s.little_endian = m[4] == "1";
      s.is_signed = m[5] == "-";
      s.scale = std::stod(m[6]);
      s.offset = std::stod(m[7]);
      s.minimum = std::stod(m[8]);
      s.maximum = std::stod(m[9]);
      s.unit = m[10];
      if (!s.little_endian) {
        error = where + "Motorola byte order is not supported by this reader";
        return std::nullopt;
      }
      if (s.length < 1 || s.length > 64 || s.start_bit + s.length > 64) {
        error = where + "signal outside the 8-byte payload";
        return std::nullopt;
      }
      file.messages.back().signals.push_back(std::move(s));
    }
  }
  return file;
}

}  // namespace divsnav::test
