// Multi-process sessions over udpm://, each service its own process, inside
// the private network namespace tests/netns_run.sh makes (CTest runs this
// binary through it). The test listens to the designer's ROUND messages
// itself and compares them with what the recorder wrote.

#include <gtest/gtest.h>
#include <signal.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "common/session_store.h"
#include "common/testing/temp_dir.h"
#include "services/wire/channels.h"
#include "services/wire/transport.h"

extern char** environ;

namespace cred {
namespace {

const std::string kUrl = "udpm://239.255.76.67:7667?ttl=0";

class Process {
 public:
  Process(const std::string& name, std::vector<std::string> argv) : name_(name) {
    std::vector<char*> args;
    for (auto& a : argv) args.push_back(a.data());
    args.push_back(nullptr);
    const std::string log = LogPath();
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    const int rc = posix_spawn(&pid_, args[0], &actions, nullptr, args.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (rc != 0) throw std::runtime_error("cannot start " + argv[0]);
  }
  ~Process() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  void Signal(int sig) { kill(pid_, sig); }
  // Exit status, or -1 on timeout.
  int Wait(int timeout_ms) {
    for (int waited = 0; waited < timeout_ms; waited += 20) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return -1;
  }
  std::string LogPath() const {
    return (std::filesystem::temp_directory_path() / ("cred-mp-" + name_ + ".log")).string();
  }

 private:
  std::string name_;
  pid_t pid_ = -1;
};

std::string Bin(const std::string& relative) { return std::string(CRED_BINARY_DIR) + "/" + relative; }

// Hears the ROUND messages the designer publishes.
class RoundListener {
 public:
  explicit RoundListener(const std::string& session) : transport_(kUrl), session_(session) {
    transport_.Subscribe<round_t>(channels::kRound, [this](const round_t& r, const RawView&) {
      if (r.header.session_id != session_) return;
      std::lock_guard<std::mutex> lock(mutex_);
      rounds_[r.header.round].push_back(r);
    });
    transport_.Start();
  }
  ~RoundListener() { transport_.Stop(); }
  int distinct() {
    std::lock_guard<std::mutex> lock(mutex_);
    return static_cast<int>(rounds_.size());
  }
  bool WaitFor(int count, int timeout_ms) {
    for (int waited = 0; waited < timeout_ms; waited += 10) {
      if (distinct() >= count) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
  }
  std::map<int, std::vector<round_t>> rounds() {
    std::lock_guard<std::mutex> lock(mutex_);
    return rounds_;
  }

 private:
  LcmTransport transport_;
  std::string session_;
  std::mutex mutex_;
  std::map<int, std::vector<round_t>> rounds_;
};

struct Session {
  Session(const std::string& id, int workers, int rounds) : id(id), db(dir.File(id + ".db")) {
    recorder = Start("recorder", {Bin("services/cred-recorder"), "--lcm-url", kUrl, "--db", db});
    sampler = Start("sampler", {Bin("services/cred-belief-sampler"), "--lcm-url", kUrl});
    collector = Start("collector", {Bin("services/cred-preference-collector"), "--lcm-url", kUrl});
    for (int i = 0; i < workers; ++i) {
      planner_workers.push_back(Start("worker-" + std::to_string(i),
                                      {Bin("services/cred-planner-worker"), "--lcm-url", kUrl,
                                       "--worker-id", "worker-" + std::to_string(i)}));
    }
    designer = Start("designer", {Bin("tools/cred"), "run", "--transport", "udpm", "--lcm-url",
                                  kUrl, "--workers", std::to_string(workers), "--rounds",
                                  std::to_string(rounds), "--seed", "1", "--session-id", id,
                                  "--quiet"});
  }
  std::unique_ptr<Process> Start(const std::string& name, std::vector<std::string> argv) {
    return std::make_unique<Process>(id + "-" + name, std::move(argv));
  }
  void StopServices() {
    for (auto* p : {recorder.get(), sampler.get(), collector.get()}) {
      if (p) p->Signal(SIGTERM);
    }
    for (auto& w : planner_workers) w->Signal(SIGTERM);
    if (recorder) {
      EXPECT_EQ(recorder->Wait(10000), 0) << "see " << recorder->LogPath();
    }
  }

  std::string id;
  testing::TempDir dir{"cred_multiprocess_test"};
  std::string db;
  std::unique_ptr<Process> recorder, sampler, collector, designer;
  std::vector<std::unique_ptr<Process>> planner_workers;
};

// Every round the designer published is stored once, with the same content.
void ExpectRecordedAsPublished(const Session& s, const std::map<int, std::vector<round_t>>& heard,
                               int rounds) {
  const SessionStore store = SessionStore::Open(s.db);
  EXPECT_EQ(store.CheckIntegrity(), "ok");
  const auto stored = store.LoadRounds(s.id);
  ASSERT_EQ(static_cast<int>(stored.size()), rounds);
  for (int i = 0; i < rounds; ++i) {
    const RoundRecord& r = stored[i];
    EXPECT_EQ(r.round, i + 1);
    ASSERT_EQ(heard.count(r.round), 1u) << "round " << r.round << " was never published";
    const round_t& m = heard.at(r.round).front();
    EXPECT_EQ(r.answer, m.answer);
    EXPECT_DOUBLE_EQ(r.info_gain, m.info_gain);
    EXPECT_DOUBLE_EQ(*r.accuracy, m.accuracy);
    ASSERT_EQ(r.a.features.size(), static_cast<int>(m.features_a.size()));
    for (size_t k = 0; k < m.features_a.size(); ++k) {
      EXPECT_DOUBLE_EQ(r.a.features[k], m.features_a[k]);
      EXPECT_DOUBLE_EQ(r.b.features[k], m.features_b[k]);
    }
  }
  const auto session = store.LoadSession(s.id);
  ASSERT_TRUE(session.has_value());
  EXPECT_EQ(session->status, SessionStatus::kCompleted);
}

TEST(MultiProcessTest, ThreeWorkerSessionIsRecordedAsPublished) {
  RoundListener listener("mp-three");
  Session s("mp-three", 3, 6);
  ASSERT_EQ(s.designer->Wait(180000), 0) << "see " << s.designer->LogPath();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  s.StopServices();
  ExpectRecordedAsPublished(s, listener.rounds(), 6);
}

TEST(MultiProcessTest, SessionSurvivesAWorkerKilledMidSession) {
  RoundListener listener("mp-kill-worker");
  Session s("mp-kill-worker", 3, 8);
  ASSERT_TRUE(listener.WaitFor(2, 120000));
  s.planner_workers[1]->Signal(SIGKILL);
  ASSERT_EQ(s.designer->Wait(180000), 0) << "see " << s.designer->LogPath();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  s.StopServices();
  const auto heard = listener.rounds();
  // The designer re-sends a round until the recorder acknowledges it
  // (docs/protocol.md), so a busy host may carry copies; each is the same
  // round, not one planned again after the kill.
  for (const auto& [round, copies] : heard) {
    for (const round_t& copy : copies) {
      EXPECT_EQ(copy.answer, copies.front().answer) << "round " << round;
      EXPECT_EQ(copy.info_gain, copies.front().info_gain) << "round " << round;
      EXPECT_EQ(copy.features_a, copies.front().features_a) << "round " << round;
      EXPECT_EQ(copy.features_b, copies.front().features_b) << "round " << round;
    }
  }
  ExpectRecordedAsPublished(s, heard, 8);
}

TEST(MultiProcessTest, RestartedRecorderKeepsCommittedRoundsAndResumes) {
  RoundListener listener("mp-kill-recorder");
  Session s("mp-kill-recorder", 2, 10);
  ASSERT_TRUE(listener.WaitFor(3, 120000));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  s.recorder->Signal(SIGKILL);
  s.recorder->Wait(5000);
  std::vector<int> before;
  {
    const SessionStore store = SessionStore::Open(s.db);
    EXPECT_EQ(store.CheckIntegrity(), "ok");
    for (const auto& r : store.LoadRounds(s.id)) before.push_back(r.round);
  }
  EXPECT_GE(before.size(), 2u) << "rounds committed before the kill";
  s.recorder = s.Start("recorder-2", {Bin("services/cred-recorder"), "--lcm-url", kUrl, "--db", s.db});
  ASSERT_EQ(s.designer->Wait(180000), 0) << "see " << s.designer->LogPath();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  s.StopServices();
  const SessionStore store = SessionStore::Open(s.db);
  EXPECT_EQ(store.CheckIntegrity(), "ok");
  std::vector<int> after;
  for (const auto& r : store.LoadRounds(s.id)) after.push_back(r.round);
  // Nothing committed before the kill is lost; the restarted recorder goes on
  // recording (rounds published while no recorder ran are not re-sent on udpm).
  for (int r : before) EXPECT_NE(std::find(after.begin(), after.end(), r), after.end()) << r;
  EXPECT_EQ(after.back(), 10);
  EXPECT_GT(after.size(), before.size());
}

}  // namespace
}  // namespace cred
