#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "control_test_client.h"
#include "divsnav/daemon/control_server.h"
#include "request_fuzzer.h"
#include "scratch_dir.h"

namespace divsnav::daemon {
namespace {

using nlohmann::json;
using testing::ControlTestClient;
using testing::RequestFuzzer;

// Answers from a script: status → {"mode":"idle","calls":N}; routes.show → refused;
// pause → throws; routes.list → a result of `big_bytes` bytes; anything else → {"cmd":name}.
class ScriptedHandler : public ControlHandler {
 public:
  ControlReply handle(const ControlRequest& request) override {
    std::lock_guard<std::mutex> lock(mutex_);
    seen_.push_back(std::string(commandName(request.cmd)));
    switch (request.cmd) {
      case Command::kStatus:
        return json{{"mode", "idle"}, {"calls", seen_.size()}};
      case Command::kRoutesShow:
        return refused("no route named " + request.args.at("name").get<std::string>());
      case Command::kPause:
        throw std::runtime_error("scripted failure");
      case Command::kRoutesList:
        return json{{"blob", std::string(big_bytes, 'r')}};
      default:
        return json{{"cmd", commandName(request.cmd)}};
    }
  }
  std::vector<std::string> seen() {
    std::lock_guard<std::mutex> lock(mutex_);
    return seen_;
  }
  std::size_t big_bytes = 16;

 private:
  std::mutex mutex_;
  std::vector<std::string> seen_;
};

// A server on a temp socket, served by a thread until the fixture ends.
class ControlServerTest : public ::testing::Test {
 protected:
  void start(ControlServerOptions options = {}) {
    server_ = std::make_unique<ControlServer>(handler_, options);
    const auto error = server_->listen(socket());
    ASSERT_FALSE(error) << *error;
    thread_ = std::thread([this] { run_error_ = server_->run(); });
  }
  void stop() {
    if (thread_.joinable()) {
      server_->requestStop();
      thread_.join();
      EXPECT_FALSE(run_error_) << *run_error_;
    }
  }
  void TearDown() override { stop(); }

  std::filesystem::path socket() const { return dir_.path() / "divsd.sock"; }

  json call(ControlTestClient& client, const std::string& line) {
    EXPECT_TRUE(client.send(line + "\n"));
    const auto reply = client.readLine();
    if (!reply) {
      ADD_FAILURE() << "no reply to " << line;
      return nullptr;
    }
    EXPECT_TRUE(json::accept(*reply)) << *reply;
    return json::parse(*reply, nullptr, false);
  }

  divsnav::test::ScratchDir dir_{"divsnav-ctl"};
  ScriptedHandler handler_;
  std::unique_ptr<ControlServer> server_;
  std::thread thread_;
  std::optional<std::string> run_error_;
};

constexpr const char* kStatus = R"({"v":1,"id":1,"cmd":"status"})";

TEST_F(ControlServerTest, AnswersResultsRefusalsAndHandlerFailures) {
  start();
  ControlTestClient client;
  ASSERT_TRUE(client.connect(socket()));
  const json ok = call(client, R"({"v":1,"id":41,"cmd":"status"})");
  EXPECT_EQ(ok.at("v"), 1);
  EXPECT_EQ(ok.at("id"), 41);
  EXPECT_EQ(ok.at("ok"), true);
  EXPECT_EQ(ok.at("result").at("mode"), "idle");

  const json no = call(client, R"({"v":1,"id":42,"cmd":"routes.show","args":{"name":"x"}})");
  EXPECT_EQ(no.at("id"), 42);
  EXPECT_EQ(no.at("ok"), false);
  EXPECT_EQ(no.at("error").at("code"), "refused");
  EXPECT_EQ(no.at("error").at("message"), "no route named x");

  const json failed = call(client, R"({"v":1,"id":43,"cmd":"pause"})");
  EXPECT_EQ(failed.at("id"), 43);
  EXPECT_EQ(failed.at("error").at("code"), "internal");
  EXPECT_NE(failed.at("error").at("message").get<std::string>().find("scripted failure"),
            std::string::npos);

  // The connection survives all three.
  EXPECT_EQ(call(client, R"({"v":1,"id":44,"cmd":"teach.stop"})").at("result").at("cmd"),
            "teach.stop");
  EXPECT_EQ(handler_.seen(),
            (std::vector<std::string>{"status", "routes.show", "pause", "teach.stop"}));
}

TEST_F(ControlServerTest, GarbageGetsBadRequestAndTheConnectionStays) {
  start();
  ControlTestClient client;
  ASSERT_TRUE(client.connect(socket()));
  const json garbage = call(client, "this is not json");
  EXPECT_EQ(garbage.at("error").at("code"), "bad_request");
  EXPECT_TRUE(garbage.at("id").is_null());
  EXPECT_EQ(call(client, R"({"v":2,"id":5,"cmd":"status"})").at("error").at("code"),
            "unsupported_version");
  EXPECT_EQ(call(client, R"({"v":1,"id":6,"cmd":"selfdestruct"})").at("error").at("code"),
            "unknown_command");
  EXPECT_EQ(call(client, R"({"v":1,"id":7,"cmd":"sim.button","args":{"press":"x"}})")
                .at("error")
                .at("code"),
            "bad_request");
  // Empty lines are ignored: the next reply is the status's.
  ASSERT_TRUE(client.send("\n\r\n"));
  EXPECT_EQ(call(client, kStatus).at("ok"), true);
  EXPECT_EQ(handler_.seen(), std::vector<std::string>{"status"});
}

TEST_F(ControlServerTest, SeveralClientsAtOnceEachGetTheirOwnRepliesInOrder) {
  start();
  constexpr int kClients = 8;
  constexpr int kRequests = 50;
  std::vector<std::thread> threads;
  std::vector<int> good(kClients, 0);
  for (int c = 0; c < kClients; ++c) {
    threads.emplace_back([&, c] {
      ControlTestClient client;
      if (!client.connect(socket())) {
        return;
      }
      std::string batch;
      for (int i = 0; i < kRequests; ++i) {
        batch += R"({"v":1,"id":)" + std::to_string(c * 1000 + i) + R"(,"cmd":"status"})" + "\n";
      }
      if (!client.send(batch)) {
        return;
      }
      for (int i = 0; i < kRequests; ++i) {
        const auto line = client.readLine();
        if (!line) {
          return;
        }
        const json reply = json::parse(*line, nullptr, false);
        if (reply.is_object() && reply.value("id", -1) == c * 1000 + i &&
            reply.value("ok", false)) {
          ++good[c];
        }
      }
    });
  }
  for (auto& t : threads) {
    t.join();
  }
  for (int c = 0; c < kClients; ++c) {
    EXPECT_EQ(good[c], kRequests) << "client " << c;
  }
  EXPECT_EQ(handler_.seen().size(), static_cast<std::size_t>(kClients * kRequests));
}

TEST_F(ControlServerTest, OversizedLineGetsTooLargeAndOnlyThatClientIsDropped) {
  start();
  ControlTestClient bystander;
  ASSERT_TRUE(bystander.connect(socket()));
  EXPECT_EQ(call(bystander, kStatus).at("ok"), true);

  ControlTestClient big;  // a partial line that grows past the limit
  ASSERT_TRUE(big.connect(socket()));
  ASSERT_TRUE(big.send(std::string(kMaxRequestBytes + 100, 'x')));
  const auto reply = big.readLine();
  ASSERT_TRUE(reply);
  EXPECT_EQ(json::parse(*reply).at("error").at("code"), "too_large");
  EXPECT_TRUE(big.closedByServer());

  ControlTestClient whole;  // a complete line over the limit, then a valid one (never read)
  ASSERT_TRUE(whole.connect(socket()));
  ASSERT_TRUE(whole.send("{" + std::string(kMaxRequestBytes + 10, ' ') + "}\n" + kStatus + "\n"));
  const auto reply2 = whole.readLine();
  ASSERT_TRUE(reply2);
  EXPECT_EQ(json::parse(*reply2).at("error").at("code"), "too_large");
  EXPECT_TRUE(whole.closedByServer());

  // A line of exactly the limit is fine.
  std::string exact = "{";
  exact.append(kMaxRequestBytes - std::strlen(kStatus), ' ');
  exact += kStatus + 1;
  EXPECT_EQ(call(bystander, exact).at("ok"), true);
  EXPECT_EQ(call(bystander, kStatus).at("ok"), true);
  EXPECT_EQ(handler_.seen().size(), 3U);
}

TEST_F(ControlServerTest, HalfWrittenLinesAcrossManyWrites) {
  start();
  ControlTestClient client;
  ASSERT_TRUE(client.connect(socket()));
  const std::string two = std::string(R"({"v":1,"id":1,"cmd":"status"})") + "\n" +
                          R"({"v":1,"id":2,"cmd":"recover"})" + "\n";
  for (const char c : two) {
    ASSERT_TRUE(client.send(std::string(1, c)));
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  const auto first = client.readLine();
  const auto second = client.readLine();
  ASSERT_TRUE(first && second);
  EXPECT_EQ(json::parse(*first).at("id"), 1);
  EXPECT_EQ(json::parse(*second).at("result").at("cmd"), "recover");
  EXPECT_EQ(handler_.seen(), (std::vector<std::string>{"status", "recover"}));
}

TEST_F(ControlServerTest, ClientThatDisconnectsMidLineIsForgotten) {
  start();
  {
    ControlTestClient client;
    ASSERT_TRUE(client.connect(socket()));
    ASSERT_TRUE(client.send(std::string(kStatus) + "\n" + R"({"v":1,"id":2,"cmd":"teach.st)"));
    ASSERT_TRUE(client.readLine());
  }  // closed with half a line sent
  ControlTestClient next;
  ASSERT_TRUE(next.connect(socket()));
  EXPECT_EQ(call(next, kStatus).at("ok"), true);
  EXPECT_EQ(handler_.seen(), (std::vector<std::string>{"status", "status"}));
}

TEST_F(ControlServerTest, ClientThatHalfClosesStillGetsItsReplies) {
  start();
  ControlTestClient client;
  ASSERT_TRUE(client.connect(socket()));
  ASSERT_TRUE(client.send(std::string(kStatus) + "\n" + kStatus + "\n"));
  ASSERT_EQ(::shutdown(client.fd(), SHUT_WR), 0);  // as `echo ... | socat` does
  EXPECT_TRUE(client.readLine());
  EXPECT_TRUE(client.readLine());
  EXPECT_TRUE(client.closedByServer());
}

TEST_F(ControlServerTest, ClientThatNeverReadsIsDroppedAndOthersAreServed) {
  handler_.big_bytes = 200 * 1024;
  start();
  ControlTestClient hog;
  ASSERT_TRUE(hog.connect(socket()));
  std::string many;
  for (int i = 0; i < 40; ++i) {  // ~8 MB of replies owed, never read
    many += R"({"v":1,"id":1,"cmd":"routes.list"})"
            "\n";
  }
  ASSERT_TRUE(hog.send(many));
  ControlTestClient other;
  ASSERT_TRUE(other.connect(socket()));
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(call(other, kStatus).at("ok"), true);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(2));
  // The hog's connection ends once its owed replies pass the limit.
  int owed = 0;
  while (hog.readLine(2000)) {
    ++owed;
  }
  EXPECT_TRUE(hog.eof()) << "the hog took " << owed << " replies and is still connected";
  EXPECT_LT(owed, 40);
  stop();
  EXPECT_GE(server_->droppedClients(), 1U);
}

TEST_F(ControlServerTest, TooManyClientsAreRefusedPolitely) {
  ControlServerOptions options;
  options.max_clients = 2;
  start(options);
  ControlTestClient a;
  ControlTestClient b;
  ControlTestClient c;
  ASSERT_TRUE(a.connect(socket()));
  ASSERT_TRUE(b.connect(socket()));
  EXPECT_EQ(call(a, kStatus).at("ok"), true);
  EXPECT_EQ(call(b, kStatus).at("ok"), true);
  ASSERT_TRUE(c.connect(socket()));
  const auto line = c.readLine();
  ASSERT_TRUE(line);
  EXPECT_EQ(json::parse(*line).at("error").at("code"), "refused");
  EXPECT_TRUE(c.closedByServer());
  a.close();
  // The slot frees: a new client is served (retry while the server notices the close).
  bool served = false;
  for (int i = 0; i < 50 && !served; ++i) {
    ControlTestClient d;
    ASSERT_TRUE(d.connect(socket()));
    ASSERT_TRUE(d.send(std::string(kStatus) + "\n"));
    const auto reply = d.readLine();
    served = reply && json::parse(*reply).value("ok", false);
    if (!served) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  EXPECT_TRUE(served);
}

TEST_F(ControlServerTest, SocketFileHasMode0660AndIsRemovedOnClose) {
  start();
  struct stat st {};
  ASSERT_EQ(::lstat(socket().c_str(), &st), 0);
  EXPECT_TRUE(S_ISSOCK(st.st_mode));
  EXPECT_EQ(st.st_mode & 07777, 0660U);
  stop();
  server_->close();
  EXPECT_FALSE(std::filesystem::exists(socket()));
  EXPECT_FALSE(server_->listening());
}

TEST_F(ControlServerTest, OtherModesAreHonoured) {
  ControlServer server(handler_);
  const auto error = server.listen(socket(), 0600);
  ASSERT_FALSE(error) << *error;
  struct stat st {};
  ASSERT_EQ(::lstat(socket().c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0600U);
}

TEST_F(ControlServerTest, RefusesWhenAnotherServerIsLive) {
  start();
  ControlServer second(handler_);
  const auto error = second.listen(socket());
  ASSERT_TRUE(error);
  EXPECT_EQ(*error, "another divsd is running on " + socket().string());
  EXPECT_FALSE(second.listening());
  second.close();  // must not remove the first one's socket
  ControlTestClient client;
  ASSERT_TRUE(client.connect(socket()));
  EXPECT_EQ(call(client, kStatus).at("ok"), true);
}

TEST_F(ControlServerTest, StaleSocketFileIsReplaced) {
  {  // a socket file with nobody listening: what a killed daemon leaves behind
    const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::strcpy(address.sun_path, socket().c_str());
    ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)), 0);
    ::close(fd);
  }
  ASSERT_TRUE(std::filesystem::exists(socket()));
  start();
  ControlTestClient client;
  ASSERT_TRUE(client.connect(socket()));
  EXPECT_EQ(call(client, kStatus).at("ok"), true);
}

TEST_F(ControlServerTest, AFileThatIsNotASocketIsLeftAlone) {
  { std::ofstream(socket()) << "precious"; }
  ControlServer server(handler_);
  const auto error = server.listen(socket());
  ASSERT_TRUE(error);
  EXPECT_NE(error->find("not a socket"), std::string::npos) << *error;
  std::ifstream in(socket());
  std::string content;
  in >> content;
  EXPECT_EQ(content, "precious");
}

TEST_F(ControlServerTest, CloseLeavesASocketFileThatIsNoLongerOurs) {
  ControlServer server(handler_);
  ASSERT_FALSE(server.listen(socket()));
  // Someone replaced it (a newer daemon that found ours stale, say).
  std::filesystem::remove(socket());
  { std::ofstream(socket()) << "newer"; }
  server.close();
  EXPECT_TRUE(std::filesystem::exists(socket()));
}

TEST_F(ControlServerTest, MissingDirectoryAndLongPathAreErrors) {
  ControlServer server(handler_);
  auto error = server.listen(dir_.path() / "no" / "such" / "divsd.sock");
  ASSERT_TRUE(error);
  EXPECT_NE(error->find("no/such/divsd.sock"), std::string::npos) << *error;
  error = server.listen(dir_.path() / std::string(200, 'a'));
  ASSERT_TRUE(error);
  EXPECT_NE(error->find("longer than"), std::string::npos) << *error;
  EXPECT_TRUE(server.runOnce(0));  // not listening: says so
}

TEST_F(ControlServerTest, AdoptsAListeningSocketAndLeavesItsFile) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::strcpy(address.sun_path, socket().c_str());
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)), 0);
  ASSERT_EQ(::listen(fd, 4), 0);
  ControlServer server(handler_);
  const auto error = server.adopt(fd);
  ASSERT_FALSE(error) << *error;
  std::thread t([&] { (void)server.run(); });
  ControlTestClient client;
  ASSERT_TRUE(client.connect(socket()));
  EXPECT_EQ(call(client, kStatus).at("ok"), true);
  server.requestStop();
  t.join();
  server.close();
  EXPECT_TRUE(std::filesystem::exists(socket()));  // systemd's, not ours

  ControlServer other(handler_);
  const int not_listening = ::socket(AF_UNIX, SOCK_STREAM, 0);
  EXPECT_TRUE(other.adopt(not_listening));
  EXPECT_TRUE(other.adopt(-1));
}

TEST_F(ControlServerTest, RequestStopWakesABlockedRun) {
  start();
  const auto t0 = std::chrono::steady_clock::now();
  stop();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(1));
  // Sticky until cleared; then it serves again.
  EXPECT_TRUE(server_->stopRequested());
  EXPECT_FALSE(server_->runOnce(1000));
  server_->clearStop();
  ControlTestClient client;
  ASSERT_TRUE(client.connect(socket()));
  ASSERT_TRUE(client.send(std::string(kStatus) + "\n"));
  for (int i = 0; i < 10; ++i) {
    ASSERT_FALSE(server_->runOnce(50));
  }
  const auto reply = client.readLine(1000);
  ASSERT_TRUE(reply);
  EXPECT_EQ(json::parse(*reply).at("ok"), true);
}

// 10,000 fuzzed request lines (tests/daemon/request_fuzzer.h): every line gets one well-formed
// reply (too_large also ends the connection), and the server still answers status afterwards.
TEST_F(ControlServerTest, SurvivesTenThousandFuzzedRequests) {
  start();
  RequestFuzzer fuzzer(20261217);
  ControlTestClient client;
  ASSERT_TRUE(client.connect(socket()));
  int replies = 0;
  int too_large = 0;
  for (int i = 0; i < 10000; ++i) {
    const std::string line = fuzzer.next();
    ASSERT_TRUE(client.send(line + "\n")) << "request " << i;
    const auto reply = client.readLine();
    ASSERT_TRUE(reply) << "no reply to request " << i << ": " << line;
    auto parsed = parseReply(*reply);
    ASSERT_TRUE(std::holds_alternative<ParsedReply>(parsed)) << *reply;
    ++replies;
    const auto* error = std::get_if<ControlError>(&std::get<ParsedReply>(parsed).reply);
    if (error != nullptr && error->code == ErrorCode::kTooLarge) {
      ++too_large;
      EXPECT_TRUE(client.closedByServer());
      ASSERT_TRUE(client.connect(socket()));
    }
  }
  EXPECT_EQ(replies, 10000);
  EXPECT_GT(too_large, 0);
  EXPECT_GT(handler_.seen().size(), 100U) << "some fuzzed requests are valid";
  ControlTestClient fresh;
  ASSERT_TRUE(fresh.connect(socket()));
  EXPECT_EQ(call(fresh, kStatus).at("result").at("mode"), "idle");
  EXPECT_EQ(call(client, kStatus).at("result").at("mode"), "idle");
}

}  // namespace
}  // namespace divsnav::daemon
