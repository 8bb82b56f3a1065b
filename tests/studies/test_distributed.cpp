// Studies shared among ranks (studies/distributed.hpp), with the ranks as
// threads of this test joined by an in-process transport (Loopback): the same
// protocol as under MPI (tests/cli/test_mpi_cli.cpp runs the real one). Rank
// 0's results equal those of one process with one thread, bit for bit; a rank
// that stops hands its items back; a rank's error stops every rank with its
// message; the start handshake refuses ranks that would run another study.
#include <gtest/gtest.h>

#include <atomic>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "contrail/controllers/cbr.hpp"
#include "contrail/studies/distributed.hpp"
#include "contrail/studies/montecarlo.hpp"
#include "contrail/studies/sweep.hpp"
#include "problem_fixture.hpp"
#include "studies/items.hpp"

namespace contrail {
namespace {

/// N ranks in one process: a mailbox per rank and collectives on a barrier.
class Loopback {
 public:
  explicit Loopback(int n) : n_(n), inbox_(static_cast<std::size_t>(n)), slots_(static_cast<std::size_t>(n)) {}

  struct Message {
    int source, tag;
    std::string bytes;
  };
  void post(int dest, Message m) {
    std::lock_guard<std::mutex> lock(mu_);
    inbox_[static_cast<std::size_t>(dest)].push_back(std::move(m));
    ++messages_;
  }
  bool take(int rank, Message* m) {
    std::lock_guard<std::mutex> lock(mu_);
    auto& box = inbox_[static_cast<std::size_t>(rank)];
    if (box.empty()) return false;
    *m = std::move(box.front());
    box.pop_front();
    return true;
  }
  /// Every rank's bytes, once all have arrived (a barrier).
  std::vector<std::string> exchange(int rank, const std::string& bytes) {
    std::unique_lock<std::mutex> lock(mu_);
    slots_[static_cast<std::size_t>(rank)] = bytes;
    const long gen = generation_;
    if (++arrived_ == n_) {
      done_ = slots_;
      arrived_ = 0;
      ++generation_;
      cv_.notify_all();
    } else {
      cv_.wait(lock, [&] { return generation_ != gen; });
    }
    return done_;
  }
  int size() const { return n_; }
  long messages() const {
    std::lock_guard<std::mutex> lock(mu_);
    return messages_;
  }

 private:
  int n_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::vector<std::deque<Message>> inbox_;
  std::vector<std::string> slots_, done_;
  int arrived_ = 0;
  long generation_ = 0, messages_ = 0;
};

class LoopbackComm final : public StudyComm {
 public:
  LoopbackComm(Loopback& hub, int rank) : hub_(hub), rank_(rank) {}
  int rank() const override { return rank_; }
  int size() const override { return hub_.size(); }
  void send(int dest, int tag, std::string bytes) override { hub_.post(dest, {rank_, tag, std::move(bytes)}); }
  bool receive(int* source, int* tag, std::string* bytes) override {
    Loopback::Message m;
    if (!hub_.take(rank_, &m)) return false;
    *source = m.source;
    *tag = m.tag;
    *bytes = std::move(m.bytes);
    return true;
  }
  std::vector<std::string> gather(const std::string& bytes, int root) override {
    auto all = hub_.exchange(rank_, bytes);
    return rank_ == root ? all : std::vector<std::string>();
  }
  void broadcast(std::string* bytes, int root) override { *bytes = hub_.exchange(rank_, *bytes)[root]; }
  [[noreturn]] void abort(int) override { std::terminate(); }
  std::string describe() const override { return "loopback"; }

 private:
  Loopback& hub_;
  int rank_;
};

/// Runs body(comm) on `ranks` threads, one per rank; returns what each threw (or nullptr).
std::vector<std::exception_ptr> on_ranks(int ranks, const std::function<void(StudyComm&)>& body,
                                         long* messages = nullptr) {
  Loopback hub(ranks);
  std::vector<std::exception_ptr> thrown(static_cast<std::size_t>(ranks));
  std::vector<std::thread> threads;
  for (int r = 0; r < ranks; ++r)
    threads.emplace_back([&, r] {
      LoopbackComm comm(hub, r);
      try {
        body(comm);
      } catch (...) {
        thrown[static_cast<std::size_t>(r)] = std::current_exception();
      }
    });
  for (auto& t : threads) t.join();
  if (messages) *messages = hub.messages();
  return thrown;
}

std::string message_of(const std::exception_ptr& e) {
  try {
    std::rethrow_exception(e);
  } catch (const std::exception& x) {
    return x.what();
  }
  return {};
}

bool identical(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

class Collect final : public SampleSink {
 public:
  void on_sample(const SampleResult& s) override { samples.push_back(s); }
  std::vector<SampleResult> samples;
};

Problem short_problem() {
  Problem p = testing::paper_problem(0.4);
  p.simulation.output_dt = 0.05;
  return p;
}

void expect_same_samples(const std::vector<SampleResult>& a, const std::vector<SampleResult>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].draw.index, b[k].draw.index);
    EXPECT_EQ(a[k].draw.state, b[k].draw.state);
    ASSERT_EQ(a[k].runs.size(), b[k].runs.size());
    for (std::size_t c = 0; c < a[k].runs.size(); ++c) {
      EXPECT_EQ(a[k].runs[c].status, b[k].runs[c].status);
      EXPECT_TRUE(identical(a[k].runs[c].metrics, b[k].runs[c].metrics)) << "sample " << k << " controller " << c;
    }
  }
}

TEST(DistributedStudy, MonteCarloOnThreeRanksEqualsOneProcessWithOneThread) {
  const Problem p = short_problem();
  MonteCarloStudyOptions o;
  o.samples = 12;
  o.seed = 7;
  Collect alone;
  const MonteCarloResult single = run_montecarlo_study(p, o, alone);
  ASSERT_EQ(single.completed, 12);

  Collect shared;
  MonteCarloResult at0;
  long messages = 0;
  const auto thrown = on_ranks(
      3,
      [&](StudyComm& comm) {
        MonteCarloStudyOptions so = o;
        so.comm = &comm;
        so.threads = comm.rank() == 1 ? 2 : 1;  // ranks with different thread counts
        start_shared_study(&comm, "the same study");
        Collect mine;
        const MonteCarloResult r = run_montecarlo_study(p, so, comm.rank() == 0 ? shared : mine);
        EXPECT_EQ(comm.phase(), StudyComm::Phase::kDone);
        if (comm.rank() == 0) {
          at0 = r;
        } else {
          EXPECT_FALSE(r.coordinator);
          EXPECT_TRUE(mine.samples.empty());  // only rank 0 receives the samples
        }
      },
      &messages);
  for (const auto& e : thrown) EXPECT_FALSE(e) << message_of(e);
  EXPECT_GT(messages, 3);  // the other ranks did take samples
  EXPECT_EQ(at0.completed, 12);
  EXPECT_FALSE(at0.partial);
  EXPECT_EQ(at0.effort.ranks, 3);
  EXPECT_EQ(at0.effort.items_run, 12);
  EXPECT_GT(at0.effort.busy_s, 0.0);
  expect_same_samples(shared.samples, alone.samples);
  // The envelope gathered from every rank equals the one process's.
  ASSERT_EQ(at0.envelopes.size(), single.envelopes.size());
  for (std::size_t c = 0; c < single.envelopes.size(); ++c)
    for (std::size_t k = 0; k < single.envelopes[c].t.size(); ++k) {
      EXPECT_EQ(at0.envelopes[c].lo[k], single.envelopes[c].lo[k]);
      EXPECT_EQ(at0.envelopes[c].hi[k], single.envelopes[c].hi[k]);
    }
}

TEST(DistributedStudy, SweepOnThreeRanksEqualsOneProcessWithOneThread) {
  std::vector<Problem> points;
  for (double eps : {2.0, 4.0, 8.0}) {
    Problem p = short_problem();
    p.controllers[0].controller =
        std::make_shared<CbrDirect>(p.nominal, 400.0 * Mat::Identity(2, 2), 400.0 * Mat::Identity(2, 2), eps);
    points.push_back(p);
  }
  SweepStudyOptions o;
  o.samples = 3;
  const SweepResult single = run_sweep_study(points, o);
  SweepResult at0;
  std::vector<long> journaled;
  const auto thrown = on_ranks(3, [&](StudyComm& comm) {
    SweepStudyOptions so = o;
    so.comm = &comm;
    if (comm.rank() == 0) so.on_item = [&](const SweepItem& it) { journaled.push_back(it.index); };
    start_shared_study(&comm, "sweep");
    const SweepResult r = run_sweep_study(points, so);
    if (comm.rank() == 0) at0 = r;
  });
  for (const auto& e : thrown) EXPECT_FALSE(e) << message_of(e);
  EXPECT_EQ(journaled.size(), 9u);  // every item, once, at rank 0
  ASSERT_EQ(at0.points.size(), single.points.size());
  EXPECT_EQ(at0.items_done, 9);
  for (std::size_t i = 0; i < single.points.size(); ++i)
    for (std::size_t c = 0; c < single.points[i].cells.size(); ++c) {
      EXPECT_EQ(at0.points[i].cells[c].status, single.points[i].cells[c].status);
      EXPECT_TRUE(identical(at0.points[i].cells[c].values, single.points[i].cells[c].values)) << i << " " << c;
    }
}

/// A plan whose items are numbers: the result of item k is k squared, as text.
detail::ItemPlan squares(long items, std::vector<long>* got, std::mutex* mu) {
  detail::ItemPlan plan;
  for (long k = 0; k < items; ++k) plan.todo.push_back(k);
  plan.run = [](long k, std::string* out) {
    std::this_thread::sleep_for(std::chrono::microseconds(200));
    *out = std::to_string(k * k);
    return true;
  };
  plan.complete = [got, mu](long k, std::string&& r) {
    std::lock_guard<std::mutex> lock(*mu);
    EXPECT_EQ(r, std::to_string(k * k));
    got->push_back(k);
  };
  return plan;
}

TEST(DistributedStudy, ARankThatStopsHandsItsItemsBackAndTheStudyCompletes) {
  std::vector<long> got;
  std::mutex mu;
  std::atomic<int> ran_on_2{0};
  const auto thrown = on_ranks(3, [&](StudyComm& comm) {
    detail::ItemPlan plan = squares(200, &got, &mu);
    StudyControl control;
    if (comm.rank() == 2) {
      // Rank 2 is stopped (its own Ctrl-C) after a few items, with more at hand.
      plan.run = [&ran_on_2](long k, std::string* out) {
        ++ran_on_2;
        std::this_thread::sleep_for(std::chrono::microseconds(200));
        *out = std::to_string(k * k);
        return true;
      };
      control.cancel = [&ran_on_2] { return ran_on_2.load() >= 5; };
    }
    start_shared_study(&comm, "squares");
    detail::run_items(plan, control, &comm);
  });
  for (const auto& e : thrown) EXPECT_FALSE(e) << message_of(e);
  EXPECT_GE(ran_on_2.load(), 5);
  std::sort(got.begin(), got.end());
  ASSERT_EQ(got.size(), 200u);  // every item once, none lost
  for (long k = 0; k < 200; ++k) EXPECT_EQ(got[static_cast<std::size_t>(k)], k);
}

TEST(DistributedStudy, AFailingRankStopsEveryRankWithItsMessage) {
  std::vector<long> got;
  std::mutex mu;
  const auto thrown = on_ranks(3, [&](StudyComm& comm) {
    detail::ItemPlan plan = squares(400, &got, &mu);
    if (comm.rank() == 1)
      plan.run = [](long, std::string*) -> bool { throw Error(ErrorKind::kIo, "cannot write /nowhere"); };
    start_shared_study(&comm, "squares");
    detail::run_items(plan, StudyControl{}, &comm);
  });
  ASSERT_TRUE(thrown[0]);
  EXPECT_EQ(message_of(thrown[0]), "rank 1: cannot write /nowhere");
  try {
    std::rethrow_exception(thrown[0]);
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kIo);
  }
  // The failing rank leaves quietly (rank 0 reports it), the other is stopped.
  ASSERT_TRUE(thrown[1]);
  try {
    std::rethrow_exception(thrown[1]);
  } catch (const StudyAborted& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kIo);
  } catch (...) {
    ADD_FAILURE() << "rank 1: expected StudyAborted";
  }
  EXPECT_FALSE(thrown[2]) << message_of(thrown[2]);
  EXPECT_LT(got.size(), 400u);  // stopped before the end
}

TEST(DistributedStudy, CancellingRankZeroStopsEveryRankPromptly) {
  std::vector<long> got;
  std::mutex mu;
  const auto thrown = on_ranks(3, [&](StudyComm& comm) {
    detail::ItemPlan plan = squares(100000, &got, &mu);
    StudyControl control;
    if (comm.rank() == 0)
      control.cancel = [&] {
        std::lock_guard<std::mutex> lock(mu);
        return got.size() >= 50;
      };
    start_shared_study(&comm, "squares");
    detail::run_items(plan, control, &comm);
    EXPECT_EQ(comm.phase(), StudyComm::Phase::kDone);
  });
  for (const auto& e : thrown) EXPECT_FALSE(e) << message_of(e);
  EXPECT_GE(got.size(), 50u);
  EXPECT_LT(got.size(), 2000u);
}

TEST(DistributedStudy, TheStartRefusesRanksThatWouldRunAnotherStudyOrFailedToLoad) {
  auto thrown =
      on_ranks(3, [&](StudyComm& comm) { start_shared_study(&comm, comm.rank() == 2 ? "seed 2" : "seed 1"); });
  ASSERT_TRUE(thrown[0]);
  EXPECT_NE(message_of(thrown[0]).find("rank 2 would run another study than rank 0"), std::string::npos);
  // A rank whose scenario did not load still takes part in the start: rank 0
  // reports its error, nobody waits for it.
  thrown = on_ranks(3, [&](StudyComm& comm) {
    const Error missing(ErrorKind::kIo, "cannot open robots/arm.urdf");
    start_shared_study(&comm, "study", comm.rank() == 1 ? &missing : nullptr);
  });
  ASSERT_TRUE(thrown[0]);
  EXPECT_EQ(message_of(thrown[0]), "rank 1: cannot open robots/arm.urdf");
  for (int r : {1, 2}) EXPECT_TRUE(thrown[static_cast<std::size_t>(r)]);
  // Rank 0's own error comes first.
  thrown = on_ranks(2, [&](StudyComm& comm) {
    const Error bad(ErrorKind::kUsage, "scenario.yaml:3:5: model.m_c: must be > 0");
    start_shared_study(&comm, "study", &bad);
  });
  EXPECT_EQ(message_of(thrown[0]), "scenario.yaml:3:5: model.m_c: must be > 0");
  // A study that did not start cannot run.
  thrown = on_ranks(2, [&](StudyComm& comm) {
    std::vector<long> got;
    std::mutex mu;
    detail::run_items(squares(3, &got, &mu), StudyControl{}, &comm);
  });
  EXPECT_NE(message_of(thrown[0]).find("before start_shared_study"), std::string::npos);
}

TEST(DistributedStudy, FingerprintsAreStableAndTellTextsApart) {
  EXPECT_EQ(fingerprint_of("abc"), fingerprint_of("abc"));
  EXPECT_NE(fingerprint_of("abc"), fingerprint_of("abd"));
  EXPECT_EQ(fingerprint_of("").size(), 16u);
}

}  // namespace
}  // namespace contrail
