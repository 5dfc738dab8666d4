#include "dbc_reader.h"

#include <cmath>
#include <cstdio>
#include <fstream>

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
  DbcFile file;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r')
      line.pop_back();
    const std::string where = path + ":" + std::to_string(number) + ": ";
    if (line.rfind("BO_ ", 0) == 0) {
      // BO_ <id> <name>: <dlc> <transmitter>
      unsigned long id = 0;
      char name[128] = "";
      int dlc = -1;
      char tx[128] = "";
      int end = 0;
      if (std::sscanf(line.c_str(), "BO_ %lu %127[A-Za-z0-9_]: %d %127s %n", &id, name, &dlc, tx,
                      &end) != 4 ||
          static_cast<std::size_t>(end) != line.size() || dlc < 0 || dlc > 8) {
        error = where + "malformed BO_ line";
        return std::nullopt;
      }
      file.messages.push_back({static_cast<std::uint32_t>(id), name, dlc, tx, {}});
    } else if (line.rfind(" SG_ ", 0) == 0) {
      // SG_ <name> : <start>|<length>@<order><sign> (<scale>,<offset>) [<min>|<max>] "<unit>" <rx>
      DbcSignal s;
      char name[128] = "";
      char order = 0;
      char sign = 0;
      char unit[64] = "";
      int end = 0;
      const int n = std::sscanf(
          line.c_str(), " SG_ %127[A-Za-z0-9_] : %d|%d@%c%c (%lf,%lf) [%lf|%lf] \"%63[^\"]\" %n",
          name, &s.start_bit, &s.length, &order, &sign, &s.scale, &s.offset, &s.minimum, &s.maximum,
          unit, &end);
      // An empty unit ("") leaves %[ unmatched: accept 9 fields when the line has "" there.
      const bool empty_unit = n == 9 && line.find("] \"\"") != std::string::npos;
      if ((n != 10 && !empty_unit) || file.messages.empty() || (order != '0' && order != '1') ||
          (sign != '+' && sign != '-')) {
        error = where + "malformed SG_ line";
        return std::nullopt;
      }
      s.name = name;
      s.unit = empty_unit ? "" : unit;
      s.little_endian = order == '1';
      s.is_signed = sign == '-';
      if (!s.little_endian) {
        error = where + "Motorola byte order is not supported by this reader";
        return std::nullopt;
      }
      if (s.length < 1 || s.length > 64 || s.start_bit < 0 || s.start_bit + s.length > 64 ||
          s.scale == 0.0) {
        error = where + "signal outside the 8-byte payload (or zero scale)";
        return std::nullopt;
      }
      file.messages.back().signals.push_back(std::move(s));
    }
  }
  return file;
}

}  // namespace divsnav::test
