// robotenis-fw's operator link: the UDP text protocol's parser, and the
// receiver thread with its mailbox on the loopback interface, against a
// stand-in for the real-time loop running in a thread of its own (the pair
// ThreadSanitizer checks in `make tsan`). SIGUSR1 as a reset request.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "platform/linux/realtime.hpp"
#include "tools/fw/operator_link.hpp"

#include <CppUTest/TestHarness.h>

using namespace robotenis;
using robotenis::tools::OperatorCommand;

namespace {

/// A UDP client on the loopback interface.
class Client {
 public:
  explicit Client(int port) : fd_(socket(AF_INET, SOCK_DGRAM, 0)) {
    to_.sin_family = AF_INET;
    to_.sin_port = htons(static_cast<std::uint16_t>(port));
    to_.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  }
  ~Client() { close(fd_); }
  /// Sends `data` and returns the reply ("" if none within 2 s).
  std::string ask(const std::string& data) {
    (void)sendto(fd_, data.data(), data.size(), 0, reinterpret_cast<const sockaddr*>(&to_), sizeof to_);
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, 2000) <= 0) return "";
    char buf[512];
    const ssize_t n = recv(fd_, buf, sizeof buf, 0);
    return n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : "";
  }

 private:
  int fd_;
  sockaddr_in to_{};
};

bool starts_with(const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; }

/// The loop's stand-in: takes commands every millisecond and answers what it took.
class FakeLoop {
 public:
  explicit FakeLoop(tools::OperatorLink& link)
      : link_(link), thread_([this] {
          while (!quit_.load()) {
            OperatorCommand c = OperatorCommand::kNone;
            if (link_.take(c)) {
              taken_.push_back(c);  // only this thread touches taken_ until join
              const std::string a = std::string("OK took ") + tools::to_string(c);
              link_.answer(a.c_str());
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
          }
        }) {}
  std::vector<OperatorCommand> stop() {
    quit_.store(true);
    thread_.join();
    return taken_;
  }

 private:
  tools::OperatorLink& link_;
  std::atomic<bool> quit_{false};
  std::vector<OperatorCommand> taken_;
  std::thread thread_;
};

}  // namespace

TEST_GROUP(OperatorProtocol){};

TEST(OperatorProtocol, TheThreeCommandsWithOrWithoutALineEnd) {
  for (const char* text : {"RESET", "RESET\n", "RESET\r\n"}) {
    const Result<OperatorCommand> c = tools::parse_operator_command(text, std::strlen(text));
    CHECK(c.ok());
    CHECK(*c == OperatorCommand::kReset);
  }
  CHECK(*tools::parse_operator_command("STOP", 4) == OperatorCommand::kStop);
  CHECK(*tools::parse_operator_command("STATUS\n", 7) == OperatorCommand::kStatus);
}

TEST(OperatorProtocol, AnythingElseIsAnErrorThatNamesIt) {
  const std::string nul("RESET\0", 6);
  const std::string long_text(65, 'R');
  const std::vector<std::string> bad = {"",          "reset", "RESET ",   " RESET", "RESETX",
                                        "RESET\n\n", nul,     "\xff\xfe", long_text};
  for (const std::string& b : bad) {
    const Result<OperatorCommand> c = tools::parse_operator_command(b.data(), b.size());
    CHECK_FALSE_TEXT(c.ok(), b.c_str());
    CHECK(c.error().code == Status::kInvalidArgument);
    CHECK(std::strstr(c.error().context.data(), "bad command") != nullptr);
  }
  const Result<OperatorCommand> c = tools::parse_operator_command("\xff\xfe", 2);
  STRCMP_CONTAINS("\\xff\\xfe", c.error().context.data());  // the bytes, shown printable
  const Result<OperatorCommand> l = tools::parse_operator_command(long_text.data(), long_text.size());
  STRCMP_CONTAINS("65 bytes", l.error().context.data());
}

TEST_GROUP(OperatorLink){};

TEST(OperatorLink, CommandsReachTheLoopAndItsAnswersComeBack) {
  Result<std::unique_ptr<tools::OperatorLink>> link = tools::OperatorLink::open("127.0.0.1", 0);
  CHECK(link.ok());
  CHECK((*link)->port() > 0);
  FakeLoop loop(**link);
  Client client((*link)->port());
  STRCMP_EQUAL("OK took RESET\n", client.ask("RESET").c_str());
  STRCMP_EQUAL("OK took STATUS\n", client.ask("STATUS\n").c_str());
  STRCMP_EQUAL("OK took STOP\n", client.ask("STOP").c_str());
  const std::vector<OperatorCommand> taken = loop.stop();
  CHECK_EQUAL(3U, taken.size());
  CHECK(taken[0] == OperatorCommand::kReset);
  CHECK(taken[1] == OperatorCommand::kStatus);
  CHECK(taken[2] == OperatorCommand::kStop);
  const tools::OperatorLinkCounters n = (*link)->counters();
  CHECK_EQUAL(3U, n.datagrams);
  CHECK_EQUAL(3U, n.commands);
  CHECK_EQUAL(0U, n.bad);
}

TEST(OperatorLink, BadDatagramsAreAnsweredCountedAndNeverPassedOn) {
  Result<std::unique_ptr<tools::OperatorLink>> link = tools::OperatorLink::open("127.0.0.1", 0);
  CHECK(link.ok());
  FakeLoop loop(**link);
  Client client((*link)->port());
  const std::string big(1000, 'x');  // longer than the receive buffer
  for (const std::string& b : {std::string("reset"), std::string("FLY"), big, std::string("\x01\x02", 2)}) {
    const std::string reply = client.ask(b);
    CHECK_TEXT(starts_with(reply, "ERR bad command"), reply.c_str());
  }
  STRCMP_EQUAL("OK took RESET\n", client.ask("RESET").c_str());
  const std::vector<OperatorCommand> taken = loop.stop();
  CHECK_EQUAL(1U, taken.size());  // only the good one
  const tools::OperatorLinkCounters n = (*link)->counters();
  CHECK_EQUAL(5U, n.datagrams);
  CHECK_EQUAL(4U, n.bad);
  CHECK_EQUAL(1U, n.commands);
}

TEST(OperatorLink, ADeadLoopIsReportedAndTheNextCommandIsRefusedBusy) {
  Result<std::unique_ptr<tools::OperatorLink>> link = tools::OperatorLink::open("127.0.0.1", 0);
  CHECK(link.ok());
  Client client((*link)->port());
  STRCMP_CONTAINS("ERR timeout", client.ask("RESET").c_str());  // nobody takes it
  STRCMP_CONTAINS("ERR busy", client.ask("STOP").c_str());
  OperatorCommand c = OperatorCommand::kNone;
  CHECK(link->get()->take(c));  // the first is still there, the second never was
  CHECK(c == OperatorCommand::kReset);
  link->get()->answer("OK late");
  CHECK_FALSE(link->get()->take(c));
  CHECK_EQUAL(1U, (*link)->counters().busy);
}

TEST(OperatorLink, RefusesABadAddressOrPort) {
  Result<std::unique_ptr<tools::OperatorLink>> a = tools::OperatorLink::open("localhost:1", 0);
  CHECK_FALSE(a.ok());
  STRCMP_CONTAINS("--udp-address", a.error().context.data());
  Result<std::unique_ptr<tools::OperatorLink>> p = tools::OperatorLink::open("127.0.0.1", 70000);
  CHECK_FALSE(p.ok());
  STRCMP_CONTAINS("--udp-port", p.error().context.data());
}

TEST(OperatorLink, SigusrOneIsOneResetRequest) {
  tools::install_reset_signal();
  CHECK_FALSE(tools::take_reset_signal());
  CHECK_EQUAL(0, std::raise(SIGUSR1));
  CHECK(tools::take_reset_signal());
  CHECK_FALSE(tools::take_reset_signal());
  // From another thread, as the kernel may deliver it to any.
  std::thread t([] { (void)kill(getpid(), SIGUSR1); });
  t.join();
  for (int i = 0; i < 1000 && !tools::take_reset_signal(); ++i) {
    if (i == 999) FAIL("SIGUSR1 from another thread was not seen");
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

TEST(OperatorLink, ThePeriodicLoopServesCommandsAndEndsOnSigterm) {
  // robotenis-fw's loop in small: a 1 ms absolute-deadline timer, the link's
  // mailbox taken once a tick, SIGUSR1 and SIGTERM from other threads.
  Result<std::unique_ptr<tools::OperatorLink>> link = tools::OperatorLink::open("127.0.0.1", 0);
  CHECK(link.ok());
  platform::install_stop_signals();
  tools::install_reset_signal();
  const int port = (*link)->port();
  std::vector<std::string> replies;
  std::thread operator_thread([&] {
    Client client(port);
    for (int i = 0; i < 20; ++i) replies.push_back(client.ask(i % 2 == 0 ? "STATUS" : "bad"));
    (void)kill(getpid(), SIGUSR1);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    (void)kill(getpid(), SIGTERM);
  });
  platform::PeriodicTimer timer(1000000);
  std::uint64_t ticks = 0, statuses = 0, resets = 0;
  while (!platform::stop_requested() && ticks < 20000) {
    (void)timer.wait_next();
    ++ticks;
    if (tools::take_reset_signal()) ++resets;
    OperatorCommand c = OperatorCommand::kNone;
    if ((*link)->take(c)) {
      if (c == OperatorCommand::kStatus) ++statuses;
      char answer[64];
      (void)std::snprintf(answer, sizeof answer, "OK tick %llu", static_cast<unsigned long long>(ticks));
      (*link)->answer(answer);
    }
  }
  operator_thread.join();
  CHECK(platform::stop_requested());
  CHECK(ticks < 20000);
  CHECK_EQUAL(10U, statuses);
  CHECK_EQUAL(1U, resets);
  CHECK_EQUAL(20U, replies.size());
  for (std::size_t i = 0; i < replies.size(); ++i) {
    CHECK_TEXT(starts_with(replies[i], i % 2 == 0 ? "OK tick " : "ERR bad command"), replies[i].c_str());
  }
}
