// The DBC file and the C header describe the same protocol: every message id, DLC and signal
// (start, length, byte order, sign, scale, offset) agrees, checked by packing values with the
// C functions and decoding them with the DBC's definitions, and the other way round.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <map>
#include <random>
#include <set>
#include <string>

#include "dbc_reader.h"
#include "divsnav_can.h"

namespace {

using divsnav::test::DbcFile;
using divsnav::test::DbcMessage;
using divsnav::test::DbcSignal;
using Bytes = std::array<std::uint8_t, 8>;
using Values = std::map<std::string, double>;

/// The C side of one message: how to pack physical values and read them back.
struct CMessage {
  std::string name;
  std::uint32_t command;
  std::function<std::uint8_t(const Values&, Bytes&)> pack;
  std::function<bool(const Bytes&, std::uint8_t, Values&)> unpack;
  std::set<std::string> signals;
};

std::int32_t toCounts(double rad) {
  return static_cast<std::int32_t>(std::llround(rad / DIVSNAV_CAN_POSITION_RAD_PER_COUNT));
}

std::vector<CMessage> cMessages() {
  std::vector<CMessage> all;
  all.push_back({"HEARTBEAT",
                 DIVSNAV_CAN_CMD_HEARTBEAT,
                 [](const Values& v, Bytes& d) {
                   divsnav_can_heartbeat m{};
                   m.error_bits = static_cast<std::uint32_t>(v.at("error_bits"));
                   m.state = static_cast<std::uint8_t>(v.at("state"));
                   m.alive_counter = static_cast<std::uint8_t>(v.at("alive_counter"));
                   m.command_age_ms = static_cast<std::uint16_t>(v.at("command_age"));
                   return divsnav_can_pack_heartbeat(&m, d.data());
                 },
                 [](const Bytes& d, std::uint8_t dlc, Values& v) {
                   divsnav_can_heartbeat m{};
                   if (!divsnav_can_unpack_heartbeat(&m, d.data(), dlc))
                     return false;
                   v = {{"error_bits", m.error_bits},
                        {"state", m.state},
                        {"alive_counter", m.alive_counter},
                        {"command_age", m.command_age_ms}};
                   return true;
                 },
                 {"error_bits", "state", "alive_counter", "command_age"}});
  all.push_back({"ESTOP",
                 DIVSNAV_CAN_CMD_ESTOP,
                 [](const Values&, Bytes&) { return std::uint8_t{DIVSNAV_CAN_DLC_ESTOP}; },
                 [](const Bytes&, std::uint8_t dlc, Values& v) {
                   v = {};
                   return dlc == DIVSNAV_CAN_DLC_ESTOP;
                 },
                 {}});
  all.push_back({"ENCODER_POSITIONS",
                 DIVSNAV_CAN_CMD_ENCODER_POSITIONS,
                 [](const Values& v, Bytes& d) {
                   divsnav_can_encoder_positions m{toCounts(v.at("left_position")),
                                                   toCounts(v.at("right_position"))};
                   return divsnav_can_pack_encoder_positions(&m, d.data());
                 },
                 [](const Bytes& d, std::uint8_t dlc, Values& v) {
                   divsnav_can_encoder_positions m{};
                   if (!divsnav_can_unpack_encoder_positions(&m, d.data(), dlc))
                     return false;
                   v = {{"left_position", divsnav_can_counts_to_rad(m.left_counts)},
                        {"right_position", divsnav_can_counts_to_rad(m.right_counts)}};
                   return true;
                 },
                 {"left_position", "right_position"}});
  all.push_back({"ENCODER_VELOCITIES",
                 DIVSNAV_CAN_CMD_ENCODER_VELOCITIES,
                 [](const Values& v, Bytes& d) {
                   divsnav_can_encoder_velocities m{};
                   m.left_rad_s = static_cast<float>(v.at("left_velocity"));
                   m.right_rad_s = static_cast<float>(v.at("right_velocity"));
                   m.sample_counter = static_cast<std::uint8_t>(v.at("sample_counter"));
                   return divsnav_can_pack_encoder_velocities(&m, d.data());
                 },
                 [](const Bytes& d, std::uint8_t dlc, Values& v) {
                   divsnav_can_encoder_velocities m{};
                   if (!divsnav_can_unpack_encoder_velocities(&m, d.data(), dlc))
                     return false;
                   v = {{"left_velocity", static_cast<double>(m.left_rad_s)},
                        {"right_velocity", static_cast<double>(m.right_rad_s)},
                        {"sample_counter", m.sample_counter}};
                   return true;
                 },
                 {"left_velocity", "right_velocity", "sample_counter"}});
  all.push_back({"SET_WHEEL_VELOCITY",
                 DIVSNAV_CAN_CMD_SET_WHEEL_VELOCITY,
                 [](const Values& v, Bytes& d) {
                   divsnav_can_set_wheel_velocity m{};
                   m.left_rad_s = static_cast<float>(v.at("left_velocity_setpoint"));
                   m.right_rad_s = static_cast<float>(v.at("right_velocity_setpoint"));
                   return divsnav_can_pack_set_wheel_velocity(&m, d.data());
                 },
                 [](const Bytes& d, std::uint8_t dlc, Values& v) {
                   divsnav_can_set_wheel_velocity m{};
                   if (!divsnav_can_unpack_set_wheel_velocity(&m, d.data(), dlc))
                     return false;
                   v = {{"left_velocity_setpoint", static_cast<double>(m.left_rad_s)},
                        {"right_velocity_setpoint", static_cast<double>(m.right_rad_s)}};
                   return true;
                 },
                 {"left_velocity_setpoint", "right_velocity_setpoint"}});
  all.push_back({"SET_COMMAND_TIMEOUT",
                 DIVSNAV_CAN_CMD_SET_COMMAND_TIMEOUT,
                 [](const Values& v, Bytes& d) {
                   divsnav_can_set_command_timeout m{};
                   m.timeout_ms = static_cast<std::uint16_t>(v.at("command_timeout"));
                   return divsnav_can_pack_set_command_timeout(&m, d.data());
                 },
                 [](const Bytes& d, std::uint8_t dlc, Values& v) {
                   divsnav_can_set_command_timeout m{};
                   if (!divsnav_can_unpack_set_command_timeout(&m, d.data(), dlc))
                     return false;
                   v = {{"command_timeout", m.timeout_ms}};
                   return true;
                 },
                 {"command_timeout"}});
  all.push_back({"SET_LIMITS",
                 DIVSNAV_CAN_CMD_SET_LIMITS,
                 [](const Values& v, Bytes& d) {
                   divsnav_can_set_limits m{};
                   m.max_velocity_rad_s = static_cast<float>(v.at("max_velocity"));
                   m.max_accel_rad_s2 = static_cast<float>(v.at("max_accel"));
                   return divsnav_can_pack_set_limits(&m, d.data());
                 },
                 [](const Bytes& d, std::uint8_t dlc, Values& v) {
                   divsnav_can_set_limits m{};
                   if (!divsnav_can_unpack_set_limits(&m, d.data(), dlc))
                     return false;
                   v = {{"max_velocity", static_cast<double>(m.max_velocity_rad_s)},
                        {"max_accel", static_cast<double>(m.max_accel_rad_s2)}};
                   return true;
                 },
                 {"max_velocity", "max_accel"}});
  all.push_back({"CLEAR_ERRORS",
                 DIVSNAV_CAN_CMD_CLEAR_ERRORS,
                 [](const Values&, Bytes&) { return std::uint8_t{DIVSNAV_CAN_DLC_CLEAR_ERRORS}; },
                 [](const Bytes&, std::uint8_t dlc, Values& v) {
                   v = {};
                   return dlc == DIVSNAV_CAN_DLC_CLEAR_ERRORS;
                 },
                 {}});
  return all;
}

/// Physical value of raw integer \a raw in \a s.
double physical(const DbcSignal& s, std::int64_t raw) {
  return static_cast<double>(raw) * s.scale + s.offset;
}

/// Sample raw values for \a s: extremes, zero, one, minus one and random ones, taken from the
/// signal's DBC range [minimum, maximum] so that a value the C side must saturate never
/// appears (saturation has its own test).
std::vector<std::int64_t> sampleRaws(const DbcSignal& s, std::mt19937_64& rng) {
  const auto lo = static_cast<std::int64_t>(std::llround((s.minimum - s.offset) / s.scale));
  const auto hi = static_cast<std::int64_t>(std::llround((s.maximum - s.offset) / s.scale));
  std::vector<std::int64_t> raws{lo, hi};
  for (std::int64_t r : {std::int64_t{0}, std::int64_t{1}, std::int64_t{-1}}) {
    if (r >= lo && r <= hi)
      raws.push_back(r);
  }
  std::uniform_int_distribution<std::int64_t> any(lo, hi);
  for (int i = 0; i < 40; ++i)
    raws.push_back(any(rng));
  return raws;
}

class DbcAgreement : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string error;
    auto parsed = divsnav::test::readDbc(DIVSNAV_CAN_DBC_PATH, error);
    ASSERT_TRUE(parsed.has_value()) << error;
    dbc_ = std::move(*parsed);
  }
  DbcFile dbc_;
};

TEST_F(DbcAgreement, EveryProtocolCommandHasADbcMessageWithTheSameIdAndDlc) {
  // GIVEN the DBC written for the default node and the C header's command table
  // WHEN every command id 0 … 31 the C header defines is looked up in the DBC by id
  // THEN it exists, and its DLC is the C DLC; and the DBC holds nothing else
  std::size_t defined = 0;
  for (std::uint32_t cmd = 0; cmd <= DIVSNAV_CAN_COMMAND_MASK; ++cmd) {
    const int dlc = divsnav_can_dlc_of(cmd);
    if (dlc < 0)
      continue;
    ++defined;
    const std::uint32_t id = divsnav_can_id(DIVSNAV_CAN_DEFAULT_NODE_ID, cmd);
    const DbcMessage* found = nullptr;
    for (const auto& m : dbc_.messages) {
      if (m.id == id)
        found = &m;
    }
    ASSERT_NE(found, nullptr) << "command " << cmd << " (id " << id << ") missing from the DBC";
    EXPECT_EQ(found->dlc, dlc) << found->name;
  }
  EXPECT_EQ(dbc_.messages.size(), defined);
  EXPECT_EQ(defined, cMessages().size());
}

TEST_F(DbcAgreement, SignalsMatchTheCPackFunctionsBitForBit) {
  std::mt19937_64 rng(4);
  for (const CMessage& c : cMessages()) {
    SCOPED_TRACE(c.name);
    const DbcMessage* m = dbc_.message(c.name);
    ASSERT_NE(m, nullptr);
    // GIVEN the DBC message of the same name, with the same id and exactly the C signals
    EXPECT_EQ(m->id, divsnav_can_id(DIVSNAV_CAN_DEFAULT_NODE_ID, c.command));
    std::set<std::string> names;
    std::uint64_t used = 0;
    for (const auto& s : m->signals) {
      names.insert(s.name);
      const std::uint64_t bits =
          (s.length >= 64 ? ~std::uint64_t{0} : ((std::uint64_t{1} << s.length) - 1))
          << s.start_bit;
      EXPECT_EQ(used & bits, 0u) << s.name << " overlaps another signal";
      used |= bits;
      EXPECT_LE(s.start_bit + s.length, m->dlc * 8) << s.name << " lies beyond the DLC";
    }
    EXPECT_EQ(names, c.signals);

    // Each round sets every signal to one of its sample values (signals cycle independently).
    std::map<std::string, std::vector<std::int64_t>> samples;
    std::size_t rounds = 1;
    for (const auto& s : m->signals) {
      samples[s.name] = sampleRaws(s, rng);
      rounds = std::max(rounds, samples[s.name].size());
    }
    for (std::size_t round = 0; round < rounds; ++round) {
      Values values;
      Bytes by_dbc{};
      for (const auto& s : m->signals) {
        const auto& raws = samples[s.name];
        const double v = physical(s, raws[(round * 7 + raws.size() / 2) % raws.size()]);
        values[s.name] = v;
        s.encode(v, by_dbc);
      }
      // WHEN the C side packs the values
      Bytes by_c{};
      const std::uint8_t dlc = c.pack(values, by_c);
      // THEN the DLC and the bytes are what the DBC definition encodes
      ASSERT_EQ(dlc, m->dlc);
      EXPECT_EQ(by_c, by_dbc) << "round " << round;
      // AND the DBC decodes every C-packed signal to the value packed
      for (const auto& s : m->signals) {
        EXPECT_NEAR(s.decode(by_c), values[s.name], s.scale * 1e-3) << s.name;
      }
      // AND the C side unpacks the DBC-encoded bytes to the same values
      Values back;
      ASSERT_TRUE(c.unpack(by_dbc, dlc, back));
      for (const auto& [name, v] : values) {
        const DbcSignal* s = m->signal(name);
        // float fields carry about 7 significant digits: allow that, and never a whole step.
        EXPECT_NEAR(back[name], v, std::max(s->scale * 1e-3, std::abs(v) * 1e-6)) << name;
      }
    }
  }
}

TEST_F(DbcAgreement, RandomPayloadsDecodeAlikeInCAndDbc) {
  // GIVEN random payloads, so every bit of every field is exercised over the C types' full
  // ranges (a DBC signal one bit short of its C field would pass the packing test above)
  std::mt19937_64 rng(11);
  for (const CMessage& c : cMessages()) {
    SCOPED_TRACE(c.name);
    const DbcMessage* m = dbc_.message(c.name);
    ASSERT_NE(m, nullptr);
    for (int i = 0; i < 200; ++i) {
      Bytes d{};
      const std::uint64_t bits = rng();
      for (std::size_t k = 0; k < 8; ++k)
        d[k] = static_cast<std::uint8_t>(bits >> (8 * k));
      // WHEN the C side and the DBC both decode them
      Values by_c;
      ASSERT_TRUE(c.unpack(d, static_cast<std::uint8_t>(m->dlc), by_c));
      // THEN they agree on every signal
      for (const auto& s : m->signals) {
        const double v = by_c.at(s.name);
        EXPECT_NEAR(s.decode(d), v, std::max(s.scale * 1e-3, std::abs(v) * 1e-6)) << s.name;
      }
    }
  }
}

TEST_F(DbcAgreement, DbcSignalRangesMatchWhatTheCSideSaturatesTo) {
  // GIVEN a velocity far beyond the int16 range of SET_WHEEL_VELOCITY
  divsnav_can_set_wheel_velocity in{1e6f, -1e6f};
  Bytes d{};
  (void)divsnav_can_pack_set_wheel_velocity(&in, d.data());
  // WHEN the DBC decodes the saturated payload
  const DbcMessage* m = dbc_.message("SET_WHEEL_VELOCITY");
  ASSERT_NE(m, nullptr);
  // THEN the values sit exactly on the DBC's declared maximum and minimum
  EXPECT_DOUBLE_EQ(m->signal("left_velocity_setpoint")->decode(d),
                   m->signal("left_velocity_setpoint")->maximum);
  EXPECT_DOUBLE_EQ(m->signal("right_velocity_setpoint")->decode(d),
                   m->signal("right_velocity_setpoint")->minimum);
}

TEST(DbcReader, RejectsAMissingFileAndMalformedLines) {
  // GIVEN a path that does not exist and a file with a broken SG_ line
  std::string error;
  EXPECT_FALSE(divsnav::test::readDbc("/nonexistent/x.dbc", error).has_value());
  EXPECT_NE(error.find("cannot open"), std::string::npos);
  const std::string path = ::testing::TempDir() + "/broken.dbc";
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("BO_ 33 HEARTBEAT: 8 X\n SG_ state : 32|8@1+ (1,0 [0|255] \"\" Y\n", f);
    std::fclose(f);
  }
  // WHEN it is read  THEN the error names the file and line
  EXPECT_FALSE(divsnav::test::readDbc(path, error).has_value());
  EXPECT_NE(error.find("broken.dbc:2: malformed SG_"), std::string::npos) << error;
}

}  // namespace
